/*
 * svsdp/trajectory.h - jerk-limited (7-segment S-curve) point-to-point
 * position reference for the cylinder.
 *
 * svsdp_trajectory_start plans a time-optimal rest-to-rest move under
 * |v| <= v_max, |a| <= a_max, |j| <= j_max:
 *
 *   jerk  +j  0  -j  0  -j  0  +j        segment durations
 *         Tj Tca Tj  Tv Tj Tca Tj        Tj  = a_peak / j_max
 *                                        Tca = v_peak / a_peak - Tj
 *                                        Tv  = D / v_max - (Tj + Tca + Tj)
 *
 * A long move (distance D >= v_max (v_max / a_max + a_max / j_max) and
 * v_max j_max >= a_max^2) takes T = D / v_max + v_max / a_max + a_max / j_max.
 * Shorter moves drop the cruise (v_max not reached) and then the constant-
 * acceleration segments (a_max not reached): their durations come from one
 * sqrt or one cbrt. svsdp_trajectory_stop replaces the move with the fastest
 * jerk-limited stop from the present velocity and acceleration (at most three
 * segments); the position then ends where the stop ends.
 *
 * svsdp_trajectory_step evaluates the plan in closed form: each segment is a
 * cubic in the time since the segment's start, from the state at that start
 * (computed once by the planner). Nothing is integrated step by step, so
 * there is no drift; after the plan's end the output is exactly the rest
 * position (x_target for a move) with v = a = j = 0.
 *
 * Precision (matters in the float build): positions inside a plan are
 * relative to its start and added to it only at the output, so the position
 * error is a few ulp of |x| (float: ulp 6e-8 m at 0.7 m) whatever the length
 * of the move; the time since the plan's start is a compensated (Kahan) sum
 * of dt_s, so its error stays about one ulp of t (float: 1e-6 s at 10 s)
 * instead of growing with the number of steps (a plain float sum of 250 us
 * steps is 2.6 ms short after 10 s). Keep float plans below about 100 s
 * (ulp(t) must stay far below dt_s) and do not build with -ffast-math (it
 * may drop the compensation).
 *
 * Units: m, m/s, m/s^2, m/s^3, s. Cost: start O(1) with at most one sqrt and
 * one cbrt, stop O(1) with one sqrt; step O(1) (a search over 7 segments and
 * one cubic); no loops over time, no allocation.
 */
#ifndef SVSDP_TRAJECTORY_H
#define SVSDP_TRAJECTORY_H

#include "svsdp/types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SVSDP_TRAJECTORY_SEGMENTS 7

typedef struct {
    svsdp_real v_max_mps;    /* > 0, speed limit */
    svsdp_real a_max_mps2;   /* > 0, acceleration limit (both signs) */
    svsdp_real j_max_mps3;   /* > 0, jerk limit (both signs) */
    svsdp_real x_min_m;      /* allowed targets: [x_min_m, x_max_m], */
    svsdp_real x_max_m;      /* x_min_m <= x_max_m, both finite */
} svsdp_trajectory_params_t;

/* The current plan (a move or a stop); at rest when moving == 0. Written by
 * init, start, stop and step only. */
typedef struct {
    svsdp_real x_start_m;    /* absolute position at the plan's start */
    svsdp_real x_end_m;      /* absolute position at its end: the rest position */
    svsdp_real t_s;          /* time since the plan's start */
    svsdp_real t_comp_s;     /* Kahan compensation of t_s */
    svsdp_real duration_s;   /* planned total time */
    /* segment k starts at seg_t0_s[k] with this state (x relative to
     * x_start_m) and has constant jerk seg_j_mps3[k] */
    svsdp_real seg_t0_s[SVSDP_TRAJECTORY_SEGMENTS];
    svsdp_real seg_x_m[SVSDP_TRAJECTORY_SEGMENTS];
    svsdp_real seg_v_mps[SVSDP_TRAJECTORY_SEGMENTS];
    svsdp_real seg_a_mps2[SVSDP_TRAJECTORY_SEGMENTS];
    svsdp_real seg_j_mps3[SVSDP_TRAJECTORY_SEGMENTS];
    int moving;              /* 1 while a plan runs (t_s < duration_s) */
} svsdp_trajectory_state_t;

typedef struct {
    svsdp_real dt_s;         /* time since the last call, > 0 */
} svsdp_trajectory_inputs_t;

typedef struct {
    svsdp_real x_m;          /* position reference */
    svsdp_real v_mps;        /* its velocity */
    svsdp_real a_mps2;       /* its acceleration */
    svsdp_real j_mps3;       /* its jerk (of the segment the sample is in) */
    int moving;              /* 1 while a move or stop runs, else 0 */
    unsigned flags;          /* INPUT_INVALID */
} svsdp_trajectory_outputs_t;

/* Check params and rest at x0_m (any finite position; it need not be inside
 * the target range). Returns SVSDP_OK, SVSDP_E_NULL, or SVSDP_E_PARAM (a limit
 * <= 0 or not finite, x_min_m > x_max_m, a bound or x0_m not finite). */
int svsdp_trajectory_init(const svsdp_trajectory_params_t *params,
                          svsdp_trajectory_state_t *state, svsdp_real x0_m);

/* Plan a move from the rest position to x_target_m; the next step is its
 * first sample. A move to the rest position itself is OK and takes no time.
 * Returns SVSDP_OK, SVSDP_E_NULL, SVSDP_E_PARAM (x_target_m not finite or
 * outside [x_min_m, x_max_m], invalid params, or limits so extreme that the
 * plan overflows) or SVSDP_E_REQUEST (a move or stop is in progress: stop it
 * and wait for moving == 0). State unchanged unless SVSDP_OK. */
int svsdp_trajectory_start(const svsdp_trajectory_params_t *params,
                           svsdp_trajectory_state_t *state, svsdp_real x_target_m);

/* Replace the move in progress with the fastest stop the jerk and
 * acceleration limits allow from the present v and a; the rest position
 * becomes wherever the stop ends. Returns SVSDP_OK (also at rest, where it
 * does nothing), SVSDP_E_NULL, or SVSDP_E_PARAM (invalid params, or a stop
 * plan that overflows: then the move continues unchanged). The stop never
 * ends beyond the move's target (up to rounding: a stop during the braking
 * is the rest of the move). */
int svsdp_trajectory_stop(const svsdp_trajectory_params_t *params,
                          svsdp_trajectory_state_t *state);

/* One cycle: advance the time by dt_s and output the plan at that time;
 * every output field is written on every path. A non-finite or
 * non-positive dt_s does not advance the time: the output is held (the plan
 * at the unchanged time) with flags = SVSDP_FLAG_INPUT_INVALID. The
 * params are not read (the plan is in the state); they are passed for the
 * library's uniform signature. */
void svsdp_trajectory_step(const svsdp_trajectory_params_t *params,
                           svsdp_trajectory_state_t *state,
                           const svsdp_trajectory_inputs_t *in,
                           svsdp_trajectory_outputs_t *out);

/* Planned total time of the current plan (the move, or the stop after
 * svsdp_trajectory_stop), counted from its start; 0 for a NULL state. */
svsdp_real svsdp_trajectory_duration_s(const svsdp_trajectory_state_t *state);

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_TRAJECTORY_H */
