/*
 * plant_params.h - the raw parameters of the SvSDP plant (configs/plant.yaml)
 * and their checks, shared by the simulator (harness/plant), the runtime
 * and the harness. The key, unit and range of every parameter are rows of
 * the plant document's table (svsdp_hosted/config.h, SVSDP_DOC_PLANT).
 */
#ifndef SVSDP_HOSTED_PLANT_PARAMS_H
#define SVSDP_HOSTED_PLANT_PARAMS_H

#include <stddef.h>

#include "svsdp_hosted/config_key.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The plant's largest integration step, s (integration.step). */
#define SVSDP_PLANT_MAX_STEP_S 4.0e-4

#define SVSDP_PLANT_VALVE_TABLE_POINTS 11

/* Raw parameters. Every field is a double so that the parameter table below
 * can address them by offset. Names match configs/plant.yaml. */
typedef struct {
    /* cylinder */
    double piston_diameter_m;
    double rod_diameter_m;
    double stroke_m;
    double dead_volume_a_m3;          /* VA at x = 0 */
    double dead_volume_b_m3;          /* VB at x = stroke */
    double cylinder_leakage_m3psPa;   /* A -> B */
    double end_stop_stiffness_Npm;
    double end_stop_damping_Nspm;
    /* mechanics */
    double moving_mass_kg;
    double coulomb_friction_N;
    double stribeck_friction_N;       /* peak static friction, >= Coulomb */
    double stribeck_velocity_mps;
    double viscous_friction_Nspm;
    double friction_tanh_gain_spm;
    /* fluid */
    double bulk_modulus_oil_Pa;
    double air_fraction;              /* volume fraction at p_atm, 1 */
    double polytropic_index;          /* 1 */
    double atmospheric_pressure_Pa;   /* absolute */
    double tank_pressure_Pa;          /* gauge */
    double min_absolute_pressure_Pa;  /* vapour floor, absolute */
    /* pumps */
    double p1_displacement_m3prad;
    double p2_displacement_m3prad;
    double p3_displacement_m3prad;
    double p1_leakage_m3psPa;
    double p2_leakage_m3psPa;
    double p3_leakage_m3psPa;
    double manifold_volume_p2_m3;
    /* check valves (CVAP21, CVT2, ACVA, ACVB) */
    double check_cracking_pressure_Pa;
    double check_full_open_pressure_Pa;
    double check_flow_coefficient;    /* m^3/(s Pa^0.5) */
    /* relief valves */
    double relief_setting_Pa;         /* above tank */
    double relief_flow_gain_m3psPa;
    /* proportional valves AV, BV */
    double valve_flow_coefficient;    /* m^3/(s Pa^0.5), fully open */
    double valve_opening_at_command[SVSDP_PLANT_VALVE_TABLE_POINTS]; /* 1 */
    double valve_natural_frequency_radps;
    double valve_damping;             /* 1 */
    double valve_laminar_pressure_Pa;
    /* drive */
    double drive_speed_limit_radps;
    double drive_acceleration_limit_radps2;
    double drive_natural_frequency_radps;
    double drive_damping;             /* 1 */
    double drive_inertia_kgm2;
    double drive_torque_limit_Nm;
    double drive_winding_resistance_ohm;
    double drive_torque_constant_NmpA;
    /* load-hold valves between the manifold and each chamber (docs
     * "Load hold"); used when load_hold_concept is not NONE */
    double hold_valve_flow_coefficient;   /* m^3/(s Pa^0.5), fully open */
    double hold_valve_time_constant_s;    /* PVLH spool lag (first order) */
    double hold_valve_seat_overlap;       /* PVLH spool travel before the seat lifts, 1 */
    double hold_pilot_ratio;              /* POCV pilot area ratio, 1 */
    double hold_pilot_time_constant_s;    /* POCV pilot piston lag */
    /* a workpiece the piston meets when extending (press-fit): a one-sided
     * spring-damper at contact_position_m; stiffness 0 = none */
    double contact_position_m;
    double contact_stiffness_Npm;
    double contact_damping_Nspm;
    /* integration */
    double integration_step_s;        /* the step the harness uses */
    /* not in the parameter table (not a quantity): which load-hold valves
     * are fitted, SVSDP_PLANT_HOLD_*; YAML load_hold.concept none|pocv|pvlh */
    int load_hold_concept;
} svsdp_plant_params_t;

enum {
    SVSDP_PLANT_HOLD_NONE = 0,  /* chambers connected straight to the manifold */
    SVSDP_PLANT_HOLD_POCV = 1,  /* pilot-operated check valves, piloted cross-wise */
    SVSDP_PLANT_HOLD_PVLH = 2   /* proportional load-hold valves, commanded */
};

/* The plant document's table (configs/plant.yaml): one row per quantity,
 * offsets into svsdp_plant_params_t, stores SVSDP_STORE_DOUBLE; its number
 * of rows in *count. O(1). */
const svsdp_config_key_t *svsdp_plant_params_table(size_t *count);

/* Check params: every table row finite and within its range, then the
 * relations between them (rod below piston, Stribeck at least Coulomb, check
 * valve opening above cracking, a strictly increasing valve characteristic
 * from 0 to 1, a known load-hold concept). 0 when valid; otherwise -1 and a
 * message naming the parameter, its value, the expected range and unit in
 * err (NUL-terminated, truncated to err_size; err may be NULL).
 * Cost O(parameters), no allocation. */
int svsdp_plant_params_check(const svsdp_plant_params_t *params, char *err, size_t err_size);

#ifdef __cplusplus
}
#endif
#endif /* SVSDP_HOSTED_PLANT_PARAMS_H */
