/*
 * svsdp/design.h - derive every controller gain from the physical
 * parameters (docs/control.md "Design"), so nobody types in magic numbers.
 *
 * Motion loop (paper eq. 24-27): at each position the load-pressure loop is
 * s^2 + (Bv/m + Kad/C_L) s + omega_h^2, C_L = H VA/(beta (alpha + H)),
 * omega_h^2 = Ap^2/(m C_L); Kad(x) is scheduled for the damping target
 * (svsdp_motion_schedule). The position PI crosses over at
 * motion_crossover_ratio * omega_h,min (omega_h at the slowest position,
 * where H ~ sqrt(alpha)); its corner lies motion_corner_ratio below.
 * Level loop (eq. 23): pH/QH = 1/(C_H s), C_H = VA (alpha + H)/beta, gain
 * scheduled with C_H(x) for a crossover of level_crossover_ratio times the
 * valve bandwidth; PI corner level_corner_ratio below; second-order filter
 * at level_filter_ratio times the valve bandwidth.
 * Force loop (svsdp/force.h): QL -> pL ~ 1/(C_eff s), C_eff = C_L + Ap^2/k_c,
 * gain scheduled with C_eff(x) for a crossover of force_crossover_ratio
 * times the drive's natural frequency (the drive's lag and the sample delay
 * bound it); PI corner force_corner_ratio below; the setpoint ramps at
 * force_rate_max with the rate rising in force_ramp_rise_s; the setpoint
 * range is what the pressure limit allows against pset on the other side.
 * beta is the entrained-air bulk modulus at pset. Cost: init-time only
 * (a scan of 64 positions, pow()).
 */
#ifndef SVSDP_DESIGN_H
#define SVSDP_DESIGN_H

#include "svsdp/controller.h"
#include "svsdp/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The physical model the design uses (configs/plant.yaml, nominal). */
typedef struct {
    svsdp_real piston_diameter_m, rod_diameter_m, stroke_m;
    svsdp_real dead_volume_a_m3, dead_volume_b_m3;
    svsdp_real moving_mass_kg;
    svsdp_real viscous_friction_Nspm, coulomb_friction_N;  /* estimates */
    svsdp_real bulk_modulus_oil_Pa, air_fraction, polytropic_index, atmospheric_pressure_Pa;
    svsdp_real tank_pressure_Pa;
    svsdp_real p1_displacement_m3prad, p2_displacement_m3prad, p3_displacement_m3prad;
    svsdp_real p1_leakage_m3psPa, p2_leakage_m3psPa;  /* to tank, >= 0 (the position cross-check's flow model) */
    svsdp_real valve_flow_coefficient;                    /* m^3/(s Pa^0.5) */
    svsdp_real valve_opening_at_command[SVSDP_VALVE_TABLE_POINTS];
    svsdp_real valve_natural_frequency_radps, valve_damping;
    svsdp_real drive_natural_frequency_radps, drive_damping, drive_speed_limit_radps;
    int32_t load_hold_concept;              /* svsdp_hold_concept_t: the valves fitted */
    svsdp_real hold_valve_time_constant_s;  /* PVLH opening lag, > 0 */
} svsdp_design_model_t;

/* Design targets and limits (configs/controller.yaml). */
typedef struct {
    svsdp_real pset_Pa;                   /* minimum chamber pressure */
    svsdp_real motion_damping;            /* zeta of the load-pressure loop */
    svsdp_real motion_crossover_ratio;    /* position loop crossover / omega_h,min */
    svsdp_real motion_corner_ratio;       /* crossover / PI corner */
    svsdp_real level_crossover_ratio;     /* level crossover / valve bandwidth */
    svsdp_real level_corner_ratio;        /* crossover / PI corner */
    svsdp_real level_filter_ratio;        /* filter wn / valve bandwidth */
    svsdp_real level_filter_damping;
    svsdp_real friction_velocity_mps;     /* v_eps of the friction feed-forward */
    svsdp_real direction_hysteresis_radps;
    svsdp_real valve_dp_min_Pa;
    svsdp_real valve_capacity_margin;
    svsdp_real v_max_mps, a_max_mps2, j_max_mps3;  /* trajectory limits */
    svsdp_real end_margin_m;              /* targets kept this far from the ends */
    svsdp_real following_error_max_m;
    svsdp_real pressure_max_Pa;           /* plausibility, gauge */
    svsdp_real pressure_rate_max_Paps;
    svsdp_real position_rate_max_mps;
    svsdp_real pressurize_timeout_s, pressurize_dither_m, pressurize_dither_max_m, pressurize_period_s;
    svsdp_real safe_valve_a_cmd, safe_valve_b_cmd;
    /* monitoring (svsdp/supervisor.h) */
    svsdp_real drive_enable_timeout_s;
    svsdp_real speed_deviation_radps, speed_deviation_time_s;
    svsdp_real crosscheck_speed_min_radps, crosscheck_displacement_m, crosscheck_ratio_min, crosscheck_ratio_max;
    svsdp_real crosscheck_pressure_min_Pa;
    svsdp_real position_stuck_time_s, pressure_stuck_time_s; /* 0: off */
    /* limits and stops (svsdp/controller.h) */
    svsdp_real pressure_limit_Pa, pressure_limit_time_constant_s;
    svsdp_real quick_stop_a_mps2, quick_stop_j_mps3;
    unsigned stop1_faults, stop2_faults;  /* fault reactions (SVSDP_FAULT_* masks); others STOP 0 */
    /* force control (svsdp/force.h) */
    svsdp_real force_crossover_ratio;     /* force loop crossover / drive natural frequency */
    svsdp_real force_corner_ratio;        /* crossover / PI corner */
    svsdp_real force_contact_stiffness_Npm; /* contact stiffness the loop is designed for */
    svsdp_real force_rate_max_Nps;        /* setpoint ramp rate */
    svsdp_real force_ramp_rise_s;         /* time the ramp's rate takes to rise to force_rate_max */
    svsdp_real force_window_m;            /* lost contact: travel beyond this ... */
    svsdp_real force_speed_max_mps;       /* ... or a speed beyond this */
} svsdp_design_targets_t;

/* What the design found (for reports and tests). */
typedef struct {
    svsdp_real bulk_modulus_Pa;     /* beta(pset) */
    svsdp_real x_slowest_m;         /* position of the lowest omega_h */
    svsdp_real h_slowest;
    svsdp_real omega_h_min_radps;
    svsdp_real kad_slowest_m3psPa;
    svsdp_real ql_max_m3ps;
    svsdp_real position_kp_ps, position_ti_s;
    svsdp_real level_crossover_radps, level_ti_s;
    svsdp_real drive_lag_s;
    svsdp_real force_crossover_radps, force_ti_s;  /* the force loop */
    svsdp_real force_min_N, force_max_N;           /* allowed FORCE setpoints */
} svsdp_design_report_t;

/* Fill params from model and targets; report may be NULL. Returns SVSDP_OK,
 * SVSDP_E_NULL or SVSDP_E_PARAM (a NaN/inf or non-positive model value, or
 * parameters the blocks' own checks refuse). */
int svsdp_design(const svsdp_design_model_t *model, const svsdp_design_targets_t *targets,
                 svsdp_controller_params_t *params, svsdp_design_report_t *report);

/* Entrained-air bulk modulus at gauge pressure p_Pa (the plant's model). */
svsdp_real svsdp_design_bulk_modulus(const svsdp_design_model_t *model, svsdp_real p_Pa);

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_DESIGN_H */
