/*
 * controller_keys.h - the one list of configs/controller.yaml's quantities,
 * per section: X(section, key, unit, min, max, flags, store, destination in
 * svsdp_controller_config_t). config_controller.c makes the table and the
 * libcyaml schema of it. Wide plausibility ranges: svsdp_design checks the
 * consistency. fault_reaction: one stop category (0, 1, 2) per fault bit,
 * in the order of SVSDP_FAULT_* (svsdp_fault_name lowercased).
 */
#ifndef SVSDP_HOSTED_CONTROLLER_KEYS_H
#define SVSDP_HOSTED_CONTROLLER_KEYS_H

#define CONTROLLER_ESTIMATES(X) \
    X(estimates, friction_scale, "1", 0.0, 10.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_DOUBLE, friction_scale) \
    X(estimates, mass_scale, "1", 0.0, 10.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_DOUBLE, mass_scale)

#define CONTROLLER_DESIGN(X) \
    X(design, pset, "Pa", 0.0, 1e8, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.pset_Pa) \
    X(design, motion_damping, "1", 0.0, 10.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.motion_damping) \
    X(design, motion_crossover_ratio, "1", 0.0, 10.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.motion_crossover_ratio) \
    X(design, motion_corner_ratio, "1", 0.0, 100.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.motion_corner_ratio) \
    X(design, level_crossover_ratio, "1", 0.0, 10.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.level_crossover_ratio) \
    X(design, level_corner_ratio, "1", 0.0, 100.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.level_corner_ratio) \
    X(design, level_filter_ratio, "1", 0.0, 100.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.level_filter_ratio) \
    X(design, level_filter_damping, "1", 0.0, 10.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.level_filter_damping) \
    X(design, friction_velocity, "m/s", 0.0, 1.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.friction_velocity_mps) \
    X(design, direction_hysteresis, "rad/s", 0.0, 1e3, 0, SVSDP_STORE_REAL, targets.direction_hysteresis_radps) \
    X(design, valve_dp_min, "Pa", 0.0, 1e7, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.valve_dp_min_Pa) \
    X(design, valve_capacity_margin, "1", 0.0, 1.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.valve_capacity_margin)

#define CONTROLLER_TRAJECTORY(X) \
    X(trajectory, v_max, "m/s", 0.0, 10.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.v_max_mps) \
    X(trajectory, a_max, "m/s^2", 0.0, 1e3, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.a_max_mps2) \
    X(trajectory, j_max, "m/s^3", 0.0, 1e5, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.j_max_mps3) \
    X(trajectory, end_margin, "m", 0.0, 10.0, 0, SVSDP_STORE_REAL, targets.end_margin_m)

#define CONTROLLER_SUPERVISOR(X) \
    X(supervisor, following_error_max, "m", 0.0, 10.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.following_error_max_m) \
    X(supervisor, pressure_max, "Pa", 0.0, 1e9, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.pressure_max_Pa) \
    X(supervisor, pressure_rate_max, "Pa/s", 0.0, 1e13, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.pressure_rate_max_Paps) \
    X(supervisor, position_rate_max, "m/s", 0.0, 1e3, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.position_rate_max_mps) \
    X(supervisor, pressurize_timeout, "s", 0.0, 1e4, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.pressurize_timeout_s) \
    X(supervisor, pressurize_dither, "m", 0.0, 1.0, 0, SVSDP_STORE_REAL, targets.pressurize_dither_m) \
    X(supervisor, pressurize_dither_max, "m", 0.0, 1.0, 0, SVSDP_STORE_REAL, targets.pressurize_dither_max_m) \
    X(supervisor, pressurize_period, "s", 0.0, 1e3, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.pressurize_period_s) \
    X(supervisor, safe_valve_a_cmd, "1", 0.0, 1.0, 0, SVSDP_STORE_REAL, targets.safe_valve_a_cmd) \
    X(supervisor, safe_valve_b_cmd, "1", 0.0, 1.0, 0, SVSDP_STORE_REAL, targets.safe_valve_b_cmd) \
    X(supervisor, drive_enable_timeout, "s", 0.0, 60.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.drive_enable_timeout_s) \
    X(supervisor, speed_deviation, "rad/s", 0.0, 1e9, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.speed_deviation_radps) \
    X(supervisor, speed_deviation_time, "s", 0.0, 60.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.speed_deviation_time_s) \
    X(supervisor, crosscheck_speed_min, "rad/s", 0.0, 1e9, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.crosscheck_speed_min_radps) \
    X(supervisor, crosscheck_displacement, "m", 0.0, 1.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.crosscheck_displacement_m) \
    X(supervisor, crosscheck_ratio_min, "1", 0.0, 1.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.crosscheck_ratio_min) \
    X(supervisor, crosscheck_ratio_max, "1", 1.0, 100.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.crosscheck_ratio_max) \
    X(supervisor, crosscheck_pressure_min, "Pa", -1.0e5, 1.0e8, 0, SVSDP_STORE_REAL, targets.crosscheck_pressure_min_Pa) \
    X(supervisor, position_stuck_time, "s", 0.0, 60.0, 0, SVSDP_STORE_REAL, targets.position_stuck_time_s) \
    X(supervisor, pressure_stuck_time, "s", 0.0, 60.0, 0, SVSDP_STORE_REAL, targets.pressure_stuck_time_s)

#define CONTROLLER_LIMITS(X) \
    X(limits, pressure_limit, "Pa", 0.0, 1e9, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.pressure_limit_Pa) \
    X(limits, pressure_limit_time_constant, "s", 0.0, 10.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.pressure_limit_time_constant_s) \
    X(limits, quick_stop_deceleration, "m/s^2", 0.0, 1e3, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.quick_stop_a_mps2) \
    X(limits, quick_stop_jerk, "m/s^3", 0.0, 1e5, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.quick_stop_j_mps3) \
    X(limits, force_rate_max, "N/s", 0.0, 1e8, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.force_rate_max_Nps)

#define CONTROLLER_FORCE(X) \
    X(force, crossover_ratio, "1", 0.0, 1.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.force_crossover_ratio) \
    X(force, corner_ratio, "1", 0.0, 100.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.force_corner_ratio) \
    X(force, contact_stiffness, "N/m", 0.0, 1e11, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.force_contact_stiffness_Npm) \
    X(force, ramp_rise, "s", 0.0, 10.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.force_ramp_rise_s) \
    X(force, window, "m", 0.0, 1.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.force_window_m) \
    X(force, speed_max, "m/s", 0.0, 10.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_REAL, targets.force_speed_max_mps)

#define CONTROLLER_FAULT_REACTION(X) \
    X(fault_reaction, sensor_invalid, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[0]) \
    X(fault_reaction, position_range, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[1]) \
    X(fault_reaction, pressure_range, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[2]) \
    X(fault_reaction, speed_range, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[3]) \
    X(fault_reaction, position_rate, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[4]) \
    X(fault_reaction, pressure_rate, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[5]) \
    X(fault_reaction, following_error, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[6]) \
    X(fault_reaction, pressurize_timeout, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[7]) \
    X(fault_reaction, external, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[8]) \
    X(fault_reaction, control_invalid, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[9]) \
    X(fault_reaction, stale_input, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[10]) \
    X(fault_reaction, drive_fault, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[11]) \
    X(fault_reaction, drive_not_ready, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[12]) \
    X(fault_reaction, position_frozen, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[13]) \
    X(fault_reaction, speed_deviation, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[14]) \
    X(fault_reaction, sensor_stuck, "1", 0.0, 2.0, SVSDP_KEY_INTEGER, SVSDP_STORE_DOUBLE, reaction[15])

#define CONTROLLER_SECTIONS(S) \
    S(estimates, CONTROLLER_ESTIMATES) S(design, CONTROLLER_DESIGN) S(trajectory, CONTROLLER_TRAJECTORY) S(supervisor, CONTROLLER_SUPERVISOR) S(limits, CONTROLLER_LIMITS) S(force, CONTROLLER_FORCE) S(fault_reaction, CONTROLLER_FAULT_REACTION)

#endif
