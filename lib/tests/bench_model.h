/* The bench's design model and targets for the C tests: the numbers of
 * configs/plant.yaml (nominal, key in each comment) and
 * configs/controller.yaml (design, trajectory, supervisor, limits,
 * fault_reaction), written out so the tests need no YAML loader and run
 * on the target too. Keep in step with the configs. */
#ifndef SVSDP_TEST_BENCH_MODEL_H
#define SVSDP_TEST_BENCH_MODEL_H

#include <string.h>

#include "check.h"
#include "svsdp/design.h"

static inline void bench_model(svsdp_design_model_t *mp, svsdp_design_targets_t *tp) {
    svsdp_design_model_t m;
    svsdp_design_targets_t t;
    memset(&m, 0, sizeof m);
    memset(&t, 0, sizeof t);
    /* plant.yaml cylinder.*, mechanics.* */
    m.piston_diameter_m = 0.063, m.rod_diameter_m = 0.035, m.stroke_m = 0.7;
    m.dead_volume_a_m3 = 0.36e-3, m.dead_volume_b_m3 = 0.54e-3;
    m.moving_mass_kg = 658.0, m.viscous_friction_Nspm = 6480.0, m.coulomb_friction_N = 1740.8;
    /* fluid.* */
    m.bulk_modulus_oil_Pa = 7.5e8, m.air_fraction = 0.007, m.polytropic_index = 1.4;
    m.atmospheric_pressure_Pa = 1.013e5, m.tank_pressure_Pa = 1.0e5;
    /* pumps.* */
    m.p1_displacement_m3prad = 2.546e-6, m.p2_displacement_m3prad = 1.751e-6, m.p3_displacement_m3prad = 2.228e-6;
    m.p1_leakage_m3psPa = 1.0e-12, m.p2_leakage_m3psPa = 0.69e-12;
    /* valve.* */
    m.valve_flow_coefficient = 1.44e-7;
    const double opening[SVSDP_VALVE_TABLE_POINTS] = {0.0, 0.02, 0.07, 0.14, 0.23, 0.33, 0.45, 0.58, 0.71, 0.85, 1.0};
    for (int i = 0; i < SVSDP_VALVE_TABLE_POINTS; ++i) {
        m.valve_opening_at_command[i] = (svsdp_real)opening[i];
    }
    m.valve_natural_frequency_radps = 133.3, m.valve_damping = 1.0;
    /* drive.*, load_hold.* */
    m.drive_natural_frequency_radps = 753.98, m.drive_damping = 0.5, m.drive_speed_limit_radps = 314.2;
    m.load_hold_concept = SVSDP_HOLD_NONE, m.hold_valve_time_constant_s = 0.03;
    /* controller.yaml design.* */
    t.pset_Pa = 30.0e5, t.motion_damping = 0.7, t.motion_crossover_ratio = 0.35, t.motion_corner_ratio = 4.0;
    t.level_crossover_ratio = 0.08, t.level_corner_ratio = 5.0, t.level_filter_ratio = 0.75;
    t.level_filter_damping = 0.7, t.friction_velocity_mps = 0.5e-3, t.direction_hysteresis_radps = 1.0;
    t.valve_dp_min_Pa = 1.0e5, t.valve_capacity_margin = 0.9;
    /* trajectory.* */
    t.v_max_mps = 0.125, t.a_max_mps2 = 0.5, t.j_max_mps3 = 5.0, t.end_margin_m = 0.02;
    /* supervisor.* */
    t.following_error_max_m = 0.01, t.pressure_max_Pa = 300.0e5, t.pressure_rate_max_Paps = 5.0e9;
    t.position_rate_max_mps = 2.0, t.pressurize_timeout_s = 10.0, t.pressurize_dither_m = 3.0e-3;
    t.pressurize_dither_max_m = 20.0e-3, t.pressurize_period_s = 0.8;
    t.safe_valve_a_cmd = 0.0, t.safe_valve_b_cmd = 0.0;
    t.drive_enable_timeout_s = 0.2, t.speed_deviation_radps = 20.0, t.speed_deviation_time_s = 0.05;
    t.crosscheck_speed_min_radps = 20.0, t.crosscheck_displacement_m = 1.0e-3;
    t.crosscheck_ratio_min = 0.5, t.crosscheck_ratio_max = 2.0, t.crosscheck_pressure_min_Pa = 5.0e5;
    t.position_stuck_time_s = 0.0, t.pressure_stuck_time_s = 0.0;
    /* limits.* */
    t.pressure_limit_Pa = 220.0e5, t.pressure_limit_time_constant_s = 0.02;
    t.quick_stop_a_mps2 = 2.0, t.quick_stop_j_mps3 = 50.0;
    /* fault_reaction.*: following_error and external 1, all others 0 */
    t.stop1_faults = SVSDP_FAULT_FOLLOWING_ERROR | SVSDP_FAULT_EXTERNAL;
    t.stop2_faults = 0u;
    /* force.*, limits.force_rate_max */
    t.force_crossover_ratio = 0.1, t.force_corner_ratio = 4.0, t.force_contact_stiffness_Npm = 5.0e7;
    t.force_rate_max_Nps = 1.0e5, t.force_ramp_rise_s = 0.03, t.force_window_m = 2.0e-3, t.force_speed_max_mps = 0.02;
    *mp = m;
    *tp = t;
}

static inline void bench_params(svsdp_controller_params_t *p) {
    svsdp_design_model_t m;
    svsdp_design_targets_t t;
    bench_model(&m, &t);
    assert_int_equal(svsdp_design(&m, &t, p, NULL), SVSDP_OK);
}

#endif
