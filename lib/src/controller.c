/* The composed drive controller (svsdp/controller.h). */
#include "svsdp/controller.h"

#include <stddef.h>

#include "svsdp/limit.h"
#include "block_cores.h"
#include "decoupler_core.h"
#include "level_core.h"
#include "limit_core.h"
#include "minmax.h"
#include "motion_core.h"
#include "supervisor_core.h"
#include "trajectory_core.h"
#include "valve_core.h"

/* The force path out of line: inlined, its registers spill on the motion
 * path every cycle too (1452 -> 1448 instructions per step). */
#if defined(__GNUC__)
#define SVSDP_OUT_OF_LINE __attribute__((noinline))
#else
#define SVSDP_OUT_OF_LINE
#endif


/* The trajectory and its reference at rest at x. */
static void rest_at(const svsdp_controller_params_t *p, svsdp_controller_state_t *s, svsdp_real x) {
    (void)svsdp_trajectory_init(&p->trajectory, &s->trajectory, x);
    s->reference.x_m = x;
    s->reference.v_mps = s->reference.a_mps2 = s->reference.j_mps3 = SVSDP_R(0.0);
    s->reference.moving = 0;
    s->reference.flags = 0u;
}

/* The pressurizing motion from its first amplitude, about x_m. */
static void start_dither(const svsdp_controller_params_t *p, svsdp_controller_state_t *s, svsdp_real x_m) {
    s->dither_center_m = x_m;
    s->dither_amplitude_m = p->pressurize_dither_m;
    s->dither_deficit_Pa = SVSDP_R(-1.0);
    s->dither_direction = 1;
    s->dither_strokes = 0;
}

int svsdp_controller_init(const svsdp_controller_params_t *p, svsdp_controller_state_t *s, svsdp_real x0_m) {
    if (p == NULL || s == NULL) {
        return SVSDP_E_NULL;
    }
    int rc = svsdp_decoupler_check(&p->decoupler);
    if (rc == SVSDP_OK) rc = svsdp_valve_check(&p->valve);
    if (rc == SVSDP_OK) rc = svsdp_motion_init(&p->motion, &s->motion);
    if (rc == SVSDP_OK) rc = svsdp_level_init(&p->level, &s->level);
    if (rc == SVSDP_OK) rc = svsdp_supervisor_init(&p->supervisor, &s->supervisor);
    if (rc == SVSDP_OK) rc = svsdp_force_check(&p->force);
    if (rc != SVSDP_OK) {
        return rc;
    }
    const svsdp_real x0 = svsdp_fmin(svsdp_fmax(x0_m, p->trajectory.x_min_m), p->trajectory.x_max_m);
    rc = svsdp_trajectory_init(&p->trajectory, &s->trajectory, x0);
    if (rc != SVSDP_OK) {
        return rc;
    }
    rest_at(p, s, x0);
    const svsdp_real margin = p->valve_capacity_margin;
    if (!svsdp_finite(margin) || !(margin > SVSDP_R(0.0)) || margin > SVSDP_R(1.0) ||
        !svsdp_finite(p->safe_valve_a_cmd) || p->safe_valve_a_cmd < SVSDP_R(0.0) || p->safe_valve_a_cmd > SVSDP_R(1.0) ||
        !svsdp_finite(p->safe_valve_b_cmd) || p->safe_valve_b_cmd < SVSDP_R(0.0) || p->safe_valve_b_cmd > SVSDP_R(1.0) ||
        !svsdp_finite(p->pressurize_dither_m) || p->pressurize_dither_m < SVSDP_R(0.0) ||
        !svsdp_finite(p->pressurize_dither_max_m) || p->pressurize_dither_max_m < p->pressurize_dither_m ||
        !svsdp_finite(p->pressurize_period_s) || !(p->pressurize_period_s > SVSDP_R(0.0)) ||
        p->load_hold_concept < SVSDP_HOLD_NONE || p->load_hold_concept > SVSDP_HOLD_PVLH ||
        !svsdp_finite(p->hold_valve_settle_s) || !(p->hold_valve_settle_s > SVSDP_R(0.0))) {
        return SVSDP_E_PARAM;
    }
    const svsdp_real positive[] = {p->speed_limit_radps, p->pressure_limit_Pa, p->pressure_limit_time_constant_s,
                                   p->quick_stop_a_mps2, p->quick_stop_j_mps3};
    for (size_t i = 0; i < sizeof positive / sizeof positive[0]; ++i) {
        if (!svsdp_finite(positive[i]) || !(positive[i] > SVSDP_R(0.0))) {
            return SVSDP_E_PARAM;
        }
    }
    if (!svsdp_finite(p->p1_leakage_m3psPa) || p->p1_leakage_m3psPa < SVSDP_R(0.0) ||
        !svsdp_finite(p->p2_leakage_m3psPa) || p->p2_leakage_m3psPa < SVSDP_R(0.0) ||
        !svsdp_finite(p->tank_pressure_Pa)) {
        return SVSDP_E_PARAM;
    }
    s->hold_phase = SVSDP_HOLD_PHASE_OFF;
    s->hold_timer_s = SVSDP_R(0.0);
    svsdp_scm_init(&s->scm);
    s->hold_x_m = x0;
    s->resume_target_m = x0;
    s->move_limits = p->trajectory;
    start_dither(p, s, x0);
    s->last_x_ref_m = x0;
    s->last_wm_ref_radps = SVSDP_R(0.0);
    s->last_q_av_ref_m3ps = SVSDP_R(0.0);
    s->pressure_limited = 0;
    s->stop_planned = -1;
    s->force_active = 0;
    s->last_ql_m3ps = SVSDP_R(0.0);
    s->velocity_mps = SVSDP_R(0.0);
    svsdp_force_start(&p->force, &s->force, x0, SVSDP_R(0.0), SVSDP_R(0.0));
    return SVSDP_OK;
}

/* Into force control without a bump: the position reference rests where
 * the piston is (for the switch back), the force ramp starts at the
 * measured force, the force loop's integral at the load flow commanded
 * last. */
static void enter_force(const svsdp_controller_params_t *p, svsdp_controller_state_t *s,
                        const svsdp_controller_inputs_t *in) {
    const int ok = svsdp_finite(in->x_m) && svsdp_finite(in->pA_Pa) && svsdp_finite(in->pB_Pa);
    const svsdp_real x = ok ? in->x_m : s->hold_x_m; /* invalid: the fault reaction follows this cycle */
    svsdp_w2_t g;
    svsdp_decoupler_w2(&p->decoupler, x, ok ? in->pA_Pa : SVSDP_R(0.0), ok ? in->pB_Pa : SVSDP_R(0.0), &g);
    rest_at(p, s, x);
    s->hold_x_m = x;
    svsdp_force_start(&p->force, &s->force, x, p->decoupler.area_a_m2 * g.pL_Pa, s->last_ql_m3ps);
    s->force_active = 1;
}

/* Back to position control without a bump: the reference at the actual
 * position, the static-load estimate at the present load pressure (the
 * damping term starts at 0) and the position integrator at the load flow
 * commanded last, so the motion loop's first QL is the force loop's last. */
static void leave_force(const svsdp_controller_params_t *p, svsdp_controller_state_t *s,
                        const svsdp_controller_inputs_t *in) {
    const int ok = svsdp_finite(in->x_m) && svsdp_finite(in->pA_Pa) && svsdp_finite(in->pB_Pa);
    const svsdp_real x = ok ? in->x_m : s->hold_x_m;
    rest_at(p, s, x);
    s->hold_x_m = x;
    s->resume_target_m = x; /* a RESUME after a HOLD from FORCE stays here */
    s->last_x_ref_m = x;
    if (ok) {
        svsdp_w2_t g;
        svsdp_decoupler_w2(&p->decoupler, in->x_m, in->pA_Pa, in->pB_Pa, &g);
        s->motion.pL_load_Pa = g.pL_Pa;
        s->motion.load_known = 1;
    }
    (void)svsdp_pi_init(&p->motion.position_pi, &s->motion.pi, s->last_ql_m3ps / p->decoupler.area_a_m2);
    s->motion.ql_m3ps = s->last_ql_m3ps;
    s->force_active = 0;
}

/* The speed of the pressurizing strokes: 4 amplitude / period, within the
 * trajectory's limit. */
static svsdp_real dither_speed_mps(const svsdp_controller_params_t *p, const svsdp_controller_state_t *s) {
    return svsdp_fmin(p->trajectory.v_max_mps, SVSDP_R(4.0) * s->dither_amplitude_m / p->pressurize_period_s);
}

/* PRESSURIZING moves the piston back and forth about where ENABLE found it:
 * every stroke pumps oil in (Delta w > 0 in both directions) at a rate that
 * grows with its speed, while the pumps leak it out at a rate that grows with
 * the pressure, so under a large load, or with a worn pump, a fixed motion
 * stalls below pset. The strokes are rest-to-rest moves of the trajectory
 * generator (the motion controller gets their velocity and acceleration, the
 * piston follows them closely and ends at rest); after every two strokes the
 * pressure deficit max(pset - pA, pset - pB) is compared with the one two
 * strokes before and, unless it fell by half, the amplitude doubles,
 * up to pressurize_dither_max_m; the speed is 4 amplitude / period.
 * Once both pressures reach pset a last stroke returns to the centre, and
 * the supervisor goes READY there (sup.stopped). Targets stay within the
 * software end limits, or within where the piston started. Called at rest. */
static void plan_dither_stroke(const svsdp_controller_params_t *p, svsdp_controller_state_t *s,
                               const svsdp_controller_inputs_t *in) {
    const svsdp_real pset = p->supervisor.pset_Pa;
    svsdp_real target = s->dither_center_m;
    if (!s->supervisor.pset_reached && !(in->pA_Pa >= pset && in->pB_Pa >= pset)) {
        if (s->dither_strokes >= 2) {
            const svsdp_real deficit = svsdp_fmax(pset - in->pA_Pa, pset - in->pB_Pa);
            if (s->dither_deficit_Pa >= SVSDP_R(0.0) && deficit > SVSDP_R(0.5) * s->dither_deficit_Pa) {
                s->dither_amplitude_m = svsdp_fmin(SVSDP_R(2.0) * s->dither_amplitude_m, p->pressurize_dither_max_m);
            }
            s->dither_deficit_Pa = deficit;
            s->dither_strokes = 0;
        }
        target += (svsdp_real)s->dither_direction * s->dither_amplitude_m;
        s->dither_direction = -s->dither_direction;
        s->dither_strokes += 1;
    }
    svsdp_trajectory_params_t limits = p->trajectory;
    limits.x_min_m = svsdp_fmin(limits.x_min_m, s->dither_center_m);
    limits.x_max_m = svsdp_fmax(limits.x_max_m, s->dither_center_m);
    limits.v_max_mps = dither_speed_mps(p, s);
    target = svsdp_fmin(svsdp_fmax(target, limits.x_min_m), limits.x_max_m);
    if (limits.v_max_mps > SVSDP_R(0.0)) {
        (void)svsdp_trajectory_start(&limits, &s->trajectory, target);
    }
}

/* A MOVE's own limits (0: the params'); 0 when one is out of range. */
static int read_move_limits(const svsdp_controller_params_t *p, const svsdp_controller_inputs_t *in,
                            svsdp_trajectory_params_t *limits) {
    const svsdp_real asked[3] = {in->move_v_max_mps, in->move_a_max_mps2, in->move_j_max_mps3};
    svsdp_real *const limit[3] = {&limits->v_max_mps, &limits->a_max_mps2, &limits->j_max_mps3};
    *limits = p->trajectory;
    for (int i = 0; i < 3; ++i) {
        if (!(asked[i] >= SVSDP_R(0.0) && asked[i] <= *limit[i])) {
            return 0; /* also NaN */
        }
        if (asked[i] > SVSDP_R(0.0)) {
            *limit[i] = asked[i];
        }
    }
    return 1;
}

/* Requests that touch the trajectory, applied after the supervisor accepted. */
static svsdp_refusal_t handle_request(const svsdp_controller_params_t *p, svsdp_controller_state_t *s,
                                      const svsdp_controller_inputs_t *in, unsigned present) {
    if (in->request == SVSDP_REQUEST_NONE) {
        return SVSDP_REFUSAL_NONE; /* as the supervisor's answer, without the call */
    }
    if (in->request == SVSDP_REQUEST_RESUME && s->supervisor.state == SVSDP_STATE_HOLD && s->trajectory.moving) {
        return SVSDP_REFUSAL_NOT_IN_THIS_STATE; /* the stop of the HOLD is still running */
    }
    if (in->request == SVSDP_REQUEST_MOVE && s->supervisor.state == SVSDP_STATE_READY && svsdp_finite(in->target_m)) {
        svsdp_trajectory_params_t limits;
        if (!read_move_limits(p, in, &limits)) {
            return SVSDP_REFUSAL_MOVE_LIMIT_INVALID;
        }
    }
    if (in->request == SVSDP_REQUEST_FORCE && s->supervisor.state == SVSDP_STATE_HOLD &&
        s->hold_phase != SVSDP_HOLD_PHASE_OFF) {
        return SVSDP_REFUSAL_NOT_IN_THIS_STATE; /* load-hold valves hold: the pumps have no say */
    }
    const svsdp_real setpoint = in->request == SVSDP_REQUEST_FORCE ? in->force_N : in->target_m;
    const svsdp_refusal_t refusal =
        svsdp_supervisor_request(&p->supervisor, &s->supervisor, in->request, setpoint, in->stale, present);
    if (refusal != SVSDP_REFUSAL_NONE) {
        return refusal;
    }
    if (s->force_active && s->supervisor.state != SVSDP_STATE_FORCE) {
        leave_force(p, s, in); /* before a MOVE plans from the reference */
    }
    switch (in->request) {
    case SVSDP_REQUEST_ENABLE:
        /* start from where the piston is, also outside the end limits: no
         * jump in the reference, no motion nobody asked for */
        rest_at(p, s, in->x_m);
        s->hold_x_m = in->x_m;
        start_dither(p, s, in->x_m);
        s->stop_planned = -1;
        break;
    case SVSDP_REQUEST_MOVE:
        s->resume_target_m = in->target_m;
        (void)read_move_limits(p, in, &s->move_limits); /* checked above */
        (void)svsdp_trajectory_start(&s->move_limits, &s->trajectory, in->target_m);
        break;
    case SVSDP_REQUEST_HOLD:
        (void)svsdp_trajectory_stop(&p->trajectory, &s->trajectory);
        break;
    case SVSDP_REQUEST_FORCE:
        if (!s->force_active) {
            enter_force(p, s, in);
        }
        svsdp_force_set(&p->force, &s->force, in->force_N);
        break;
    case SVSDP_REQUEST_RESUME:
        if (p->load_hold_concept == SVSDP_HOLD_PVLH && s->hold_phase != SVSDP_HOLD_PHASE_OFF) {
            s->hold_phase = SVSDP_HOLD_PHASE_OPENING; /* the move starts once the valves are open */
            s->hold_timer_s = SVSDP_R(0.0);
        } else {
            s->hold_phase = SVSDP_HOLD_PHASE_OFF;
            (void)svsdp_trajectory_start(&s->move_limits, &s->trajectory, s->resume_target_m);
        }
        break;
    default:
        break;
    }
    return SVSDP_REFUSAL_NONE;
}

/* A controlled stop (STOPPING) decelerates along the trajectory's fastest
 * stop, planned again when its category becomes stronger: STOP 1 with the
 * quick-stop limits. */
static void plan_stop(const svsdp_controller_params_t *p, svsdp_controller_state_t *s) {
    const svsdp_supervisor_state_t *su = &s->supervisor;
    if (su->state != SVSDP_STATE_STOPPING) {
        s->stop_planned = -1;
        return;
    }
    if (s->stop_planned >= 0 && s->stop_planned <= su->stop_category) {
        return;
    }
    svsdp_trajectory_params_t limits = p->trajectory;
    if (su->stop_category == SVSDP_STOP_1) {
        limits.a_max_mps2 = p->quick_stop_a_mps2;
        limits.j_max_mps3 = p->quick_stop_j_mps3;
    }
    (void)svsdp_trajectory_stop(&limits, &s->trajectory);
    s->stop_planned = su->stop_category;
}

/* The bounds of the load flow that keep a blocked piston's chamber
 * pressures at or below the limit (docs/control.md "Pressure limit"). With
 * the level pressure held, a load flow QL into a blocked piston raises pA at
 * QL H / (C_L (alpha + H)) and pB at -QL / (C_L (alpha + H)); the bounds
 * make each approach the limit as a first-order lag. */
static void pressure_bounds(const svsdp_controller_params_t *p, const svsdp_w2_t *g, svsdp_real cap_m3pPa,
                            svsdp_real pA_Pa, svsdp_real pB_Pa, svsdp_real *ql_lo, svsdp_real *ql_hi) {
    const svsdp_real k = cap_m3pPa * (g->alpha + g->h) / p->pressure_limit_time_constant_s;
    *ql_hi = k / g->h * (p->pressure_limit_Pa - pA_Pa);
    *ql_lo = -k * (p->pressure_limit_Pa - pB_Pa);
}

/* The lower bound of QH that keeps both valve flows within the capacity
 * margin, for the feasibility bound qh_max; root_a and root_b are
 * svsdp_valve_root_drop of pA and pB. */
static inline svsdp_real qh_min_at(const svsdp_controller_params_t *p, const svsdp_w2_t *g, svsdp_real qh_max,
                                   svsdp_real root_a, svsdp_real root_b) {
    const svsdp_real ah = g->alpha + g->h;
    const svsdp_real cap_a = p->valve_capacity_margin * svsdp_valve_flow_at(&p->valve, SVSDP_R(1.0), root_a);
    const svsdp_real cap_b = p->valve_capacity_margin * svsdp_valve_flow_at(&p->valve, SVSDP_R(1.0), root_b);
    /* QAV = alpha/(alpha+H)^2 (qh_max - QH) <= cap_a and QBV = H QAV <= cap_b */
    return qh_max - ah * ah / g->alpha * svsdp_fmin(cap_a, cap_b / g->h);
}

void svsdp_controller_qh_bounds(const svsdp_controller_params_t *p, svsdp_scm_state_t *scm, const svsdp_w2_t *g,
                                svsdp_real ql_m3ps, svsdp_real pA_Pa, svsdp_real pB_Pa, svsdp_real *qh_min_m3ps,
                                svsdp_real *qh_max_m3ps) {
    const svsdp_real qh_max = svsdp_w1_qh_max(&p->decoupler, scm, g, ql_m3ps);
    *qh_min_m3ps = qh_min_at(p, g, qh_max, svsdp_valve_root_drop(&p->valve, pA_Pa),
                             svsdp_valve_root_drop(&p->valve, pB_Pa));
    *qh_max_m3ps = qh_max;
}

/* The hold phase after this cycle's stop and valve timing (see the header). */
static void advance_hold(const svsdp_controller_params_t *p, svsdp_controller_state_t *s, int stopped,
                         svsdp_real dt_s) {
    if (p->load_hold_concept == SVSDP_HOLD_NONE) {
        return;
    }
    switch (s->hold_phase) {
    case SVSDP_HOLD_PHASE_OFF:
        if (s->supervisor.state == SVSDP_STATE_HOLD && stopped) {
            s->hold_phase = p->load_hold_concept == SVSDP_HOLD_PVLH ? SVSDP_HOLD_PHASE_CLOSING : SVSDP_HOLD_PHASE_HELD;
            s->hold_timer_s = SVSDP_R(0.0);
        }
        break;
    case SVSDP_HOLD_PHASE_CLOSING:
        s->hold_timer_s += dt_s;
        if (s->hold_timer_s >= p->hold_valve_settle_s) {
            s->hold_phase = SVSDP_HOLD_PHASE_HELD;
        }
        break;
    case SVSDP_HOLD_PHASE_OPENING:
        s->hold_timer_s += dt_s;
        if (s->hold_timer_s >= p->hold_valve_settle_s) {
            s->hold_phase = SVSDP_HOLD_PHASE_OFF;
            (void)svsdp_trajectory_start(&s->move_limits, &s->trajectory, s->resume_target_m);
        }
        break;
    default:
        break;
    }
}

/* PVLH valves: closed while CLOSING/HELD; open otherwise. */
static svsdp_real hold_valve_cmd(const svsdp_controller_params_t *p, const svsdp_controller_state_t *s) {
    const int closed = p->load_hold_concept == SVSDP_HOLD_PVLH &&
                       (s->hold_phase == SVSDP_HOLD_PHASE_CLOSING || s->hold_phase == SVSDP_HOLD_PHASE_HELD);
    return closed ? SVSDP_R(0.0) : SVSDP_R(1.0);
}

/* The bound of the load flow that brings the piston force to the load
 * limit as a first-order lag (the pressure limit's time constant) and no
 * further: |pL| <= F_lim / Ap with C_L dpL/dt = QL - Ap v, so the flow that
 * moves the piston (v: the measured velocity) is let through and only what
 * would build the load pressure beyond the limit is bounded. Returns the
 * side bounded (+1, -1) or 0. */
SVSDP_OUT_OF_LINE static int load_bound(const svsdp_controller_params_t *p, const svsdp_w2_t *g, svsdp_real cap_m3pPa,
                      svsdp_real limit_N, svsdp_real v_mps, svsdp_real *ql) {
    const svsdp_real f = svsdp_finite(limit_N) && limit_N > SVSDP_R(0.0) ? limit_N : SVSDP_R(0.0);
    const svsdp_real ap = p->decoupler.area_a_m2;
    const svsdp_real pl_max = f / ap;
    const svsdp_real k = cap_m3pPa / p->pressure_limit_time_constant_s;
    const svsdp_real hi = ap * v_mps + k * (pl_max - g->pL_Pa), lo = ap * v_mps + k * (-pl_max - g->pL_Pa);
    if (*ql > hi) {
        *ql = hi;
        return 1;
    }
    if (*ql < lo) {
        *ql = lo;
        return -1;
    }
    return 0;
}

/* FORCE: the force loop's load flow; the force outputs and the lost-contact
 * monitor's verdict. */
SVSDP_OUT_OF_LINE static svsdp_real force_flow(const svsdp_controller_params_t *p, svsdp_controller_state_t *s,
                             const svsdp_controller_inputs_t *in, const svsdp_w2_t *g, svsdp_real *cap_m3pPa,
                             int *contact_lost, unsigned *flags, svsdp_controller_outputs_t *out) {
    svsdp_real kad;
    svsdp_motion_schedule(&p->motion, &p->decoupler, g, &kad, cap_m3pPa);
    const svsdp_force_inputs_t fin = {in->x_m, g->pL_Pa, p->decoupler.area_a_m2, *cap_m3pPa, in->dt_s,
                                      s->pressure_limited};
    svsdp_force_outputs_t fout;
    svsdp_force_step(&p->force, &s->force, &fin, &fout);
    *contact_lost = fout.contact_lost;
    *flags = fout.flags;
    out->force_ref_N = fout.force_ref_N;
    out->pL_load_Pa = s->motion.pL_load_Pa;
    return fout.ql_m3ps;
}

static void safe_outputs(const svsdp_controller_params_t *p, svsdp_controller_outputs_t *out) {
    out->drive_enable = 0;
    out->wm_ref_radps = SVSDP_R(0.0);
    out->valve_a_cmd = p->safe_valve_a_cmd;
    out->valve_b_cmd = p->safe_valve_b_cmd;
    /* with PVLH valves a disabled or faulted drive keeps the load clamped */
    out->hold_valve_a_cmd = out->hold_valve_b_cmd =
        p->load_hold_concept == SVSDP_HOLD_PVLH ? SVSDP_R(0.0) : SVSDP_R(1.0);
    out->ql_m3ps = out->qh_m3ps = out->qh_max_m3ps = SVSDP_R(0.0);
    out->q_av_ref_m3ps = out->q_bv_ref_m3ps = SVSDP_R(0.0);
}

void svsdp_controller_step(const svsdp_controller_params_t *p, svsdp_controller_state_t *s,
                           const svsdp_controller_inputs_t *in, svsdp_controller_outputs_t *out) {
    out->flags = 0u;
    const svsdp_decoupler_params_t *dec = &p->decoupler;
    svsdp_supervisor_inputs_t sup;
    sup.x_m = in->x_m;
    sup.pA_Pa = in->pA_Pa;
    sup.pB_Pa = in->pB_Pa;
    sup.wm_radps = in->wm_radps;
    sup.stale = in->stale;
    sup.held = in->held;
    sup.drive_status = in->drive_status;
    sup.wm_ref_radps = s->last_wm_ref_radps;
    /* the piston speed the pumps imply: P1 (and P2 when w >= 0) into A, less
     * their leakage and valve A; and how much of it compresses the oil in A instead (summed
     * over the cross-check's window: V_A / beta times the pressure change) */
    const int p2_delivers = in->wm_radps >= SVSDP_R(0.0);
    const svsdp_real k_a = dec->p1_displacement_m3prad + (p2_delivers ? dec->p2_displacement_m3prad : SVSDP_R(0.0));
    const svsdp_real leak_a = p->p1_leakage_m3psPa + (p2_delivers ? p->p2_leakage_m3psPa : SVSDP_R(0.0));
    sup.pump_velocity_mps =
        (k_a * in->wm_radps - leak_a * (in->pA_Pa - p->tank_pressure_Pa) - s->last_q_av_ref_m3ps) / dec->area_a_m2;
    sup.compression_velocity_mps = SVSDP_R(0.0);
    /* W2 at the measurement: for the compression here and the control below */
    svsdp_w2_t g;
    svsdp_w2_inline(dec, in->x_m, in->pA_Pa, in->pB_Pa, &g);
    const int dt_ok = svsdp_finite(in->dt_s) && in->dt_s > SVSDP_R(0.0);
    if (s->supervisor.have_last && dt_ok) {
        sup.compression_velocity_mps = g.volume_a_m3 / p->motion.bulk_modulus_Pa *
                                       (in->pA_Pa - s->supervisor.last_pA_Pa) / in->dt_s / dec->area_a_m2;
    }
    sup.following_error_m = s->last_x_ref_m - in->x_m;
    sup.following_suspended = s->pressure_limited != 0;
    sup.move_finished = 0;
    sup.contact_lost = 0;
    sup.stopped = 0;
    sup.external_faults = in->external_faults;
    sup.control_faults = 0u;
    sup.dt_s = in->dt_s;
    if (!svsdp_finite(sup.following_error_m)) {
        sup.following_error_m = SVSDP_R(0.0);
    }
    /* the monitors with this cycle's sample, for the supervisor's step: in
     * place unless a request is to be applied in between */
    svsdp_supervisor_state_t copy;
    svsdp_supervisor_state_t *advanced = in->request == SVSDP_REQUEST_NONE ? &s->supervisor : &copy;
    unsigned present = svsdp_supervisor_check_advance(&p->supervisor, &s->supervisor, &sup, advanced);
    out->refusal = (int32_t)handle_request(p, s, in, present);
    /* no request took effect: the supervisor's state is still the one its check advanced */
    const int as_checked = in->request == SVSDP_REQUEST_NONE || out->refusal != (int32_t)SVSDP_REFUSAL_NONE;
    plan_stop(p, s);

    const int measured_ok = (present & SVSDP_FAULT_SENSOR_INVALID) == 0u && dt_ok;
    /* a STOP 1 or STOP 2 reaction decelerates under control: only the
     * others stop the control at once */
    const unsigned stop0_present = present & ~(p->supervisor.stop1_faults | p->supervisor.stop2_faults);
    if (!in->load_limit_active) {
        s->velocity_mps = SVSDP_R(0.0); /* only the load limit needs it: no cost without one */
    } else if (measured_ok && s->supervisor.have_last) {
        /* the piston velocity (the load limit lets the flow that moves it
         * through), smoothed by the drive's lag only: a slower estimate lags
         * a piston the load decelerates and lets the force overshoot */
        const svsdp_real v_raw = (in->x_m - s->supervisor.last_x_m) / (s->supervisor.last_x_age_s + in->dt_s);
        s->velocity_mps += in->dt_s / (p->motion.drive_lag_s + in->dt_s) * (v_raw - s->velocity_mps);
    }
    if (!measured_ok) {
        svsdp_w2_inline(dec, s->hold_x_m, SVSDP_R(0.0), SVSDP_R(0.0), &g);
    }
    out->pL_Pa = g.pL_Pa;
    out->pH_Pa = g.pH_Pa;
    out->h = g.h;
    /* the piston force; its reference is the force loop's in FORCE, else this */
    out->force_N = out->force_ref_N = dec->area_a_m2 * g.pL_Pa;
    int limited = 0;

    if (svsdp_drive_enabled_inline(&s->supervisor) && measured_ok && stop0_present == 0u) {
        /* the reference at the measurement time; the trajectory then
         * advances to the next cycle's time */
        if (s->supervisor.state == SVSDP_STATE_PRESSURIZING && !s->trajectory.moving) {
            plan_dither_stroke(p, s, in);
        }
        const svsdp_trajectory_outputs_t tout = s->reference;
        const svsdp_trajectory_inputs_t tin = {in->dt_s};
        const int in_force = s->supervisor.state == SVSDP_STATE_FORCE;
        /* a move yields to the pressure or load limit: its time stands still */
        if (!(s->pressure_limited != 0 && s->supervisor.state == SVSDP_STATE_TRACKING)) {
            svsdp_trajectory_step_inline(&p->trajectory, &s->trajectory, &tin, &s->reference);
        }
        advance_hold(p, s, !tout.moving && !s->trajectory.moving, in->dt_s);
        /* after advance_hold: the end of OPENING starts the resumed move */
        sup.move_finished = !tout.moving && !s->trajectory.moving && s->hold_phase == SVSDP_HOLD_PHASE_OFF;
        sup.stopped = !tout.moving && !s->trajectory.moving;
        const svsdp_real x_ref = tout.x_m;
        out->x_ref_m = in_force ? in->x_m : x_ref; /* force control holds no position */
        out->v_ref_mps = tout.v_mps;
        out->a_ref_mps2 = tout.a_mps2;

        out->hold_valve_a_cmd = out->hold_valve_b_cmd = hold_valve_cmd(p, s);
        out->pL_load_Pa = s->motion.pL_load_Pa;
        if (s->hold_phase == SVSDP_HOLD_PHASE_HELD) {
            /* the valves hold: motor stopped, proportional valves shut, the
             * loops' states frozen for a bumpless resume */
            out->wm_ref_radps = SVSDP_R(0.0);
            out->valve_a_cmd = out->valve_b_cmd = SVSDP_R(0.0);
            out->ql_m3ps = out->qh_m3ps = out->qh_max_m3ps = SVSDP_R(0.0);
            out->q_av_ref_m3ps = out->q_bv_ref_m3ps = SVSDP_R(0.0);
            out->pH_ref_Pa = SVSDP_R(0.0); /* no level control while held */
            out->kad_m3psPa = SVSDP_R(0.0);
        } else {
            /* motion (or force): QL, within the load and pressure limits' bounds */
            /* the blocks' input checks once (lib/src/block_cores.h): W2 for
             * motion, W1 and level, x_m and dt_s by measured_ok; a failed check
             * takes the checked step, for the same outputs */
            const int g_finite = svsdp_w2_finite_inline(&g);
            svsdp_real ql, cap;
            unsigned block_flags;
            unsigned limit_flag = 0u; /* the bound that holds QL: the pressure limit's wins */
            if (in_force) {
                ql = force_flow(p, s, in, &g, &cap, &sup.contact_lost, &block_flags, out);
                out->kad_m3psPa = SVSDP_R(0.0);
            } else {
                svsdp_motion_inputs_t min;
                min.x_ref_m = x_ref;
                min.v_ref_mps = tout.v_mps;
                min.a_ref_mps2 = tout.a_mps2;
                min.j_ref_mps3 = tout.j_mps3;
                min.x_m = in->x_m;
                min.dt_s = in->dt_s;
                min.pi_hold = s->pressure_limited;
                svsdp_motion_outputs_t mout;
                if (g_finite && svsdp_finite4(min.x_ref_m, min.v_ref_mps, min.a_ref_mps2, min.j_ref_mps3)) {
                    svsdp_motion_core(&p->motion, dec, &s->motion, &g, &min, &mout);
                } else {
                    svsdp_motion_step(&p->motion, dec, &s->motion, &g, &min, &mout);
                }
                out->kad_m3psPa = mout.kad_m3psPa;
                ql = mout.ql_m3ps;
                cap = mout.capacitance_m3pPa;
                block_flags = mout.flags;
                if (in->load_limit_active) {
                    limited = load_bound(p, &g, cap, in->load_limit_N, s->velocity_mps, &ql);
                    limit_flag = limited != 0 ? (unsigned)SVSDP_FLAG_LOAD_LIMITED : 0u;
                }
            }
            svsdp_real ql_lo, ql_hi;
            pressure_bounds(p, &g, cap, in->pA_Pa, in->pB_Pa, &ql_lo, &ql_hi);
            if (ql > ql_hi) {
                ql = ql_hi;
                limited = 1;
                limit_flag = (unsigned)SVSDP_FLAG_PRESSURE_LIMITED;
            }
            if (ql < ql_lo) {
                ql = ql_lo; /* both over the limit: B's bound wins (lower pressures on either side) */
                limited = -1;
                limit_flag = (unsigned)SVSDP_FLAG_PRESSURE_LIMITED;
            }

            /* level: QH within the feasibility bound and the valve capacity
             * (svsdp_controller_qh_bounds, with W1 evaluated once: the SCM,
             * the speed and qh_max now, the valve flows for the QH below) */
            svsdp_w1_t w1;
            if (g_finite && svsdp_finite(ql)) {
                svsdp_w1_core(dec, &s->scm, &g, ql, SVSDP_R(0.0), &w1);
            } else {
                svsdp_decoupler_w1(dec, &s->scm, &g, ql, SVSDP_R(0.0), &w1);
            }
            const svsdp_real qh_max = isnan(w1.qh_max_m3ps) ? SVSDP_R(0.0) : w1.qh_max_m3ps; /* svsdp_w1_qh_max */
            /* the valves' pressure drops, for their capacity here and their commands below */
            const svsdp_real root_a = svsdp_valve_root_drop(&p->valve, in->pA_Pa);
            const svsdp_real root_b = svsdp_valve_root_drop(&p->valve, in->pB_Pa);
            const svsdp_real qh_min = qh_min_at(p, &g, qh_max, root_a, root_b);
            /* pressurizing strokes swing pL by twice the force they need
             * (friction at their speed, the mass at the acceleration limit):
             * the level keeps both chambers up on either stroke, not on this
             * one only (else what one stroke pumps in, the valves let out on
             * the next) */
            svsdp_real spread = SVSDP_R(0.0);
            if (s->supervisor.state == SVSDP_STATE_PRESSURIZING) {
                const svsdp_real v = dither_speed_mps(p, s);
                const svsdp_motion_params_t *mo = &p->motion;
                spread = SVSDP_R(2.0) *
                         (mo->coulomb_friction_N + mo->viscous_friction_Nspm * v + mo->moving_mass_kg * p->trajectory.a_max_mps2) /
                         dec->area_a_m2;
            }
            svsdp_level_inputs_t lin = {qh_min, qh_max, in->dt_s, spread};
            svsdp_level_outputs_t lout;
            if (g_finite && svsdp_finite4(qh_min, qh_max, spread, SVSDP_R(0.0)) && spread >= SVSDP_R(0.0)) {
                svsdp_level_core(&p->level, &s->level, &g, &lin, &lout);
            } else {
                svsdp_level_step(&p->level, &s->level, &g, &lin, &lout);
            }

            /* W1, the speed limit and the valve inversion */
            svsdp_w1_with_qh_inline(&g, lout.qh_m3ps, &w1);
            unsigned vflags = 0u;
            out->valve_a_cmd = svsdp_valve_command_at(&p->valve, w1.q_av_m3ps, in->pA_Pa, root_a, &vflags);
            out->valve_b_cmd = svsdp_valve_command_at(&p->valve, w1.q_bv_m3ps, in->pB_Pa, root_b, &vflags);
            out->wm_ref_radps = svsdp_saturate_inline(w1.wm_radps, -p->speed_limit_radps, p->speed_limit_radps,
                                                      SVSDP_R(0.0), &vflags);
            out->ql_m3ps = ql;
            out->qh_m3ps = lout.qh_m3ps;
            out->qh_max_m3ps = qh_max;
            out->pH_ref_Pa = lout.pH_ref_Pa;
            out->q_av_ref_m3ps = w1.q_av_m3ps;
            out->q_bv_ref_m3ps = w1.q_bv_m3ps;
            out->flags |= block_flags | lout.flags | (vflags & ~(unsigned)SVSDP_FLAG_INPUT_INVALID) | limit_flag;
            if (!svsdp_finite(w1.wm_radps) || !svsdp_finite(out->valve_a_cmd) || !svsdp_finite(out->valve_b_cmd) ||
                ((block_flags | lout.flags | vflags) & SVSDP_FLAG_INPUT_INVALID) != 0u) {
                present |= SVSDP_FAULT_CONTROL_INVALID;
            }
        }
    } else {
        if (svsdp_drive_enabled_inline(&s->supervisor) && stop0_present == 0u) {
            present |= SVSDP_FAULT_CONTROL_INVALID; /* enabled but no valid dt: cannot control */
        }
        safe_outputs(p, out);
        out->x_ref_m = svsdp_finite(in->x_m) ? in->x_m : s->hold_x_m;
        out->v_ref_mps = out->a_ref_mps2 = SVSDP_R(0.0);
        out->pH_ref_Pa = SVSDP_R(0.0);
        out->kad_m3psPa = SVSDP_R(0.0);
        out->pL_load_Pa = s->motion.pL_load_Pa;
    }
    s->pressure_limited = limited;

    const int was_pressurizing = s->supervisor.state == SVSDP_STATE_PRESSURIZING;
    if (as_checked) {
        svsdp_supervisor_step_advanced(&p->supervisor, &s->supervisor, advanced, &sup, present);
    } else {
        svsdp_supervisor_step(&p->supervisor, &s->supervisor, &sup, present);
    }
    if (s->force_active && s->supervisor.state != SVSDP_STATE_FORCE) {
        leave_force(p, s, in); /* a fault, or the lost-contact stop */
    }
    plan_stop(p, s); /* a fault reaction's stop starts with the next cycle */
    if (was_pressurizing && s->supervisor.state == SVSDP_STATE_READY) {
        /* hold where the pressurizing motion left the piston: no step in the error */
        rest_at(p, s, in->x_m);
        out->x_ref_m = in->x_m;
    }
    if (s->supervisor.state != SVSDP_STATE_HOLD && s->hold_phase != SVSDP_HOLD_PHASE_OPENING) {
        s->hold_phase = SVSDP_HOLD_PHASE_OFF; /* a fault, stop or disable ends any hold */
    }
    out->hold_phase = s->hold_phase;
    out->drive_enable = svsdp_drive_enabled_inline(&s->supervisor);
    if (!out->drive_enable) {
        safe_outputs(p, out);
        if (!svsdp_finite(out->x_ref_m)) {
            out->x_ref_m = s->hold_x_m;
        }
    }
    s->last_x_ref_m = out->x_ref_m;
    s->last_wm_ref_radps = out->wm_ref_radps;
    s->last_q_av_ref_m3ps = out->q_av_ref_m3ps;
    s->last_ql_m3ps = out->ql_m3ps;
    out->state = s->supervisor.state;
    out->force_end = s->supervisor.force_end;
    out->faults = s->supervisor.faults;
}
