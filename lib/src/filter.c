/* First- and second-order low-pass filters (svsdp/filter.h). */
#include "svsdp/filter.h"

#include <stddef.h>

/* 1 - exp(-x) loses all precision for small x in float; expm1 does not.
 * (Local until types.h has the wrapper.) */
#ifdef SVSDP_REAL_FLOAT
#define svsdp_expm1 expm1f
#else
#define svsdp_expm1 expm1
#endif

#define SVSDP_PI SVSDP_R(3.14159265358979323846)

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

/* Trapezoidal rule on x = (y, dy), x' = A x + B u, with the step prewarped
 * to 2 g, g = tan(wn dt / 2) / wn; its transfer function is exactly the
 * prewarped bilinear one. Solved for the increments (better in float):
 *   d   = u_prev + u - 2 y
 *   y  += (2 g dy + K^2 d) / a0
 *   dy += (K wn d - (4 zeta K + 2 K^2) dy) / a0
 * with K = wn g, a0 = 1 + 2 zeta K + K^2. */
static void lowpass2_coefficients(const svsdp_lowpass2_params_t *params,
                                  svsdp_lowpass2_state_t *state, svsdp_real dt_s) {
    const svsdp_real wn = params->wn_radps;
    const svsdp_real k = svsdp_tan(SVSDP_R(0.5) * wn * dt_s);
    const svsdp_real a0 = SVSDP_R(1.0) + SVSDP_R(2.0) * params->zeta * k + k * k;
    state->c_yd = SVSDP_R(2.0) * k / (wn * a0);
    state->c_yu = k * k / a0;
    state->c_du = k * wn / a0;
    state->c_dd = (SVSDP_R(4.0) * params->zeta * k + SVSDP_R(2.0) * k * k) / a0;
    state->dt_s = dt_s;
}

void svsdp_lowpass2_step(const svsdp_lowpass2_params_t *params,
                         svsdp_lowpass2_state_t *state,
                         const svsdp_lowpass2_inputs_t *in,
                         svsdp_lowpass2_outputs_t *out) {
    out->y = state->y;
    out->flags = SVSDP_FLAG_INPUT_INVALID;
    /* tan() blows up at half the sampling frequency; keep a 5 % margin. */
    if (!svsdp_finite(in->u) || !valid_dt(in->dt_s) ||
        !(SVSDP_R(0.5) * params->wn_radps * in->dt_s < SVSDP_R(0.95) * SVSDP_PI / SVSDP_R(2.0))) {
        return;
    }
    if (in->dt_s != state->dt_s) {
        lowpass2_coefficients(params, state, in->dt_s);
    }
    const svsdp_real d = state->u + in->u - SVSDP_R(2.0) * state->y;
    const svsdp_real y = state->y + state->c_yd * state->dy_ps + state->c_yu * d;
    const svsdp_real dy = state->dy_ps + state->c_du * d - state->c_dd * state->dy_ps;
    if (!svsdp_finite(y) || !svsdp_finite(dy)) {
        return; /* overflow of huge finite inputs */
    }
    state->y = y;
    state->dy_ps = dy;
    state->u = in->u;
    out->y = y;
    out->flags = 0u;
}
