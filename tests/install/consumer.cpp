// An embedding program in C++17, built out of tree against the installed
// library (tests/test_install.py): one step of the PI controller from
// hand-set parameters, and the version of the archive it links.
// Exit 2 when the archive does not match the headers.
#include <iostream>

#include "svsdp/svsdp.h"

int main() {
    svsdp_pi_params_t params{};
    params.kp = 2;
    params.ti_s = 0.5;
    params.out_min = -10;
    params.out_max = 10;
    svsdp_pi_state_t state{};
    std::cout << "linked_matches_headers=" << (SVSDP_LINKED_MATCHES_HEADERS() ? 1 : 0) << "\n";
    std::cout << "version=" << svsdp_version() << " " << svsdp_version_string() << "\n";
    std::cout << "real_size=" << svsdp_real_size() << " header_real_size=" << sizeof(svsdp_real) << "\n";
    if (!SVSDP_LINKED_MATCHES_HEADERS()) {
        return 2;
    }
    std::cout << "init=" << svsdp_pi_init(&params, &state, 0) << "\n";
    svsdp_pi_inputs_t in{};
    in.error = 1;
    in.dt_s = 0.01;
    in.lo = params.out_min;
    in.hi = params.out_max;
    svsdp_pi_outputs_t out{};
    svsdp_pi_step(&params, &state, &in, &out);
    std::cout << "out=" << out.out << " integral=" << state.integral << " flags=" << out.flags << "\n";
    return 0;
}
