/* An embedding program in C99, built out of tree against the installed
 * library (tests/test_install.py): one W2 step of the decoupler from
 * hand-set parameters, and the version of the archive it links.
 * Exit 2 when the archive does not match the headers. */
#include <stdio.h>

#include "svsdp/svsdp.h"

int main(void) {
    svsdp_decoupler_params_t p;
    svsdp_w2_t g;
    p.area_a_m2 = SVSDP_R(1e-3);
    p.area_b_m2 = SVSDP_R(0.5e-3);
    p.dead_volume_a_m3 = SVSDP_R(1e-4);
    p.dead_volume_b_m3 = SVSDP_R(1e-4);
    p.stroke_m = SVSDP_R(0.5);
    p.p1_displacement_m3prad = SVSDP_R(1e-6);
    p.p2_displacement_m3prad = SVSDP_R(1e-6);
    p.p3_displacement_m3prad = SVSDP_R(0.8e-6);
    p.direction_hysteresis_radps = SVSDP_R(1.0);
    printf("linked_matches_headers=%d\n", SVSDP_LINKED_MATCHES_HEADERS() ? 1 : 0);
    printf("version=%lu %s\n", (unsigned long)svsdp_version(), svsdp_version_string());
    printf("real_size=%lu header_real_size=%lu\n", (unsigned long)svsdp_real_size(),
           (unsigned long)sizeof(svsdp_real));
    if (!SVSDP_LINKED_MATCHES_HEADERS()) {
        return 2;
    }
    printf("check=%d\n", svsdp_decoupler_check(&p));
    svsdp_decoupler_w2(&p, SVSDP_R(0.2), SVSDP_R(10e5), SVSDP_R(4e5), &g);
    printf("alpha=%.6g h=%.6g pL_Pa=%.6g pH_Pa=%.6g\n", (double)g.alpha, (double)g.h, (double)g.pL_Pa,
           (double)g.pH_Pa);
    return 0;
}
