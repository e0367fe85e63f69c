/* Force (load-pressure) control (svsdp/force.h). */
#include "svsdp/force.h"

#include <stddef.h>

#include "svsdp/limit.h"

static int positive(svsdp_real v) { return svsdp_finite(v) && v > SVSDP_R(0.0); }

int svsdp_force_check(const svsdp_force_params_t *p) {
    if (p == NULL) {
        return SVSDP_E_NULL;
    }
    if (!positive(p->crossover_radps) || !positive(p->ti_s) || !positive(p->contact_stiffness_Npm) ||
        !positive(p->ql_max_m3ps) || !positive(p->window_m) || !positive(p->speed_max_mps) ||
        !positive(p->speed_filter_s) || !svsdp_finite(p->ramp.x_min_m) || !svsdp_finite(p->ramp.x_max_m) ||
        !(p->ramp.x_min_m < SVSDP_R(0.0)) || !(p->ramp.x_max_m > SVSDP_R(0.0))) {
        return SVSDP_E_PARAM;
    }
    svsdp_trajectory_state_t probe;
    return svsdp_trajectory_init(&p->ramp, &probe, SVSDP_R(0.0));
}

void svsdp_force_start(const svsdp_force_params_t *p, svsdp_force_state_t *s, svsdp_real x_m, svsdp_real force_N,
                       svsdp_real ql_m3ps) {
    const svsdp_real f0 = svsdp_fmin(svsdp_fmax(force_N, p->ramp.x_min_m), p->ramp.x_max_m);
    (void)svsdp_trajectory_init(&p->ramp, &s->ramp, f0);
    s->setpoint.x_m = f0;
    s->setpoint.v_mps = s->setpoint.a_mps2 = s->setpoint.j_mps3 = SVSDP_R(0.0);
    s->setpoint.moving = 0;
    s->setpoint.flags = 0u;
    s->target_N = f0;
    s->integral_m3ps = svsdp_fmin(svsdp_fmax(ql_m3ps, -p->ql_max_m3ps), p->ql_max_m3ps);
    s->x_start_m = s->last_x_m = x_m;
    s->v_est_mps = SVSDP_R(0.0);
}

void svsdp_force_set(const svsdp_force_params_t *p, svsdp_force_state_t *s, svsdp_real target_N) {
    s->target_N = target_N;
    if (!s->ramp.moving) {
        (void)svsdp_trajectory_start(&p->ramp, &s->ramp, target_N);
    }
}

void svsdp_force_step(const svsdp_force_params_t *p, svsdp_force_state_t *s, const svsdp_force_inputs_t *in,
                      svsdp_force_outputs_t *out) {
    out->force_ref_N = s->setpoint.x_m;
    out->contact_lost = 0;
    if (!svsdp_finite(in->x_m) || !svsdp_finite(in->pL_Pa) || !positive(in->area_a_m2) ||
        !positive(in->capacitance_m3pPa) || !positive(in->dt_s)) {
        out->ql_m3ps = s->integral_m3ps;
        out->force_N = out->error_N = SVSDP_R(0.0);
        out->flags = SVSDP_FLAG_INPUT_INVALID;
        return;
    }
    /* the setpoint at the measurement time; the ramp then advances (a target
     * that came during a ramp starts when it has ended) */
    const svsdp_trajectory_outputs_t sp = s->setpoint;
    if (!s->ramp.moving && s->target_N != s->ramp.x_end_m) {
        (void)svsdp_trajectory_start(&p->ramp, &s->ramp, s->target_N);
    }
    const svsdp_trajectory_inputs_t tin = {in->dt_s};
    svsdp_trajectory_step(&p->ramp, &s->ramp, &tin, &s->setpoint);

    const svsdp_real ap = in->area_a_m2;
    const svsdp_real c_eff = in->capacitance_m3pPa + ap * ap / p->contact_stiffness_Npm;
    const svsdp_real e_Pa = sp.x_m / ap - in->pL_Pa;
    const svsdp_real kp = c_eff * p->crossover_radps; /* m^3/(s Pa) */
    const svsdp_real ql_raw = c_eff * sp.v_mps / ap + kp * e_Pa + s->integral_m3ps;
    unsigned flags = 0u;
    const svsdp_real ql = svsdp_saturate(ql_raw, -p->ql_max_m3ps, p->ql_max_m3ps, SVSDP_R(0.0), &flags);
    /* conditional integration: not further into a limit, here or downstream */
    const svsdp_real di = kp / p->ti_s * e_Pa * in->dt_s;
    const int blocked = ((ql_raw > p->ql_max_m3ps || in->hold > 0) && di > SVSDP_R(0.0)) ||
                        ((ql_raw < -p->ql_max_m3ps || in->hold < 0) && di < SVSDP_R(0.0));
    /* velocity estimate for the lost-contact monitor */
    const svsdp_real v_raw = (in->x_m - s->last_x_m) / in->dt_s;
    const svsdp_real v_est = s->v_est_mps + in->dt_s / (p->speed_filter_s + in->dt_s) * (v_raw - s->v_est_mps);
    if (!svsdp_finite(ql) || !svsdp_finite(v_est)) {
        out->ql_m3ps = s->integral_m3ps;
        out->force_N = out->error_N = SVSDP_R(0.0);
        out->flags = SVSDP_FLAG_INPUT_INVALID;
        return;
    }
    if (!blocked) {
        s->integral_m3ps += di;
    }
    s->last_x_m = in->x_m;
    s->v_est_mps = v_est;
    out->ql_m3ps = ql;
    out->force_ref_N = sp.x_m;
    out->force_N = ap * in->pL_Pa;
    out->error_N = sp.x_m - out->force_N;
    out->contact_lost = svsdp_fabs(in->x_m - s->x_start_m) > p->window_m || svsdp_fabs(v_est) > p->speed_max_mps;
    out->flags = flags;
}
