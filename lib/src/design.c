/* Controller design from physical parameters (svsdp/design.h). */
#include "svsdp/design.h"

#include <stddef.h>

#ifdef SVSDP_REAL_FLOAT
#define svsdp_pow powf
#else
#define svsdp_pow pow
#endif

#define SCAN_POINTS 64

svsdp_real svsdp_design_bulk_modulus(const svsdp_design_model_t *m, svsdp_real p_Pa) {
    const svsdp_real pabs = p_Pa + m->atmospheric_pressure_Pa;
    const svsdp_real air = ((SVSDP_R(1.0) - m->air_fraction) / m->air_fraction *
                                svsdp_pow(pabs / m->atmospheric_pressure_Pa, SVSDP_R(1.0) / m->polytropic_index) +
                            SVSDP_R(1.0)) *
                           m->polytropic_index * pabs;
    return air * m->bulk_modulus_oil_Pa / (air + m->bulk_modulus_oil_Pa);
}

static int positive(svsdp_real v) { return svsdp_finite(v) && v > SVSDP_R(0.0); }

int svsdp_design(const svsdp_design_model_t *m, const svsdp_design_targets_t *t, svsdp_controller_params_t *p,
                 svsdp_design_report_t *report) {
    if (m == NULL || t == NULL || p == NULL) {
        return SVSDP_E_NULL;
    }
    const svsdp_real must_be_positive[] = {
        m->piston_diameter_m, m->rod_diameter_m, m->stroke_m, m->dead_volume_a_m3, m->dead_volume_b_m3,
        m->moving_mass_kg, m->bulk_modulus_oil_Pa, m->air_fraction, m->polytropic_index,
        m->atmospheric_pressure_Pa, m->valve_flow_coefficient, m->valve_natural_frequency_radps,
        m->valve_damping, m->drive_natural_frequency_radps, m->drive_damping, m->drive_speed_limit_radps,
        t->pset_Pa, t->motion_damping, t->motion_crossover_ratio, t->motion_corner_ratio,
        t->level_crossover_ratio, t->level_corner_ratio, t->level_filter_ratio, t->level_filter_damping,
        t->friction_velocity_mps, t->valve_dp_min_Pa, t->valve_capacity_margin, t->v_max_mps, t->a_max_mps2,
        t->j_max_mps3, t->following_error_max_m, t->pressure_max_Pa, t->pressure_rate_max_Paps,
        t->position_rate_max_mps, t->pressurize_timeout_s, t->pressurize_period_s, m->hold_valve_time_constant_s,
        t->force_crossover_ratio, t->force_corner_ratio, t->force_contact_stiffness_Npm, t->force_rate_max_Nps,
        t->force_ramp_rise_s, t->force_window_m, t->force_speed_max_mps};
    for (size_t i = 0; i < sizeof must_be_positive / sizeof must_be_positive[0]; ++i) {
        if (!positive(must_be_positive[i])) {
            return SVSDP_E_PARAM;
        }
    }
    if (!svsdp_finite(m->p1_leakage_m3psPa) || m->p1_leakage_m3psPa < SVSDP_R(0.0) ||
        !svsdp_finite(m->p2_leakage_m3psPa) || m->p2_leakage_m3psPa < SVSDP_R(0.0)) {
        return SVSDP_E_PARAM;
    }
    if (!(m->rod_diameter_m < m->piston_diameter_m) || m->load_hold_concept < SVSDP_HOLD_NONE ||
        m->load_hold_concept > SVSDP_HOLD_PVLH || !svsdp_finite(m->viscous_friction_Nspm) ||
        !svsdp_finite(m->coulomb_friction_N) || !svsdp_finite(t->end_margin_m) ||
        !(t->end_margin_m >= SVSDP_R(0.0)) || !(SVSDP_R(2.0) * t->end_margin_m < m->stroke_m)) {
        return SVSDP_E_PARAM;
    }
    const svsdp_real pi = SVSDP_R(3.14159265358979323846);
    const svsdp_real ap = pi / SVSDP_R(4.0) * m->piston_diameter_m * m->piston_diameter_m;
    const svsdp_real ar = ap - pi / SVSDP_R(4.0) * m->rod_diameter_m * m->rod_diameter_m;

    svsdp_decoupler_params_t *dec = &p->decoupler;
    dec->area_a_m2 = ap;
    dec->area_b_m2 = ar;
    dec->dead_volume_a_m3 = m->dead_volume_a_m3;
    dec->dead_volume_b_m3 = m->dead_volume_b_m3;
    dec->stroke_m = m->stroke_m;
    dec->p1_displacement_m3prad = m->p1_displacement_m3prad;
    dec->p2_displacement_m3prad = m->p2_displacement_m3prad;
    dec->p3_displacement_m3prad = m->p3_displacement_m3prad;
    dec->direction_hysteresis_radps = t->direction_hysteresis_radps;
    int rc = svsdp_decoupler_check(dec);
    if (rc != SVSDP_OK) {
        return rc;
    }
    const svsdp_real beta = svsdp_design_bulk_modulus(m, t->pset_Pa);

    /* motion: Kad schedule inputs and the slowest position */
    svsdp_motion_params_t *mo = &p->motion;
    mo->bulk_modulus_Pa = beta;
    mo->moving_mass_kg = m->moving_mass_kg;
    mo->viscous_friction_Nspm = m->viscous_friction_Nspm;
    mo->coulomb_friction_N = m->coulomb_friction_N;
    mo->friction_velocity_mps = t->friction_velocity_mps;
    mo->damping_ratio = t->motion_damping;
    mo->drive_lag_s = SVSDP_R(2.0) * m->drive_damping / m->drive_natural_frequency_radps;

    svsdp_real w_min = SVSDP_R(0.0), x_slow = SVSDP_R(0.0), h_slow = SVSDP_R(0.0), kad_slow = SVSDP_R(0.0);
    svsdp_real ql_per_speed_min = SVSDP_R(0.0);
    for (int i = 0; i < SCAN_POINTS; ++i) {
        svsdp_w2_t g;
        svsdp_decoupler_w2(dec, m->stroke_m * (svsdp_real)i / (svsdp_real)(SCAN_POINTS - 1), SVSDP_R(0.0),
                           SVSDP_R(0.0), &g);
        svsdp_real kad, cap;
        svsdp_motion_schedule(mo, dec, &g, &kad, &cap);
        const svsdp_real w = svsdp_sqrt(ap * ap / (m->moving_mass_kg * cap));
        /* QL per rad/s in the weaker (negative) direction: H (K1w + K3w/H)/(alpha + H) */
        const svsdp_real qls = (g.h * m->p1_displacement_m3prad + m->p3_displacement_m3prad) / (g.alpha + g.h);
        if (i == 0 || w < w_min) {
            w_min = w;
            x_slow = g.x_m;
            h_slow = g.h;
            kad_slow = kad;
        }
        if (i == 0 || qls < ql_per_speed_min) {
            ql_per_speed_min = qls;
        }
    }
    const svsdp_real ql_max = ql_per_speed_min * m->drive_speed_limit_radps;
    mo->ql_max_m3ps = ql_max;
    const svsdp_real kp = t->motion_crossover_ratio * w_min;
    mo->position_pi.kp = kp;
    mo->position_pi.ti_s = t->motion_corner_ratio / kp;
    /* the static load estimate takes over what the integrator would carry,
     * at the integrator's own pace */
    mo->load_time_constant_s = mo->position_pi.ti_s;
    mo->position_pi.out_max = ql_max / ap;
    mo->position_pi.out_min = -ql_max / ap;

    /* level */
    const svsdp_real wv = m->valve_natural_frequency_radps;
    svsdp_level_params_t *le = &p->level;
    le->pset_Pa = t->pset_Pa;
    le->bulk_modulus_Pa = beta;
    le->crossover_radps = t->level_crossover_ratio * wv;
    le->pi.kp = SVSDP_R(1.0);
    le->pi.ti_s = t->level_corner_ratio / le->crossover_radps;
    le->pi.out_min = -SVSDP_R(4.0) * ql_max;
    le->pi.out_max = SVSDP_R(4.0) * ql_max;
    le->filter.wn_radps = t->level_filter_ratio * wv;
    le->filter.zeta = t->level_filter_damping;

    /* valves */
    svsdp_valve_params_t *va = &p->valve;
    va->flow_coefficient = m->valve_flow_coefficient;
    for (int i = 0; i < SVSDP_VALVE_TABLE_POINTS; ++i) {
        va->opening_at_command[i] = m->valve_opening_at_command[i];
    }
    va->tank_pressure_Pa = m->tank_pressure_Pa;
    va->dp_min_Pa = t->valve_dp_min_Pa;

    /* trajectory and supervisor */
    svsdp_trajectory_params_t *tr = &p->trajectory;
    tr->v_max_mps = t->v_max_mps;
    tr->a_max_mps2 = t->a_max_mps2;
    tr->j_max_mps3 = t->j_max_mps3;
    tr->x_min_m = t->end_margin_m;
    tr->x_max_m = m->stroke_m - t->end_margin_m;
    svsdp_supervisor_params_t *su = &p->supervisor;
    su->x_min_m = -SVSDP_R(0.01) * m->stroke_m;
    su->x_max_m = SVSDP_R(1.01) * m->stroke_m;
    su->p_min_Pa = -m->atmospheric_pressure_Pa;
    su->p_max_Pa = t->pressure_max_Pa;
    su->speed_max_radps = SVSDP_R(1.1) * m->drive_speed_limit_radps;
    su->position_rate_max_mps = t->position_rate_max_mps;
    su->pressure_rate_max_Paps = t->pressure_rate_max_Paps;
    su->following_error_max_m = t->following_error_max_m;
    su->pset_Pa = t->pset_Pa;
    su->pressurize_timeout_s = t->pressurize_timeout_s;
    su->target_min_m = tr->x_min_m;
    su->target_max_m = tr->x_max_m;
    su->drive_enable_timeout_s = t->drive_enable_timeout_s;
    su->drive_lag_s = mo->drive_lag_s;
    su->speed_deviation_radps = t->speed_deviation_radps;
    su->speed_deviation_time_s = t->speed_deviation_time_s;
    su->crosscheck_speed_min_radps = t->crosscheck_speed_min_radps;
    su->crosscheck_displacement_m = t->crosscheck_displacement_m;
    su->crosscheck_ratio_min = t->crosscheck_ratio_min;
    su->crosscheck_ratio_max = t->crosscheck_ratio_max;
    su->crosscheck_pressure_min_Pa = t->crosscheck_pressure_min_Pa;
    su->position_stuck_time_s = t->position_stuck_time_s;
    su->pressure_stuck_time_s = t->pressure_stuck_time_s;
    su->stop1_faults = t->stop1_faults;
    su->stop2_faults = t->stop2_faults;

    p->valve_capacity_margin = t->valve_capacity_margin;
    p->safe_valve_a_cmd = t->safe_valve_a_cmd;
    p->safe_valve_b_cmd = t->safe_valve_b_cmd;
    p->pressurize_dither_m = t->pressurize_dither_m;
    p->pressurize_dither_max_m = t->pressurize_dither_max_m;
    p->pressurize_period_s = t->pressurize_period_s;
    p->load_hold_concept = m->load_hold_concept;
    /* five time constants: the PVLH valves are within 1 % of their end */
    p->hold_valve_settle_s = SVSDP_R(5.0) * m->hold_valve_time_constant_s;
    p->speed_limit_radps = m->drive_speed_limit_radps;
    p->p1_leakage_m3psPa = m->p1_leakage_m3psPa;
    p->p2_leakage_m3psPa = m->p2_leakage_m3psPa;
    p->tank_pressure_Pa = m->tank_pressure_Pa;
    p->pressure_limit_Pa = t->pressure_limit_Pa;
    p->pressure_limit_time_constant_s = t->pressure_limit_time_constant_s;
    p->quick_stop_a_mps2 = t->quick_stop_a_mps2;
    p->quick_stop_j_mps3 = t->quick_stop_j_mps3;

    /* force loop: the crossover a fraction of the drive's bandwidth (its
     * lag and the sample delay take the phase above it); setpoints within
     * what the pressure limit allows against pset in the other chamber */
    svsdp_force_params_t *fo = &p->force;
    fo->crossover_radps = t->force_crossover_ratio * m->drive_natural_frequency_radps;
    fo->ti_s = t->force_corner_ratio / fo->crossover_radps;
    fo->contact_stiffness_Npm = t->force_contact_stiffness_Npm;
    fo->ql_max_m3ps = ql_max;
    fo->rate_max_Nps = t->force_rate_max_Nps;
    fo->rate_change_Nps2 = t->force_rate_max_Nps / t->force_ramp_rise_s;
    fo->force_max_N = ap * t->pressure_limit_Pa - ar * t->pset_Pa;
    fo->force_min_N = -(ar * t->pressure_limit_Pa - ap * t->pset_Pa);
    fo->window_m = t->force_window_m;
    fo->speed_max_mps = t->force_speed_max_mps;
    fo->speed_filter_s = SVSDP_R(1.0) / fo->crossover_radps;
    su->force_min_N = fo->force_min_N;
    su->force_max_N = fo->force_max_N;

    if (report != NULL) {
        report->bulk_modulus_Pa = beta;
        report->x_slowest_m = x_slow;
        report->h_slowest = h_slow;
        report->omega_h_min_radps = w_min;
        report->kad_slowest_m3psPa = kad_slow;
        report->ql_max_m3ps = ql_max;
        report->position_kp_ps = kp;
        report->position_ti_s = mo->position_pi.ti_s;
        report->level_crossover_radps = le->crossover_radps;
        report->level_ti_s = le->pi.ti_s;
        report->drive_lag_s = mo->drive_lag_s;
        report->force_crossover_radps = fo->crossover_radps;
        report->force_ti_s = fo->ti_s;
        report->force_min_N = fo->force_min_N;
        report->force_max_N = fo->force_max_N;
    }
    /* the blocks' own checks have the last word */
    svsdp_controller_state_t probe;
    rc = svsdp_controller_init(p, &probe, tr->x_min_m);
    return rc;
}
