/* The trajectory's step inline (svsdp/trajectory.h), for the controller:
 * a call costs more than the step (the live floating-point registers are
 * spilled). svsdp_trajectory_step is this. Private: not installed. */
#ifndef SVSDP_SRC_TRAJECTORY_CORE_H
#define SVSDP_SRC_TRAJECTORY_CORE_H

#include "svsdp/trajectory.h"

/* State after tau of constant jerk j from (x, v, a), in closed form. */
static inline void svsdp_trajectory_advance(svsdp_real tau, svsdp_real j, svsdp_real *x, svsdp_real *v,
                                            svsdp_real *a) {
    *x += tau * (*v + tau * (SVSDP_R(0.5) * *a + tau * j / SVSDP_R(6.0)));
    *v += tau * (*a + SVSDP_R(0.5) * tau * j);
    *a += tau * j;
}

/* The plan at time t (0 <= t < duration): position absolute. */
static inline void svsdp_trajectory_evaluate(const svsdp_trajectory_state_t *s, svsdp_real t,
                                             svsdp_trajectory_outputs_t *o) {
    int k = SVSDP_TRAJECTORY_SEGMENTS - 1;
    while (k > 0 && t < s->seg_t0_s[k]) {
        --k;
    }
    svsdp_real x = s->seg_x_m[k], v = s->seg_v_mps[k], a = s->seg_a_mps2[k];
    svsdp_trajectory_advance(t - s->seg_t0_s[k], s->seg_j_mps3[k], &x, &v, &a);
    o->x_m = s->x_start_m + x;
    o->v_mps = v;
    o->a_mps2 = a;
    o->j_mps3 = s->seg_j_mps3[k];
}

/* The output of the present time: the plan, or the rest position after it. */
static inline void svsdp_trajectory_output(const svsdp_trajectory_state_t *s, svsdp_trajectory_outputs_t *o) {
    if (s->moving) {
        svsdp_trajectory_evaluate(s, s->t_s, o);
    } else {
        o->x_m = s->x_end_m;
        o->v_mps = SVSDP_R(0.0);
        o->a_mps2 = SVSDP_R(0.0);
        o->j_mps3 = SVSDP_R(0.0);
    }
    o->moving = s->moving;
}

static inline void svsdp_trajectory_step_inline(const svsdp_trajectory_params_t *params,
                                                svsdp_trajectory_state_t *state,
                                                const svsdp_trajectory_inputs_t *in,
                                                svsdp_trajectory_outputs_t *out) {
    (void)params;
    out->flags = 0u;
    if (!svsdp_finite(in->dt_s) || !(in->dt_s > SVSDP_R(0.0))) {
        out->flags |= SVSDP_FLAG_INPUT_INVALID;
    } else if (state->moving) {
        /* Kahan sum: the time error stays ~1 ulp(t) over any number of steps */
        const svsdp_real y = in->dt_s - state->t_comp_s;
        const svsdp_real t = state->t_s + y;
        state->t_comp_s = (t - state->t_s) - y;
        state->t_s = t;
        if (!(t < state->duration_s)) {
            state->moving = 0; /* at rest exactly at x_end_m from now on */
        }
    }
    svsdp_trajectory_output(state, out);
}

#endif /* SVSDP_SRC_TRAJECTORY_CORE_H */
