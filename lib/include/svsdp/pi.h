/*
 * svsdp/pi.h - PI controller with clamping anti-windup, dynamic output
 * limits, tracking and bumpless transfer.
 * Cost of every step: O(1), one division, no loops, no allocation.
 *
 * Control law of one automatic step k (e = error, dt = this call's dt_s):
 *   p_k   = kp * e_k
 *   out_k = clamp(p_k + I_k, lo_k, hi_k)
 *   I_k+1 = I_k + kp / ti_s * e_k * dt      (forward Euler)
 * so out_k uses the integral accumulated by the calls before it, and the
 * dt_s given with a call is taken as the length of the step it starts.
 * Unsaturated: out_k = kp*e_k + I_0 + kp/ti_s * sum_{j<k} e_j*dt_j.
 * The integral is kept in output units, so changing kp or ti_s between
 * calls changes only future increments, never the present integral.
 *
 * Anti-windup (clamping / conditional integration): while out_k is clamped
 * at hi_k the integral does not grow, and it is pulled down to at most hi_k
 * (likewise at lo_k). So after any saturation, even one caused by a limit
 * that shrank below the integral, the output leaves the limit in the first
 * cycle the error changes sign. While the output is inside its limits the
 * integral is left alone, even when it lies outside [lo_k, hi_k] (e.g.
 * after tracking with a large kp*e): clamping it there would make a bump.
 */
#ifndef SVSDP_PI_H
#define SVSDP_PI_H

#include "svsdp/types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    svsdp_real kp;        /* >= 0, output units per error unit */
    svsdp_real ti_s;      /* > 0, integral (reset) time */
    svsdp_real out_min;   /* static output limits, out_min < out_max */
    svsdp_real out_max;
} svsdp_pi_params_t;

typedef struct {
    svsdp_real integral;  /* I of the next step (output units) */
    svsdp_real out;       /* last output, held on invalid input */
} svsdp_pi_state_t;

typedef struct {
    svsdp_real error;       /* setpoint - measurement (error units) */
    svsdp_real dt_s;        /* > 0, time since the last call */
    svsdp_real lo;          /* this cycle's dynamic limits, intersected with */
    svsdp_real hi;          /* [out_min, out_max]; pass those for none */
    int track;              /* nonzero: out follows track_value */
    svsdp_real track_value; /* output to follow; read only while tracking */
} svsdp_pi_inputs_t;

typedef struct {
    svsdp_real out;
    svsdp_real p_part;    /* kp * error */
    svsdp_real i_part;    /* integral used for out; out = p + i unless SATURATED */
    unsigned flags;       /* SATURATED, INPUT_INVALID */
} svsdp_pi_outputs_t;

/* Check params and start with out = integral = initial_out clamped into
 * [out_min, out_max] (so zero error keeps the output there).
 * Returns SVSDP_OK, SVSDP_E_NULL, or SVSDP_E_PARAM (a NaN/inf value,
 * kp < 0, ti_s <= 0 or out_min >= out_max). */
int svsdp_pi_init(const svsdp_pi_params_t *params, svsdp_pi_state_t *state,
                  svsdp_real initial_out);

/* Explicit preset of the integral (output units), e.g. to start from a
 * known feed-forward value; the step never calls it. The next output is
 * kp*e + value, clamped. Returns SVSDP_OK, SVSDP_E_NULL or SVSDP_E_PARAM
 * (value not finite). */
int svsdp_pi_set_integral(svsdp_pi_state_t *state, svsdp_real value);

/* One cycle.
 * Limits: lo > hi is treated as lo = hi = their midpoint; then both are
 * clamped into [out_min, out_max], so the static limits always win.
 * Tracking (track != 0): out = clamp(track_value) and the integral becomes
 * out - kp*error, so the first automatic step after it gives the same
 * output if the error has not changed (bumpless); no integration.
 * Every output field is written on every path.
 * Invalid input: error, dt_s, lo, hi (and track_value while tracking) not
 * finite, dt_s <= 0, or a result that overflows: out = the last output,
 * p_part = 0, i_part = the integral, the state is unchanged and
 * SVSDP_FLAG_INPUT_INVALID is set. */
void svsdp_pi_step(const svsdp_pi_params_t *params, svsdp_pi_state_t *state,
                   const svsdp_pi_inputs_t *in, svsdp_pi_outputs_t *out);

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_PI_H */
