/* Jerk-limited point-to-point trajectory (svsdp/trajectory.h). */
#include "svsdp/trajectory.h"

#include <stddef.h>

#include "minmax.h"
#include "trajectory_core.h"

#define NSEG SVSDP_TRAJECTORY_SEGMENTS

static int params_ok(const svsdp_trajectory_params_t *p) {
    return p->v_max_mps > SVSDP_R(0.0) && svsdp_finite(p->v_max_mps) &&
           p->a_max_mps2 > SVSDP_R(0.0) && svsdp_finite(p->a_max_mps2) &&
           p->j_max_mps3 > SVSDP_R(0.0) && svsdp_finite(p->j_max_mps3) &&
           svsdp_finite(p->x_min_m) && svsdp_finite(p->x_max_m) && p->x_min_m <= p->x_max_m;
}

/* Rest at x_m: an empty plan. */
static void rest_at(svsdp_trajectory_state_t *s, svsdp_real x_m) {
    s->x_start_m = x_m;
    s->x_end_m = x_m;
    s->t_s = SVSDP_R(0.0);
    s->t_comp_s = SVSDP_R(0.0);
    s->duration_s = SVSDP_R(0.0);
    for (int k = 0; k < NSEG; ++k) {
        s->seg_t0_s[k] = SVSDP_R(0.0);
        s->seg_x_m[k] = SVSDP_R(0.0);
        s->seg_v_mps[k] = SVSDP_R(0.0);
        s->seg_a_mps2[k] = SVSDP_R(0.0);
        s->seg_j_mps3[k] = SVSDP_R(0.0);
    }
    s->moving = 0;
}

/* Build a plan into `plan` from (x0, v0, a0) with the given segment durations
 * and jerks; the start state is the caller's. Returns 0 when something
 * overflowed (the caller then keeps its old plan). */
static int build(svsdp_trajectory_state_t *plan, svsdp_real x0_m, svsdp_real v0, svsdp_real a0,
                 const svsdp_real dur[NSEG], const svsdp_real jerk[NSEG]) {
    svsdp_real t = SVSDP_R(0.0), x = SVSDP_R(0.0), v = v0, a = a0;
    rest_at(plan, x0_m);
    for (int k = 0; k < NSEG; ++k) {
        plan->seg_t0_s[k] = t;
        plan->seg_x_m[k] = x;
        plan->seg_v_mps[k] = v;
        plan->seg_a_mps2[k] = a;
        plan->seg_j_mps3[k] = jerk[k];
        svsdp_trajectory_advance(dur[k], jerk[k], &x, &v, &a);
        t += dur[k];
    }
    plan->duration_s = t;
    plan->x_end_m = x0_m + x;
    plan->moving = t > SVSDP_R(0.0);
    return svsdp_finite(t) && svsdp_finite(x) && svsdp_finite(v) && svsdp_finite(a) &&
           svsdp_finite(plan->x_end_m);
}

int svsdp_trajectory_init(const svsdp_trajectory_params_t *params,
                          svsdp_trajectory_state_t *state, svsdp_real x0_m) {
    if (params == NULL || state == NULL) {
        return SVSDP_E_NULL;
    }
    if (!params_ok(params) || !svsdp_finite(x0_m)) {
        return SVSDP_E_PARAM;
    }
    rest_at(state, x0_m);
    return SVSDP_OK;
}

int svsdp_trajectory_start(const svsdp_trajectory_params_t *params,
                           svsdp_trajectory_state_t *state, svsdp_real x_target_m) {
    if (params == NULL || state == NULL) {
        return SVSDP_E_NULL;
    }
    if (!params_ok(params) || !svsdp_finite(x_target_m) || x_target_m < params->x_min_m ||
        x_target_m > params->x_max_m) {
        return SVSDP_E_PARAM;
    }
    if (state->moving) {
        return SVSDP_E_REQUEST;
    }
    const svsdp_real vm = params->v_max_mps, am = params->a_max_mps2, jm = params->j_max_mps3;
    const svsdp_real delta = x_target_m - state->x_end_m;
    const svsdp_real d = svsdp_fabs(delta);
    const svsdp_real dir = delta < SVSDP_R(0.0) ? SVSDP_R(-1.0) : SVSDP_R(1.0);
    svsdp_real tj, tca, tv = SVSDP_R(0.0);
    /* Acceleration phase to v_max: a_max is reached only if v_max j >= a_max^2. */
    if (vm * jm >= am * am) {
        tj = am / jm;
        tca = vm / am - tj;
    } else {
        tj = svsdp_sqrt(vm / jm);
        tca = SVSDP_R(0.0);
    }
    const svsdp_real d_acc = vm * (tj + tj + tca); /* accelerating and braking */
    if (d >= d_acc) {
        tv = (d - d_acc) / vm;
    } else if (d >= SVSDP_R(2.0) * am * am * am / (jm * jm)) {
        /* v_max not reached, a_max is: peak v solves vp^2 + vp a^2/j - a d = 0
         * (written without the cancellation of the textbook root) */
        const svsdp_real b = am * am / jm;
        const svsdp_real vp = SVSDP_R(2.0) * am * d / (b + svsdp_sqrt(b * b + SVSDP_R(4.0) * am * d));
        tj = am / jm;
        tca = svsdp_fmax(vp / am - tj, SVSDP_R(0.0));
    } else {
        /* neither reached: four jerk segments, d = 2 j Tj^3 */
        tj = svsdp_cbrt(d / (SVSDP_R(2.0) * jm));
        tca = SVSDP_R(0.0);
    }
    const svsdp_real dur[NSEG] = {tj, tca, tj, tv, tj, tca, tj};
    const svsdp_real jerk[NSEG] = {dir * jm, SVSDP_R(0.0), -dir * jm, SVSDP_R(0.0),
                                   -dir * jm, SVSDP_R(0.0), dir * jm};
    svsdp_trajectory_state_t plan;
    if (!build(&plan, state->x_end_m, SVSDP_R(0.0), SVSDP_R(0.0), dur, jerk)) {
        return SVSDP_E_PARAM;
    }
    plan.x_end_m = x_target_m; /* exact, not the sum of the segments */
    *state = plan;
    return SVSDP_OK;
}

int svsdp_trajectory_stop(const svsdp_trajectory_params_t *params,
                          svsdp_trajectory_state_t *state) {
    if (params == NULL || state == NULL) {
        return SVSDP_E_NULL;
    }
    if (!params_ok(params)) {
        return SVSDP_E_PARAM;
    }
    if (!state->moving) {
        return SVSDP_OK;
    }
    const svsdp_real am = params->a_max_mps2, jm = params->j_max_mps3;
    svsdp_trajectory_outputs_t now;
    svsdp_trajectory_evaluate(state, state->t_s, &now);
    /* Brake in the direction of the velocity left after ramping a to 0 at
     * once; in that frame (v, a) the stop is: jerk -j to -ap, hold, +j to 0. */
    const svsdp_real v_ramp = now.v_mps + now.a_mps2 * svsdp_fabs(now.a_mps2) / (SVSDP_R(2.0) * jm);
    const svsdp_real dir = v_ramp < SVSDP_R(0.0) ? SVSDP_R(-1.0) : SVSDP_R(1.0);
    const svsdp_real v = dir * now.v_mps, a = dir * now.a_mps2;
    /* v + a^2/(2j) - ap^2/j - ap T2 = 0; ap >= -a because v_ramp >= 0 */
    const svsdp_real ap2 = svsdp_fmax(jm * v + SVSDP_R(0.5) * a * a, SVSDP_R(0.0));
    svsdp_real ap = svsdp_sqrt(ap2), t2 = SVSDP_R(0.0);
    if (ap > am) {
        t2 = (ap2 - am * am) / (jm * am);
        ap = am;
    }
    const svsdp_real dur[NSEG] = {svsdp_fmax((a + ap) / jm, SVSDP_R(0.0)), t2, ap / jm,
                                  SVSDP_R(0.0), SVSDP_R(0.0), SVSDP_R(0.0), SVSDP_R(0.0)};
    const svsdp_real jerk[NSEG] = {-dir * jm, SVSDP_R(0.0), dir * jm,
                                   SVSDP_R(0.0), SVSDP_R(0.0), SVSDP_R(0.0), SVSDP_R(0.0)};
    svsdp_trajectory_state_t plan;
    if (!build(&plan, now.x_m, now.v_mps, now.a_mps2, dur, jerk)) {
        return SVSDP_E_PARAM;
    }
    *state = plan;
    return SVSDP_OK;
}

void svsdp_trajectory_step(const svsdp_trajectory_params_t *params,
                           svsdp_trajectory_state_t *state,
                           const svsdp_trajectory_inputs_t *in,
                           svsdp_trajectory_outputs_t *out) {
    svsdp_trajectory_step_inline(params, state, in, out);
}

svsdp_real svsdp_trajectory_duration_s(const svsdp_trajectory_state_t *state) {
    return state == NULL ? SVSDP_R(0.0) : state->duration_s;
}
