/* First- and second-order low-pass filters (svsdp/filter.h). */
#include "svsdp/filter.h"

#include <stddef.h>

#include "filter_core.h"

/* 1 - exp(-x) loses all precision for small x in float; expm1 does not.
 * (Local until types.h has the wrapper.) */
#ifdef SVSDP_REAL_FLOAT
#define svsdp_expm1 expm1f
#else
#define svsdp_expm1 expm1
#endif

static int valid_dt(svsdp_real dt_s) {
    return svsdp_finite(dt_s) && dt_s > SVSDP_R(0.0);
}

/* ---- First order ------------------------------------------------------ */

int svsdp_lowpass1_init(const svsdp_lowpass1_params_t *params,
                        svsdp_lowpass1_state_t *state, svsdp_real initial) {
    if (params == NULL || state == NULL) {
        return SVSDP_E_NULL;
    }
    if (!svsdp_finite(params->tau_s) || !(params->tau_s > SVSDP_R(0.0)) ||
        !svsdp_finite(initial)) {
        return SVSDP_E_PARAM;
    }
    state->y = initial;
    state->dt_s = SVSDP_R(0.0);
    state->alpha = SVSDP_R(0.0);
    return SVSDP_OK;
}

void svsdp_lowpass1_step(const svsdp_lowpass1_params_t *params,
                         svsdp_lowpass1_state_t *state,
                         const svsdp_lowpass1_inputs_t *in,
                         svsdp_lowpass1_outputs_t *out) {
    out->y = state->y;
    out->flags = SVSDP_FLAG_INPUT_INVALID;
    if (!svsdp_finite(in->u) || !valid_dt(in->dt_s)) {
        return;
    }
    if (in->dt_s != state->dt_s) {
        state->alpha = -svsdp_expm1(-in->dt_s / params->tau_s);
        state->dt_s = in->dt_s;
    }
    const svsdp_real y = state->y + state->alpha * (in->u - state->y);
    if (!svsdp_finite(y)) {
        return; /* u - y overflowed */
    }
    state->y = y;
    out->y = y;
    out->flags = 0u;
}

/* ---- Second order ----------------------------------------------------- */

int svsdp_lowpass2_init(const svsdp_lowpass2_params_t *params,
                        svsdp_lowpass2_state_t *state, svsdp_real initial) {
    if (params == NULL || state == NULL) {
        return SVSDP_E_NULL;
    }
    if (!svsdp_finite(params->wn_radps) || !(params->wn_radps > SVSDP_R(0.0)) ||
        !svsdp_finite(params->zeta) || !(params->zeta > SVSDP_R(0.0)) ||
        !svsdp_finite(initial)) {
        return SVSDP_E_PARAM;
    }
    state->y = initial;
    state->dy_ps = SVSDP_R(0.0);
    state->u = initial;
    state->dt_s = SVSDP_R(0.0);
    state->c_yd = state->c_yu = state->c_du = state->c_dd = SVSDP_R(0.0);
    return SVSDP_OK;
}

void svsdp_lowpass2_step(const svsdp_lowpass2_params_t *params,
                         svsdp_lowpass2_state_t *state,
                         const svsdp_lowpass2_inputs_t *in,
                         svsdp_lowpass2_outputs_t *out) {
    if (!svsdp_finite(in->u) || !valid_dt(in->dt_s)) {
        out->y = state->y;
        out->flags = SVSDP_FLAG_INPUT_INVALID;
        return;
    }
    svsdp_lowpass2_core(params, state, in, out);
}
