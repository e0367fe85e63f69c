/*
 * svsdp/filter.h - first- and second-order low-pass filters, unit DC gain.
 * Cost of every step: O(1), no loops, no allocation. The coefficients depend
 * on dt_s and are cached in the state: a step costs one exp() (lowpass1) or
 * one tan() (lowpass2) only when dt_s differs from the previous call's, so
 * pass the nominal period rather than a jittering measured one. Because of
 * that cache, params are constant after _init: call _init again (or set the
 * state's dt_s to 0) after changing them.
 */
#ifndef SVSDP_FILTER_H
#define SVSDP_FILTER_H

#include "svsdp/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- First order: y' = (u - y) / tau ------------------------------------
 * Exact zero-order-hold discretization: each call holds u for dt_s,
 *   y += (1 - exp(-dt_s / tau_s)) * (u - y),
 * and returns y at the end of that interval (scipy's dlsim output of the
 * ZOH system advanced by one sample). For a constant u the output equals
 * the continuous solution at every call, whatever the sequence of dt_s. */
typedef struct {
    svsdp_real tau_s;      /* > 0, time constant */
} svsdp_lowpass1_params_t;

typedef struct {
    svsdp_real y;          /* last output */
    svsdp_real dt_s;       /* period of the cached alpha; 0 = none yet */
    svsdp_real alpha;      /* 1 - exp(-dt_s / tau_s) */
} svsdp_lowpass1_state_t;

typedef struct {
    svsdp_real u;
    svsdp_real dt_s;       /* > 0, time since the last call */
} svsdp_lowpass1_inputs_t;

typedef struct {
    svsdp_real y;
    unsigned flags;        /* INPUT_INVALID */
} svsdp_lowpass1_outputs_t;

/* Check params and start in steady state, y = u = initial. Returns
 * SVSDP_OK, SVSDP_E_NULL or SVSDP_E_PARAM (tau_s <= 0 or a NaN/inf). */
int svsdp_lowpass1_init(const svsdp_lowpass1_params_t *params,
                        svsdp_lowpass1_state_t *state, svsdp_real initial);

/* One cycle; both output fields are written on every path. A non-finite u
 * or dt_s, or dt_s <= 0 (or an overflow): y = the last output, flags =
 * SVSDP_FLAG_INPUT_INVALID, the state unchanged. */
void svsdp_lowpass1_step(const svsdp_lowpass1_params_t *params,
                         svsdp_lowpass1_state_t *state,
                         const svsdp_lowpass1_inputs_t *in,
                         svsdp_lowpass1_outputs_t *out);

/* ---- Second order: H(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2) -------------
 * Tustin (bilinear) transform prewarped at wn,
 *   s = wn / tan(wn dt_s / 2) * (z - 1) / (z + 1),
 * so the discrete gain and phase at wn equal the continuous ones
 * (1 / (2 zeta), -90 deg). It is realized as the trapezoidal rule on the
 * states (y, dy) of the analog prototype rather than as a direct form: the
 * states keep their meaning when dt_s changes, so a new period continues
 * the output smoothly (a direct form's delay states would jump).
 * Valid periods: 0 < wn * dt_s / 2 < 0.95 * pi / 2. */
typedef struct {
    svsdp_real wn_radps;   /* > 0, natural (and prewarp) frequency */
    svsdp_real zeta;       /* > 0, damping ratio */
} svsdp_lowpass2_params_t;

typedef struct {
    svsdp_real y;          /* last output */
    svsdp_real dy_ps;      /* prototype's dy/dt (y units per s) */
    svsdp_real u;          /* last valid input (trapezoidal rule) */
    svsdp_real dt_s;       /* period of the cached coefficients; 0 = none */
    svsdp_real c_yd;       /* coefficients for dt_s, set by the step */
    svsdp_real c_yu;
    svsdp_real c_du;
    svsdp_real c_dd;
} svsdp_lowpass2_state_t;

typedef struct {
    svsdp_real u;
    svsdp_real dt_s;       /* > 0, time since the last call */
} svsdp_lowpass2_inputs_t;

typedef struct {
    svsdp_real y;
    unsigned flags;        /* INPUT_INVALID */
} svsdp_lowpass2_outputs_t;

/* Check params and start in steady state, y = u = initial, dy = 0.
 * Returns SVSDP_OK, SVSDP_E_NULL or SVSDP_E_PARAM (wn_radps <= 0,
 * zeta <= 0 or a NaN/inf). */
int svsdp_lowpass2_init(const svsdp_lowpass2_params_t *params,
                        svsdp_lowpass2_state_t *state, svsdp_real initial);

/* One cycle; both output fields are written on every path. A non-finite u
 * or dt_s, dt_s <= 0 or dt_s at or beyond the Nyquist margin above (or an
 * overflow): y = the last output, flags = SVSDP_FLAG_INPUT_INVALID, the
 * state (and the cached coefficients) unchanged. */
void svsdp_lowpass2_step(const svsdp_lowpass2_params_t *params,
                         svsdp_lowpass2_state_t *state,
                         const svsdp_lowpass2_inputs_t *in,
                         svsdp_lowpass2_outputs_t *out);

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_FILTER_H */
