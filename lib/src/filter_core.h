/* The second-order low-pass step without its input checks (svsdp/filter.h),
 * inline for the level controller, which has checked them. Preconditions:
 * u finite, dt_s finite and > 0. svsdp_lowpass2_step is the checks and
 * this. Private: not installed. */
#ifndef SVSDP_SRC_FILTER_CORE_H
#define SVSDP_SRC_FILTER_CORE_H

#include "svsdp/filter.h"

#define SVSDP_PI SVSDP_R(3.14159265358979323846)

/* Trapezoidal rule on x = (y, dy), x' = A x + B u, with the step prewarped
 * to 2 g, g = tan(wn dt / 2) / wn; its transfer function is exactly the
 * prewarped bilinear one. Solved for the increments (better in float):
 *   d   = u_prev + u - 2 y
 *   y  += (2 g dy + K^2 d) / a0
 *   dy += (K wn d - (4 zeta K + 2 K^2) dy) / a0
 * with K = wn g, a0 = 1 + 2 zeta K + K^2. */
static inline void svsdp_lowpass2_coefficients(const svsdp_lowpass2_params_t *params,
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

static inline void svsdp_lowpass2_core(const svsdp_lowpass2_params_t *params, svsdp_lowpass2_state_t *state,
                                       const svsdp_lowpass2_inputs_t *in, svsdp_lowpass2_outputs_t *out) {
    out->y = state->y;
    out->flags = SVSDP_FLAG_INPUT_INVALID;
    /* tan() blows up at half the sampling frequency; keep a 5 % margin. */
    if (!(SVSDP_R(0.5) * params->wn_radps * in->dt_s < SVSDP_R(0.95) * SVSDP_PI / SVSDP_R(2.0))) {
        return;
    }
    if (in->dt_s != state->dt_s) {
        svsdp_lowpass2_coefficients(params, state, in->dt_s);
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

#endif /* SVSDP_SRC_FILTER_CORE_H */
