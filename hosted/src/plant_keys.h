/*
 * plant_keys.h - the one list of configs/plant.yaml's quantities, per
 * section: X(section, key, unit, min, max, field of svsdp_plant_params_t,
 * count, kind). kind NUMBER is one number, TABLE a list of count numbers.
 * plant_params.c makes the parameter table of it, config_plant.c the
 * libcyaml schema; load_hold.concept (a word, not a quantity) is added
 * there by hand.
 *
 * Ranges are wide plausibility bounds for a bench of this class, not the
 * values of one bench: they catch unit slips (mm for m, bar for Pa).
 */
#ifndef SVSDP_HOSTED_PLANT_KEYS_H
#define SVSDP_HOSTED_PLANT_KEYS_H

#define PLANT_CYLINDER(X) \
    X(cylinder, piston_diameter, "m", 0.005, 1.0, piston_diameter_m, 1, NUMBER) \
    X(cylinder, rod_diameter, "m", 0.002, 1.0, rod_diameter_m, 1, NUMBER) \
    X(cylinder, stroke, "m", 0.01, 10.0, stroke_m, 1, NUMBER) \
    X(cylinder, dead_volume_a, "m^3", 1e-7, 1.0, dead_volume_a_m3, 1, NUMBER) \
    X(cylinder, dead_volume_b, "m^3", 1e-7, 1.0, dead_volume_b_m3, 1, NUMBER) \
    X(cylinder, leakage, "m^3/(s*Pa)", 0.0, 1e-9, cylinder_leakage_m3psPa, 1, NUMBER) \
    X(cylinder, end_stop_stiffness, "N/m", 1e5, 1e10, end_stop_stiffness_Npm, 1, NUMBER) \
    X(cylinder, end_stop_damping, "N*s/m", 0.0, 1e8, end_stop_damping_Nspm, 1, NUMBER)

#define PLANT_MECHANICS(X) \
    X(mechanics, moving_mass, "kg", 0.1, 1e6, moving_mass_kg, 1, NUMBER) \
    X(mechanics, coulomb_friction, "N", 0.0, 1e6, coulomb_friction_N, 1, NUMBER) \
    X(mechanics, stribeck_friction, "N", 0.0, 1e6, stribeck_friction_N, 1, NUMBER) \
    X(mechanics, stribeck_velocity, "m/s", 1e-5, 1.0, stribeck_velocity_mps, 1, NUMBER) \
    X(mechanics, viscous_friction, "N*s/m", 0.0, 1e7, viscous_friction_Nspm, 1, NUMBER) \
    X(mechanics, friction_tanh_gain, "s/m", 10.0, 1e5, friction_tanh_gain_spm, 1, NUMBER)

#define PLANT_FLUID(X) \
    X(fluid, bulk_modulus_oil, "Pa", 1e8, 5e9, bulk_modulus_oil_Pa, 1, NUMBER) \
    X(fluid, air_fraction, "1", 1e-6, 0.5, air_fraction, 1, NUMBER) \
    X(fluid, polytropic_index, "1", 1.0, 1.67, polytropic_index, 1, NUMBER) \
    X(fluid, atmospheric_pressure, "Pa", 5e4, 1.2e5, atmospheric_pressure_Pa, 1, NUMBER) \
    X(fluid, tank_pressure, "Pa", 0.0, 2e6, tank_pressure_Pa, 1, NUMBER) \
    X(fluid, min_absolute_pressure, "Pa", 1.0, 5e4, min_absolute_pressure_Pa, 1, NUMBER)

#define PLANT_PUMPS(X) \
    X(pumps, p1_displacement, "m^3/rad", 1e-8, 1e-3, p1_displacement_m3prad, 1, NUMBER) \
    X(pumps, p2_displacement, "m^3/rad", 1e-8, 1e-3, p2_displacement_m3prad, 1, NUMBER) \
    X(pumps, p3_displacement, "m^3/rad", 1e-8, 1e-3, p3_displacement_m3prad, 1, NUMBER) \
    X(pumps, p1_leakage, "m^3/(s*Pa)", 0.0, 1e-9, p1_leakage_m3psPa, 1, NUMBER) \
    X(pumps, p2_leakage, "m^3/(s*Pa)", 0.0, 1e-9, p2_leakage_m3psPa, 1, NUMBER) \
    X(pumps, p3_leakage, "m^3/(s*Pa)", 0.0, 1e-9, p3_leakage_m3psPa, 1, NUMBER) \
    X(pumps, manifold_volume_p2, "m^3", 1e-7, 1e-2, manifold_volume_p2_m3, 1, NUMBER)

#define PLANT_CHECK_VALVES(X) \
    X(check_valves, cracking_pressure, "Pa", 1e3, 2e6, check_cracking_pressure_Pa, 1, NUMBER) \
    X(check_valves, full_open_pressure, "Pa", 2e3, 5e6, check_full_open_pressure_Pa, 1, NUMBER) \
    X(check_valves, flow_coefficient, "m^3/(s*Pa^0.5)", 1e-9, 1e-3, check_flow_coefficient, 1, NUMBER)

#define PLANT_RELIEF_VALVES(X) \
    X(relief_valves, setting, "Pa", 1e6, 1e8, relief_setting_Pa, 1, NUMBER) \
    X(relief_valves, flow_gain, "m^3/(s*Pa)", 1e-13, 1e-7, relief_flow_gain_m3psPa, 1, NUMBER)

#define PLANT_VALVE(X) \
    X(valve, flow_coefficient, "m^3/(s*Pa^0.5)", 1e-10, 1e-4, valve_flow_coefficient, 1, NUMBER) \
    X(valve, opening_at_command, "1", 0.0, 1.0, valve_opening_at_command, SVSDP_PLANT_VALVE_TABLE_POINTS, TABLE) \
    X(valve, natural_frequency, "rad/s", 1.0, 1e4, valve_natural_frequency_radps, 1, NUMBER) \
    X(valve, damping, "1", 0.1, 5.0, valve_damping, 1, NUMBER) \
    X(valve, laminar_pressure, "Pa", 1.0, 1e6, valve_laminar_pressure_Pa, 1, NUMBER)

#define PLANT_DRIVE(X) \
    X(drive, speed_limit, "rad/s", 1.0, 2000.0, drive_speed_limit_radps, 1, NUMBER) \
    X(drive, acceleration_limit, "rad/s^2", 1.0, 1e6, drive_acceleration_limit_radps2, 1, NUMBER) \
    X(drive, natural_frequency, "rad/s", 1.0, 5000.0, drive_natural_frequency_radps, 1, NUMBER) \
    X(drive, damping, "1", 0.1, 5.0, drive_damping, 1, NUMBER) \
    X(drive, inertia, "kg*m^2", 1e-6, 10.0, drive_inertia_kgm2, 1, NUMBER) \
    X(drive, torque_limit, "N*m", 0.1, 1e4, drive_torque_limit_Nm, 1, NUMBER) \
    X(drive, winding_resistance, "ohm", 1e-3, 100.0, drive_winding_resistance_ohm, 1, NUMBER) \
    X(drive, torque_constant, "N*m/A", 1e-3, 100.0, drive_torque_constant_NmpA, 1, NUMBER)

#define PLANT_LOAD_HOLD(X) \
    X(load_hold, valve_flow_coefficient, "m^3/(s*Pa^0.5)", 1e-9, 1e-3, hold_valve_flow_coefficient, 1, NUMBER) \
    X(load_hold, valve_time_constant, "s", 1e-4, 1.0, hold_valve_time_constant_s, 1, NUMBER) \
    X(load_hold, valve_seat_overlap, "1", 0.0, 0.5, hold_valve_seat_overlap, 1, NUMBER) \
    X(load_hold, pilot_ratio, "1", 1.0, 20.0, hold_pilot_ratio, 1, NUMBER) \
    X(load_hold, pilot_time_constant, "s", 1e-4, 1.0, hold_pilot_time_constant_s, 1, NUMBER)

#define PLANT_CONTACT(X) \
    X(contact, position, "m", 0.0, 10.0, contact_position_m, 1, NUMBER) \
    X(contact, stiffness, "N/m", 0.0, 1e10, contact_stiffness_Npm, 1, NUMBER) \
    X(contact, damping, "N*s/m", 0.0, 1e8, contact_damping_Nspm, 1, NUMBER)

#define PLANT_INTEGRATION(X) \
    X(integration, step, "s", 1e-7, SVSDP_PLANT_MAX_STEP_S, integration_step_s, 1, NUMBER)

/* Every section, in the order of the file. */
#define PLANT_SECTIONS(S) \
    S(cylinder, PLANT_CYLINDER) S(mechanics, PLANT_MECHANICS) S(fluid, PLANT_FLUID) S(pumps, PLANT_PUMPS) \
    S(check_valves, PLANT_CHECK_VALVES) S(relief_valves, PLANT_RELIEF_VALVES) S(valve, PLANT_VALVE) \
    S(drive, PLANT_DRIVE) S(load_hold, PLANT_LOAD_HOLD) S(contact, PLANT_CONTACT) \
    S(integration, PLANT_INTEGRATION)

#endif
