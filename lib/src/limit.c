/* Saturation and rate limiter (svsdp/limit.h). */
#include "svsdp/limit.h"

#include <stddef.h>

#include "limit_core.h"

svsdp_real svsdp_saturate(svsdp_real u, svsdp_real lo, svsdp_real hi, svsdp_real fallback,
                          unsigned *flags) {
    return svsdp_saturate_inline(u, lo, hi, fallback, flags);
}

int svsdp_rate_limiter_init(const svsdp_rate_limiter_params_t *params,
                            svsdp_rate_limiter_state_t *state, svsdp_real initial) {
    if (params == NULL || state == NULL) {
        return SVSDP_E_NULL;
    }
    if (!(params->rise_rate_ps > SVSDP_R(0.0)) || !svsdp_finite(params->rise_rate_ps) ||
        !(params->fall_rate_ps > SVSDP_R(0.0)) || !svsdp_finite(params->fall_rate_ps) ||
        !svsdp_finite(initial)) {
        return SVSDP_E_PARAM;
    }
    state->out = initial;
    return SVSDP_OK;
}

void svsdp_rate_limiter_step(const svsdp_rate_limiter_params_t *params,
                             svsdp_rate_limiter_state_t *state,
                             const svsdp_rate_limiter_inputs_t *in,
                             svsdp_rate_limiter_outputs_t *out) {
    out->flags = 0u;
    if (!svsdp_finite(in->u) || !svsdp_finite(in->dt_s) || !(in->dt_s > SVSDP_R(0.0))) {
        out->flags |= SVSDP_FLAG_INPUT_INVALID;
        out->out = state->out;
        return;
    }
    const svsdp_real up = state->out + params->rise_rate_ps * in->dt_s;
    const svsdp_real down = state->out - params->fall_rate_ps * in->dt_s;
    svsdp_real y = in->u;
    if (y > up) {
        y = up;
        out->flags |= SVSDP_FLAG_RATE_LIMITED;
    } else if (y < down) {
        y = down;
        out->flags |= SVSDP_FLAG_RATE_LIMITED;
    }
    state->out = y;
    out->out = y;
}
