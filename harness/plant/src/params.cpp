// Parameter table and validation (svsdp_plant_create).
#include <cmath>
#include <cstddef>

#include "param_error.hpp"
#include "svsdp_plant.h"

namespace {

#define ROW(name, unit, lo, hi, field) \
    {name, unit, lo, hi, offsetof(svsdp_plant_params_t, field), 1}

// Ranges are wide plausibility bounds for a bench of this class, not the
// values of one bench: they catch unit slips (mm for m, bar for Pa).
const svsdp_plant_param_info_t kTable[] = {
    ROW("cylinder.piston_diameter", "m", 0.005, 1.0, piston_diameter_m),
    ROW("cylinder.rod_diameter", "m", 0.002, 1.0, rod_diameter_m),
    ROW("cylinder.stroke", "m", 0.01, 10.0, stroke_m),
    ROW("cylinder.dead_volume_a", "m^3", 1e-7, 1.0, dead_volume_a_m3),
    ROW("cylinder.dead_volume_b", "m^3", 1e-7, 1.0, dead_volume_b_m3),
    ROW("cylinder.leakage", "m^3/(s*Pa)", 0.0, 1e-9, cylinder_leakage_m3psPa),
    ROW("cylinder.end_stop_stiffness", "N/m", 1e5, 1e10, end_stop_stiffness_Npm),
    ROW("cylinder.end_stop_damping", "N*s/m", 0.0, 1e8, end_stop_damping_Nspm),
    ROW("mechanics.moving_mass", "kg", 0.1, 1e6, moving_mass_kg),
    ROW("mechanics.coulomb_friction", "N", 0.0, 1e6, coulomb_friction_N),
    ROW("mechanics.stribeck_friction", "N", 0.0, 1e6, stribeck_friction_N),
    ROW("mechanics.stribeck_velocity", "m/s", 1e-5, 1.0, stribeck_velocity_mps),
    ROW("mechanics.viscous_friction", "N*s/m", 0.0, 1e7, viscous_friction_Nspm),
    ROW("mechanics.friction_tanh_gain", "s/m", 10.0, 1e5, friction_tanh_gain_spm),
    ROW("fluid.bulk_modulus_oil", "Pa", 1e8, 5e9, bulk_modulus_oil_Pa),
    ROW("fluid.air_fraction", "1", 1e-6, 0.5, air_fraction),
    ROW("fluid.polytropic_index", "1", 1.0, 1.67, polytropic_index),
    ROW("fluid.atmospheric_pressure", "Pa", 5e4, 1.2e5, atmospheric_pressure_Pa),
    ROW("fluid.tank_pressure", "Pa", 0.0, 2e6, tank_pressure_Pa),
    ROW("fluid.min_absolute_pressure", "Pa", 1.0, 5e4, min_absolute_pressure_Pa),
    ROW("pumps.p1_displacement", "m^3/rad", 1e-8, 1e-3, p1_displacement_m3prad),
    ROW("pumps.p2_displacement", "m^3/rad", 1e-8, 1e-3, p2_displacement_m3prad),
    ROW("pumps.p3_displacement", "m^3/rad", 1e-8, 1e-3, p3_displacement_m3prad),
    ROW("pumps.p1_leakage", "m^3/(s*Pa)", 0.0, 1e-9, p1_leakage_m3psPa),
    ROW("pumps.p2_leakage", "m^3/(s*Pa)", 0.0, 1e-9, p2_leakage_m3psPa),
    ROW("pumps.p3_leakage", "m^3/(s*Pa)", 0.0, 1e-9, p3_leakage_m3psPa),
    ROW("pumps.manifold_volume_p2", "m^3", 1e-7, 1e-2, manifold_volume_p2_m3),
    ROW("check_valves.cracking_pressure", "Pa", 1e3, 2e6, check_cracking_pressure_Pa),
    ROW("check_valves.full_open_pressure", "Pa", 2e3, 5e6, check_full_open_pressure_Pa),
    ROW("check_valves.flow_coefficient", "m^3/(s*Pa^0.5)", 1e-9, 1e-3, check_flow_coefficient),
    ROW("relief_valves.setting", "Pa", 1e6, 1e8, relief_setting_Pa),
    ROW("relief_valves.flow_gain", "m^3/(s*Pa)", 1e-13, 1e-7, relief_flow_gain_m3psPa),
    ROW("valve.flow_coefficient", "m^3/(s*Pa^0.5)", 1e-10, 1e-4, valve_flow_coefficient),
    {"valve.opening_at_command", "1", 0.0, 1.0,
     offsetof(svsdp_plant_params_t, valve_opening_at_command), SVSDP_PLANT_VALVE_TABLE_POINTS},
    ROW("valve.natural_frequency", "rad/s", 1.0, 1e4, valve_natural_frequency_radps),
    ROW("valve.damping", "1", 0.1, 5.0, valve_damping),
    ROW("valve.laminar_pressure", "Pa", 1.0, 1e6, valve_laminar_pressure_Pa),
    ROW("drive.speed_limit", "rad/s", 1.0, 2000.0, drive_speed_limit_radps),
    ROW("drive.acceleration_limit", "rad/s^2", 1.0, 1e6, drive_acceleration_limit_radps2),
    ROW("drive.natural_frequency", "rad/s", 1.0, 5000.0, drive_natural_frequency_radps),
    ROW("drive.damping", "1", 0.1, 5.0, drive_damping),
    ROW("drive.inertia", "kg*m^2", 1e-6, 10.0, drive_inertia_kgm2),
    ROW("drive.torque_limit", "N*m", 0.1, 1e4, drive_torque_limit_Nm),
    ROW("drive.winding_resistance", "ohm", 1e-3, 100.0, drive_winding_resistance_ohm),
    ROW("drive.torque_constant", "N*m/A", 1e-3, 100.0, drive_torque_constant_NmpA),
    ROW("load_hold.valve_flow_coefficient", "m^3/(s*Pa^0.5)", 1e-9, 1e-3, hold_valve_flow_coefficient),
    ROW("load_hold.valve_time_constant", "s", 1e-4, 1.0, hold_valve_time_constant_s),
    ROW("load_hold.valve_seat_overlap", "1", 0.0, 0.5, hold_valve_seat_overlap),
    ROW("load_hold.pilot_ratio", "1", 1.0, 20.0, hold_pilot_ratio),
    ROW("load_hold.pilot_time_constant", "s", 1e-4, 1.0, hold_pilot_time_constant_s),
    ROW("integration.step", "s", 1e-7, SVSDP_PLANT_MAX_STEP_S, integration_step_s),
};
#undef ROW

constexpr size_t kCount = sizeof(kTable) / sizeof(kTable[0]);

const double *field(const svsdp_plant_params_t *p, const svsdp_plant_param_info_t &row) {
    return reinterpret_cast<const double *>(reinterpret_cast<const char *>(p) + row.offset);
}


}  // namespace

extern "C" size_t svsdp_plant_param_count(void) { return kCount; }

extern "C" const svsdp_plant_param_info_t *svsdp_plant_param_info(size_t i) {
    return i < kCount ? &kTable[i] : nullptr;
}

extern "C" int svsdp_plant_create(svsdp_plant_model_t *model,
                                  const svsdp_plant_params_t *params, char *err,
                                  size_t err_size) {
    if (!model || !params) return SVSDP_PLANT_E_NULL;
    if (err && err_size) err[0] = '\0';
    for (const auto &row : kTable) {
        const double *v = field(params, row);
        for (size_t k = 0; k < row.count; ++k) {
            if (!std::isfinite(v[k]) || v[k] < row.min || v[k] > row.max)
                return svsdp::param_error(err, err_size,
                            "plant parameter '%s' = %g is outside [%g, %g] %s", row.name,
                            v[k], row.min, row.max, row.unit);
        }
    }
    const svsdp_plant_params_t &p = *params;
    if (p.rod_diameter_m >= p.piston_diameter_m)
        return svsdp::param_error(err, err_size, "plant parameter '%s' = %g m must be below the piston diameter %g m",
                    "cylinder.rod_diameter", p.rod_diameter_m, p.piston_diameter_m);
    if (p.stribeck_friction_N < p.coulomb_friction_N)
        return svsdp::param_error(err, err_size, "plant parameter '%s' = %g N must be at least the coulomb friction %g N",
                    "mechanics.stribeck_friction", p.stribeck_friction_N, p.coulomb_friction_N);
    if (p.check_full_open_pressure_Pa <= p.check_cracking_pressure_Pa)
        return svsdp::param_error(err, err_size, "plant parameter '%s' = %g Pa must exceed the cracking pressure %g Pa",
                    "check_valves.full_open_pressure", p.check_full_open_pressure_Pa,
                    p.check_cracking_pressure_Pa);
    const double *table = p.valve_opening_at_command;
    if (table[0] != 0.0 || table[SVSDP_PLANT_VALVE_TABLE_POINTS - 1] != 1.0)
        return svsdp::param_error(err, err_size, "plant parameter '%s' starts at %g and ends at %g (1), expected 0 and 1",
                    "valve.opening_at_command", table[0], table[SVSDP_PLANT_VALVE_TABLE_POINTS - 1]);
    for (int i = 1; i < SVSDP_PLANT_VALVE_TABLE_POINTS; ++i)
        if (table[i] <= table[i - 1])
            return svsdp::param_error(err, err_size, "plant parameter '%s' = %g (1) at command %g is not above the previous point (must increase strictly)",
                        "valve.opening_at_command", table[i], 0.1 * i);
    if (p.load_hold_concept < SVSDP_PLANT_HOLD_NONE || p.load_hold_concept > SVSDP_PLANT_HOLD_PVLH)
        return svsdp::param_error(err, err_size, "plant parameter '%s' = %d is not one of 0 (none), 1 (pocv), 2 (pvlh)",
                    "load_hold.concept", p.load_hold_concept);
    model->p = p;
    const double pi = 3.14159265358979323846;
    model->area_a_m2 = pi / 4.0 * p.piston_diameter_m * p.piston_diameter_m;
    model->area_b_m2 = model->area_a_m2 - pi / 4.0 * p.rod_diameter_m * p.rod_diameter_m;
    model->area_ratio = model->area_b_m2 / model->area_a_m2;
    model->oil_air_ratio = (1.0 - p.air_fraction) / p.air_fraction;
    model->inv_polytropic_index = 1.0 / p.polytropic_index;
    return SVSDP_PLANT_OK;
}
