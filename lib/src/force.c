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
        !positive(p->speed_filter_s) || !positive(p->rate_max_Nps) || !positive(p->rate_change_Nps2) ||
        !svsdp_finite(p->force_min_N) || !svsdp_finite(p->force_max_N) || !(p->force_min_N < SVSDP_R(0.0)) ||
        !(p->force_max_N > SVSDP_R(0.0))) {
        return SVSDP_E_PARAM;
    }
    return SVSDP_OK;
}

void svsdp_force_start(const svsdp_force_params_t *p, svsdp_force_state_t *s, svsdp_real x_m, svsdp_real force_N,
                       svsdp_real ql_m3ps) {
    const svsdp_real f0 = svsdp_fmin(svsdp_fmax(force_N, p->force_min_N), p->force_max_N);
    s->setpoint_N = s->target_N = f0;
    s->rate_Nps = SVSDP_R(0.0);
    s->integral_m3ps = svsdp_fmin(svsdp_fmax(ql_m3ps, -p->ql_max_m3ps), p->ql_max_m3ps);
    s->x_start_m = s->last_x_m = x_m;
    s->v_est_mps = SVSDP_R(0.0);
}

void svsdp_force_set(const svsdp_force_params_t *p, svsdp_force_state_t *s, svsdp_real target_N) {
    (void)p;
    s->target_N = target_N;
}

/* The setpoint's next rate: towards the target at most rate_max, slow
 * enough to stop there with rate_change (v^2 = 2 a d), changing by at most
 * rate_change dt; on arrival it rests at the target exactly. */
static void ramp(const svsdp_force_params_t *p, svsdp_force_state_t *s, svsdp_real dt_s) {
    const svsdp_real e = s->target_N - s->setpoint_N;
    if (e == SVSDP_R(0.0) && s->rate_Nps == SVSDP_R(0.0)) {
        return; /* at rest: no sqrt */
    }
    const svsdp_real a = p->rate_change_Nps2;
    const svsdp_real braking = svsdp_sqrt(SVSDP_R(2.0) * a * svsdp_fabs(e));
    const svsdp_real wanted = (e >= SVSDP_R(0.0) ? SVSDP_R(1.0) : -SVSDP_R(1.0)) * svsdp_fmin(p->rate_max_Nps, braking);
    const svsdp_real step = a * dt_s;
    s->rate_Nps += svsdp_fmin(svsdp_fmax(wanted - s->rate_Nps, -step), step);
    s->setpoint_N += s->rate_Nps * dt_s;
    if ((s->target_N - s->setpoint_N) * e <= SVSDP_R(0.0) && svsdp_fabs(s->rate_Nps) <= SVSDP_R(2.0) * step) {
        s->setpoint_N = s->target_N; /* arrived (or passed it by less than a cycle's braking) */
        s->rate_Nps = SVSDP_R(0.0);
    }
}

void svsdp_force_step(const svsdp_force_params_t *p, svsdp_force_state_t *s, const svsdp_force_inputs_t *in,
                      svsdp_force_outputs_t *out) {
    out->force_ref_N = s->setpoint_N;
    out->contact_lost = 0;
    if (!svsdp_finite(in->x_m) || !svsdp_finite(in->pL_Pa) || !positive(in->area_a_m2) ||
        !positive(in->capacitance_m3pPa) || !positive(in->dt_s)) {
        out->ql_m3ps = s->integral_m3ps;
        out->force_N = out->error_N = SVSDP_R(0.0);
        out->flags = SVSDP_FLAG_INPUT_INVALID;
        return;
    }
    const svsdp_real ap = in->area_a_m2;
    const svsdp_real c_eff = in->capacitance_m3pPa + ap * ap / p->contact_stiffness_Npm;
    const svsdp_real f_ref = s->setpoint_N, rate = s->rate_Nps; /* at this measurement's time */
    const svsdp_real e_Pa = f_ref / ap - in->pL_Pa;
    const svsdp_real kp = c_eff * p->crossover_radps; /* m^3/(s Pa) */
    const svsdp_real ql_raw = c_eff * rate / ap + kp * e_Pa + s->integral_m3ps;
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
    ramp(p, s, in->dt_s); /* the setpoint of the next cycle */
    out->ql_m3ps = ql;
    out->force_ref_N = f_ref;
    out->force_N = ap * in->pL_Pa;
    out->error_N = f_ref - out->force_N;
    out->contact_lost = svsdp_fabs(in->x_m - s->x_start_m) > p->window_m || svsdp_fabs(v_est) > p->speed_max_mps;
    out->flags = flags;
}
