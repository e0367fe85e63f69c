/* PI controller (svsdp/pi.h). */
#include "svsdp/pi.h"

#include <stddef.h>

#include "pi_core.h"

int svsdp_pi_init(const svsdp_pi_params_t *params, svsdp_pi_state_t *state,
                  svsdp_real initial_out) {
    if (params == NULL || state == NULL) {
        return SVSDP_E_NULL;
    }
    if (!svsdp_finite(params->kp) || !svsdp_finite(params->ti_s) ||
        !svsdp_finite(params->out_min) || !svsdp_finite(params->out_max) ||
        !svsdp_finite(initial_out) || !(params->kp >= SVSDP_R(0.0)) ||
        !(params->ti_s > SVSDP_R(0.0)) || !(params->out_min < params->out_max)) {
        return SVSDP_E_PARAM;
    }
    state->out = svsdp_pi_clamp(initial_out, params->out_min, params->out_max);
    state->integral = state->out;
    return SVSDP_OK;
}

int svsdp_pi_set_integral(svsdp_pi_state_t *state, svsdp_real value) {
    if (state == NULL) {
        return SVSDP_E_NULL;
    }
    if (!svsdp_finite(value)) {
        return SVSDP_E_PARAM;
    }
    state->integral = value;
    return SVSDP_OK;
}

void svsdp_pi_step(const svsdp_pi_params_t *params, svsdp_pi_state_t *state,
                   const svsdp_pi_inputs_t *in, svsdp_pi_outputs_t *out) {
    if (!svsdp_finite(in->error) || !svsdp_finite(in->dt_s) || !(in->dt_s > SVSDP_R(0.0)) ||
        !svsdp_finite(in->lo) || !svsdp_finite(in->hi) ||
        (in->track != 0 && !svsdp_finite(in->track_value))) {
        svsdp_pi_hold(state, out);
        return;
    }
    svsdp_pi_core(params, state, in, out);
}
