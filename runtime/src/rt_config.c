/*
 * rt_config.c - rt_config_load: configs/runtime.yaml and the plant and
 * controller YAMLs it names, parsed with libcyaml against static schemas.
 *
 * Three layers:
 *   1. Schemas (one block per YAML section, below) describe the layout.
 *      libcyaml loads a file into a temporary document of pointers and
 *      rejects unknown keys, missing keys and values of the wrong type; its
 *      log is captured (no global state: the capture lives on the stack) and
 *      turned into our message. The document is freed before returning.
 *   2. The tables of expected units (runtime_quantities, controller_quantities
 *      and, for the plant, the plant's own parameter table) check every
 *      quantity {value, unit, status, ref, note}: the unit exactly as
 *      written there, the value finite and within range, the status.
 *   3. Checks across files: the plant's own consistency checks
 *      (svsdp_plant_create), the initial state against the simulated plant,
 *      the controller design (svsdp_design) and the program's targets.
 *
 * Every message reads "FILE: KEY: what was found: expected what", e.g.
 *   configs/runtime.yaml: cycle.period: value 5 s: expected (0, 0.1] s
 * Relative paths are resolved against the folder of the YAML naming them.
 */
#include "rt_config.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cyaml/cyaml.h>

#include "svsdp/supervisor.h"

#define DEFAULT_CONFIG "configs/runtime.yaml"
#define KEY_MAX 128
#define VALUES_MAX SVSDP_PLANT_VALVE_TABLE_POINTS /* longest table quantity */

/* ------------------------------------------------------------------------
 * Quantities: {value, unit, status, ref, note}
 * ---------------------------------------------------------------------- */

typedef struct {
    double *value;          /* a number (NULL: not given) */
    double *values;         /* a list of numbers, table quantities only */
    unsigned values_count;
    char *unit, *status, *ref, *note;
} quantity_t;

#define QUANTITY_TEXT_FIELDS                                                                 \
    CYAML_FIELD_STRING_PTR("unit", CYAML_FLAG_OPTIONAL, quantity_t, unit, 0, CYAML_UNLIMITED),     \
    CYAML_FIELD_STRING_PTR("status", CYAML_FLAG_OPTIONAL, quantity_t, status, 0, CYAML_UNLIMITED), \
    CYAML_FIELD_STRING_PTR("ref", CYAML_FLAG_OPTIONAL, quantity_t, ref, 0, CYAML_UNLIMITED),       \
    CYAML_FIELD_STRING_PTR("note", CYAML_FLAG_OPTIONAL, quantity_t, note, 0, CYAML_UNLIMITED)

/* Everything inside a quantity is optional for libcyaml: the checks below
 * report a missing value or unit with the key and the expected unit. */
static const cyaml_schema_field_t number_quantity_fields[] = {
    CYAML_FIELD_FLOAT_PTR("value", CYAML_FLAG_OPTIONAL, quantity_t, value),
    QUANTITY_TEXT_FIELDS,
    CYAML_FIELD_END};

static const cyaml_schema_value_t number_schema = {CYAML_VALUE_FLOAT(CYAML_FLAG_DEFAULT, double)};

static const cyaml_schema_field_t table_quantity_fields[] = {
    CYAML_FIELD_SEQUENCE("value", CYAML_FLAG_POINTER | CYAML_FLAG_OPTIONAL, quantity_t, values, &number_schema, 0,
                         CYAML_UNLIMITED),
    QUANTITY_TEXT_FIELDS,
    CYAML_FIELD_END};

/* Field helpers: the C member's name is the YAML key; all are required. */
#define QUANTITY(type, name) \
    CYAML_FIELD_MAPPING_PTR(#name, CYAML_FLAG_DEFAULT, type, name, number_quantity_fields)
#define TABLE_QUANTITY(type, name) \
    CYAML_FIELD_MAPPING_PTR(#name, CYAML_FLAG_DEFAULT, type, name, table_quantity_fields)
#define SECTION(type, name, fields) CYAML_FIELD_MAPPING_PTR(#name, CYAML_FLAG_DEFAULT, type, name, fields)
#define TEXT(type, name) CYAML_FIELD_STRING_PTR(#name, CYAML_FLAG_DEFAULT, type, name, 0, CYAML_UNLIMITED)
#define CHOICE(type, name, strings) \
    CYAML_FIELD_ENUM(#name, CYAML_FLAG_STRICT, type, name, strings, CYAML_ARRAY_LEN(strings))
/* libcyaml's own booleans take any word but "false"/"no"/"off"/"0" as true,
 * so booleans are an enum of the two YAML words. */
#define BOOLEAN(type, name) CHOICE(type, name, bool_strings)

static const cyaml_strval_t bool_strings[] = {{"false", 0}, {"true", 1}};

/* ------------------------------------------------------------------------
 * Schema: configs/runtime.yaml
 * ---------------------------------------------------------------------- */

typedef struct {
    quantity_t *period;
    int overrun_policy;
    quantity_t *overrun_fault_count, *duration, *stop_time, *progress_period;
} cycle_doc_t;

static const cyaml_strval_t overrun_policy_strings[] = {{"skip", RT_OVERRUN_SKIP}, {"fault", RT_OVERRUN_FAULT}};

static const cyaml_schema_field_t cycle_fields[] = {
    QUANTITY(cycle_doc_t, period),
    CHOICE(cycle_doc_t, overrun_policy, overrun_policy_strings),
    QUANTITY(cycle_doc_t, overrun_fault_count),
    QUANTITY(cycle_doc_t, duration),
    QUANTITY(cycle_doc_t, stop_time),
    QUANTITY(cycle_doc_t, progress_period),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *sched_priority;
    int lock_memory;
    quantity_t *cpu;
    int required;
} realtime_doc_t;

static const cyaml_schema_field_t realtime_fields[] = {
    QUANTITY(realtime_doc_t, sched_priority),
    BOOLEAN(realtime_doc_t, lock_memory),
    QUANTITY(realtime_doc_t, cpu),
    BOOLEAN(realtime_doc_t, required),
    CYAML_FIELD_END};

typedef struct {
    char *default_io; /* key "default" (a C keyword) */
    quantity_t *input_timeout_periods, *enable_wait, *can_bitrate;
    char *dbc;
} io_doc_t;

static const cyaml_schema_field_t io_fields[] = {
    CYAML_FIELD_STRING_PTR("default", CYAML_FLAG_DEFAULT, io_doc_t, default_io, 0, CYAML_UNLIMITED),
    QUANTITY(io_doc_t, input_timeout_periods),
    QUANTITY(io_doc_t, enable_wait),
    QUANTITY(io_doc_t, can_bitrate),
    TEXT(io_doc_t, dbc),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *position, *pressure_a, *pressure_b;
} sim_initial_doc_t;

static const cyaml_schema_field_t sim_initial_fields[] = {
    QUANTITY(sim_initial_doc_t, position),
    QUANTITY(sim_initial_doc_t, pressure_a),
    QUANTITY(sim_initial_doc_t, pressure_b),
    CYAML_FIELD_END};

typedef struct {
    char *plant;
    sim_initial_doc_t *initial;
    quantity_t *load_force;
} sim_doc_t;

static const cyaml_schema_field_t sim_fields[] = {
    TEXT(sim_doc_t, plant),
    SECTION(sim_doc_t, initial, sim_initial_fields),
    QUANTITY(sim_doc_t, load_force),
    CYAML_FIELD_END};

typedef struct {
    char *plant, *config;
} controller_files_doc_t;

static const cyaml_schema_field_t controller_files_fields[] = {
    TEXT(controller_files_doc_t, plant),
    TEXT(controller_files_doc_t, config),
    CYAML_FIELD_END};

typedef struct {
    int enabled;
    int scope;
    quantity_t *domain_id, *telemetry_decimation, *command_rate_limit;
    char *config;
} dds_doc_t;

static const cyaml_strval_t dds_scope_strings[] = {{"loopback", RT_DDS_LOOPBACK}, {"network", RT_DDS_NETWORK}};

static const cyaml_schema_field_t dds_fields[] = {
    BOOLEAN(dds_doc_t, enabled),
    CHOICE(dds_doc_t, scope, dds_scope_strings),
    QUANTITY(dds_doc_t, domain_id),
    QUANTITY(dds_doc_t, telemetry_decimation),
    QUANTITY(dds_doc_t, command_rate_limit),
    TEXT(dds_doc_t, config),
    CYAML_FIELD_END};

/* A program step: exactly one of request (with target for a move),
 * wait_state, wait; all optional for libcyaml, checked in program_from_doc. */
typedef struct {
    int *request;
    quantity_t *target;
    int *wait_state;
    quantity_t *wait;
} step_doc_t;

static const cyaml_strval_t request_strings[] = {
    {"enable", SVSDP_REQUEST_ENABLE}, {"disable", SVSDP_REQUEST_DISABLE},
    {"move", SVSDP_REQUEST_MOVE},     {"hold", SVSDP_REQUEST_HOLD},
    {"resume", SVSDP_REQUEST_RESUME}, {"reset_fault", SVSDP_REQUEST_RESET_FAULT}};

static const cyaml_strval_t state_strings[] = {
    {"DISABLED", SVSDP_STATE_DISABLED}, {"PRESSURIZING", SVSDP_STATE_PRESSURIZING},
    {"READY", SVSDP_STATE_READY},       {"TRACKING", SVSDP_STATE_TRACKING},
    {"HOLD", SVSDP_STATE_HOLD},         {"FAULT", SVSDP_STATE_FAULT}};

static const cyaml_schema_field_t step_fields[] = {
    CYAML_FIELD_ENUM_PTR("request", CYAML_FLAG_OPTIONAL | CYAML_FLAG_STRICT, step_doc_t, request, request_strings,
                         CYAML_ARRAY_LEN(request_strings)),
    CYAML_FIELD_MAPPING_PTR("target", CYAML_FLAG_OPTIONAL, step_doc_t, target, number_quantity_fields),
    CYAML_FIELD_ENUM_PTR("wait_state", CYAML_FLAG_OPTIONAL | CYAML_FLAG_STRICT, step_doc_t, wait_state,
                         state_strings, CYAML_ARRAY_LEN(state_strings)),
    CYAML_FIELD_MAPPING_PTR("wait", CYAML_FLAG_OPTIONAL, step_doc_t, wait, number_quantity_fields),
    CYAML_FIELD_END};

static const cyaml_schema_value_t step_schema = {CYAML_VALUE_MAPPING(CYAML_FLAG_DEFAULT, step_doc_t, step_fields)};

typedef struct {
    cycle_doc_t *cycle;
    realtime_doc_t *realtime;
    io_doc_t *io;
    sim_doc_t *sim;
    controller_files_doc_t *controller;
    dds_doc_t *dds;
    int program_autostart;
    step_doc_t *program;
    unsigned program_count;
} runtime_doc_t;

static const cyaml_schema_field_t runtime_fields[] = {
    SECTION(runtime_doc_t, cycle, cycle_fields),
    SECTION(runtime_doc_t, realtime, realtime_fields),
    SECTION(runtime_doc_t, io, io_fields),
    SECTION(runtime_doc_t, sim, sim_fields),
    SECTION(runtime_doc_t, controller, controller_files_fields),
    SECTION(runtime_doc_t, dds, dds_fields),
    BOOLEAN(runtime_doc_t, program_autostart),
    CYAML_FIELD_SEQUENCE("program", CYAML_FLAG_POINTER, runtime_doc_t, program, &step_schema, 0, CYAML_UNLIMITED),
    CYAML_FIELD_END};

static const cyaml_schema_value_t runtime_schema = {
    CYAML_VALUE_MAPPING(CYAML_FLAG_POINTER, runtime_doc_t, runtime_fields)};

/* ------------------------------------------------------------------------
 * Schema: configs/plant.yaml (units and ranges: svsdp_plant_param_info)
 * ---------------------------------------------------------------------- */

typedef struct {
    quantity_t *piston_diameter, *rod_diameter, *stroke, *dead_volume_a, *dead_volume_b, *leakage,
        *end_stop_stiffness, *end_stop_damping;
} plant_cylinder_doc_t;

static const cyaml_schema_field_t plant_cylinder_fields[] = {
    QUANTITY(plant_cylinder_doc_t, piston_diameter),
    QUANTITY(plant_cylinder_doc_t, rod_diameter),
    QUANTITY(plant_cylinder_doc_t, stroke),
    QUANTITY(plant_cylinder_doc_t, dead_volume_a),
    QUANTITY(plant_cylinder_doc_t, dead_volume_b),
    QUANTITY(plant_cylinder_doc_t, leakage),
    QUANTITY(plant_cylinder_doc_t, end_stop_stiffness),
    QUANTITY(plant_cylinder_doc_t, end_stop_damping),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *moving_mass, *coulomb_friction, *stribeck_friction, *stribeck_velocity, *viscous_friction,
        *friction_tanh_gain;
} plant_mechanics_doc_t;

static const cyaml_schema_field_t plant_mechanics_fields[] = {
    QUANTITY(plant_mechanics_doc_t, moving_mass),
    QUANTITY(plant_mechanics_doc_t, coulomb_friction),
    QUANTITY(plant_mechanics_doc_t, stribeck_friction),
    QUANTITY(plant_mechanics_doc_t, stribeck_velocity),
    QUANTITY(plant_mechanics_doc_t, viscous_friction),
    QUANTITY(plant_mechanics_doc_t, friction_tanh_gain),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *bulk_modulus_oil, *air_fraction, *polytropic_index, *atmospheric_pressure, *tank_pressure,
        *min_absolute_pressure;
} plant_fluid_doc_t;

static const cyaml_schema_field_t plant_fluid_fields[] = {
    QUANTITY(plant_fluid_doc_t, bulk_modulus_oil),
    QUANTITY(plant_fluid_doc_t, air_fraction),
    QUANTITY(plant_fluid_doc_t, polytropic_index),
    QUANTITY(plant_fluid_doc_t, atmospheric_pressure),
    QUANTITY(plant_fluid_doc_t, tank_pressure),
    QUANTITY(plant_fluid_doc_t, min_absolute_pressure),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *p1_displacement, *p2_displacement, *p3_displacement, *p1_leakage, *p2_leakage, *p3_leakage,
        *manifold_volume_p2;
} plant_pumps_doc_t;

static const cyaml_schema_field_t plant_pumps_fields[] = {
    QUANTITY(plant_pumps_doc_t, p1_displacement),
    QUANTITY(plant_pumps_doc_t, p2_displacement),
    QUANTITY(plant_pumps_doc_t, p3_displacement),
    QUANTITY(plant_pumps_doc_t, p1_leakage),
    QUANTITY(plant_pumps_doc_t, p2_leakage),
    QUANTITY(plant_pumps_doc_t, p3_leakage),
    QUANTITY(plant_pumps_doc_t, manifold_volume_p2),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *cracking_pressure, *full_open_pressure, *flow_coefficient;
} plant_check_valves_doc_t;

static const cyaml_schema_field_t plant_check_valves_fields[] = {
    QUANTITY(plant_check_valves_doc_t, cracking_pressure),
    QUANTITY(plant_check_valves_doc_t, full_open_pressure),
    QUANTITY(plant_check_valves_doc_t, flow_coefficient),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *setting, *flow_gain;
} plant_relief_valves_doc_t;

static const cyaml_schema_field_t plant_relief_valves_fields[] = {
    QUANTITY(plant_relief_valves_doc_t, setting),
    QUANTITY(plant_relief_valves_doc_t, flow_gain),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *flow_coefficient, *opening_at_command, *natural_frequency, *damping, *laminar_pressure;
} plant_valve_doc_t;

static const cyaml_schema_field_t plant_valve_fields[] = {
    QUANTITY(plant_valve_doc_t, flow_coefficient),
    TABLE_QUANTITY(plant_valve_doc_t, opening_at_command),
    QUANTITY(plant_valve_doc_t, natural_frequency),
    QUANTITY(plant_valve_doc_t, damping),
    QUANTITY(plant_valve_doc_t, laminar_pressure),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *speed_limit, *acceleration_limit, *natural_frequency, *damping, *inertia, *torque_limit,
        *winding_resistance, *torque_constant;
} plant_drive_doc_t;

static const cyaml_schema_field_t plant_drive_fields[] = {
    QUANTITY(plant_drive_doc_t, speed_limit),
    QUANTITY(plant_drive_doc_t, acceleration_limit),
    QUANTITY(plant_drive_doc_t, natural_frequency),
    QUANTITY(plant_drive_doc_t, damping),
    QUANTITY(plant_drive_doc_t, inertia),
    QUANTITY(plant_drive_doc_t, torque_limit),
    QUANTITY(plant_drive_doc_t, winding_resistance),
    QUANTITY(plant_drive_doc_t, torque_constant),
    CYAML_FIELD_END};

static const cyaml_strval_t load_hold_concept_strings[] = {
    {"none", SVSDP_PLANT_HOLD_NONE}, {"pocv", SVSDP_PLANT_HOLD_POCV}, {"pvlh", SVSDP_PLANT_HOLD_PVLH}};

typedef struct {
    int concept;
    quantity_t *valve_flow_coefficient, *valve_time_constant, *valve_seat_overlap, *pilot_ratio,
        *pilot_time_constant;
} plant_load_hold_doc_t;

static const cyaml_schema_field_t plant_load_hold_fields[] = {
    CHOICE(plant_load_hold_doc_t, concept, load_hold_concept_strings),
    QUANTITY(plant_load_hold_doc_t, valve_flow_coefficient),
    QUANTITY(plant_load_hold_doc_t, valve_time_constant),
    QUANTITY(plant_load_hold_doc_t, valve_seat_overlap),
    QUANTITY(plant_load_hold_doc_t, pilot_ratio),
    QUANTITY(plant_load_hold_doc_t, pilot_time_constant),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *step;
} plant_integration_doc_t;

static const cyaml_schema_field_t plant_integration_fields[] = {
    QUANTITY(plant_integration_doc_t, step),
    CYAML_FIELD_END};

typedef struct {
    plant_cylinder_doc_t *cylinder;
    plant_mechanics_doc_t *mechanics;
    plant_fluid_doc_t *fluid;
    plant_pumps_doc_t *pumps;
    plant_check_valves_doc_t *check_valves;
    plant_relief_valves_doc_t *relief_valves;
    plant_valve_doc_t *valve;
    plant_drive_doc_t *drive;
    plant_load_hold_doc_t *load_hold;
    plant_integration_doc_t *integration;
} plant_doc_t;

static const cyaml_schema_field_t plant_fields[] = {
    SECTION(plant_doc_t, cylinder, plant_cylinder_fields),
    SECTION(plant_doc_t, mechanics, plant_mechanics_fields),
    SECTION(plant_doc_t, fluid, plant_fluid_fields),
    SECTION(plant_doc_t, pumps, plant_pumps_fields),
    SECTION(plant_doc_t, check_valves, plant_check_valves_fields),
    SECTION(plant_doc_t, relief_valves, plant_relief_valves_fields),
    SECTION(plant_doc_t, valve, plant_valve_fields),
    SECTION(plant_doc_t, drive, plant_drive_fields),
    SECTION(plant_doc_t, load_hold, plant_load_hold_fields),
    SECTION(plant_doc_t, integration, plant_integration_fields),
    CYAML_FIELD_END};

static const cyaml_schema_value_t plant_schema = {CYAML_VALUE_MAPPING(CYAML_FLAG_POINTER, plant_doc_t, plant_fields)};

/* ------------------------------------------------------------------------
 * Schema: configs/controller.yaml
 * ---------------------------------------------------------------------- */

typedef struct {
    quantity_t *friction_scale, *mass_scale;
} controller_estimates_doc_t;

static const cyaml_schema_field_t controller_estimates_fields[] = {
    QUANTITY(controller_estimates_doc_t, friction_scale),
    QUANTITY(controller_estimates_doc_t, mass_scale),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *pset, *motion_damping, *motion_crossover_ratio, *motion_corner_ratio, *level_crossover_ratio,
        *level_corner_ratio, *level_filter_ratio, *level_filter_damping, *friction_velocity, *direction_hysteresis,
        *valve_dp_min, *valve_capacity_margin;
} controller_design_doc_t;

static const cyaml_schema_field_t controller_design_fields[] = {
    QUANTITY(controller_design_doc_t, pset),
    QUANTITY(controller_design_doc_t, motion_damping),
    QUANTITY(controller_design_doc_t, motion_crossover_ratio),
    QUANTITY(controller_design_doc_t, motion_corner_ratio),
    QUANTITY(controller_design_doc_t, level_crossover_ratio),
    QUANTITY(controller_design_doc_t, level_corner_ratio),
    QUANTITY(controller_design_doc_t, level_filter_ratio),
    QUANTITY(controller_design_doc_t, level_filter_damping),
    QUANTITY(controller_design_doc_t, friction_velocity),
    QUANTITY(controller_design_doc_t, direction_hysteresis),
    QUANTITY(controller_design_doc_t, valve_dp_min),
    QUANTITY(controller_design_doc_t, valve_capacity_margin),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *v_max, *a_max, *j_max, *end_margin;
} controller_trajectory_doc_t;

static const cyaml_schema_field_t controller_trajectory_fields[] = {
    QUANTITY(controller_trajectory_doc_t, v_max),
    QUANTITY(controller_trajectory_doc_t, a_max),
    QUANTITY(controller_trajectory_doc_t, j_max),
    QUANTITY(controller_trajectory_doc_t, end_margin),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *following_error_max, *pressure_max, *pressure_rate_max, *position_rate_max, *pressurize_timeout,
        *pressurize_dither, *pressurize_period, *safe_valve_a_cmd, *safe_valve_b_cmd, *drive_enable_timeout,
        *speed_deviation, *speed_deviation_time, *crosscheck_speed_min, *crosscheck_displacement,
        *crosscheck_ratio_min, *crosscheck_ratio_max, *position_stuck_time, *pressure_stuck_time;
} controller_supervisor_doc_t;

static const cyaml_schema_field_t controller_supervisor_fields[] = {
    QUANTITY(controller_supervisor_doc_t, following_error_max),
    QUANTITY(controller_supervisor_doc_t, pressure_max),
    QUANTITY(controller_supervisor_doc_t, pressure_rate_max),
    QUANTITY(controller_supervisor_doc_t, position_rate_max),
    QUANTITY(controller_supervisor_doc_t, pressurize_timeout),
    QUANTITY(controller_supervisor_doc_t, pressurize_dither),
    QUANTITY(controller_supervisor_doc_t, pressurize_period),
    QUANTITY(controller_supervisor_doc_t, safe_valve_a_cmd),
    QUANTITY(controller_supervisor_doc_t, safe_valve_b_cmd),
    QUANTITY(controller_supervisor_doc_t, drive_enable_timeout),
    QUANTITY(controller_supervisor_doc_t, speed_deviation),
    QUANTITY(controller_supervisor_doc_t, speed_deviation_time),
    QUANTITY(controller_supervisor_doc_t, crosscheck_speed_min),
    QUANTITY(controller_supervisor_doc_t, crosscheck_displacement),
    QUANTITY(controller_supervisor_doc_t, crosscheck_ratio_min),
    QUANTITY(controller_supervisor_doc_t, crosscheck_ratio_max),
    QUANTITY(controller_supervisor_doc_t, position_stuck_time),
    QUANTITY(controller_supervisor_doc_t, pressure_stuck_time),
    CYAML_FIELD_END};

typedef struct {
    quantity_t *pressure_limit, *pressure_limit_time_constant, *quick_stop_deceleration, *quick_stop_jerk;
} controller_limits_doc_t;

static const cyaml_schema_field_t controller_limits_fields[] = {
    QUANTITY(controller_limits_doc_t, pressure_limit),
    QUANTITY(controller_limits_doc_t, pressure_limit_time_constant),
    QUANTITY(controller_limits_doc_t, quick_stop_deceleration),
    QUANTITY(controller_limits_doc_t, quick_stop_jerk),
    CYAML_FIELD_END};

/* fault_reaction: one stop category per fault, the fields in the order of
 * the SVSDP_FAULT_* bits (svsdp_fault_name, lower case) */
typedef struct {
    quantity_t *sensor_invalid, *position_range, *pressure_range, *speed_range, *position_rate, *pressure_rate,
        *following_error, *pressurize_timeout, *external, *control_invalid, *stale_input, *drive_fault,
        *drive_not_ready, *position_frozen, *speed_deviation, *sensor_stuck;
} controller_reaction_doc_t;

static const cyaml_schema_field_t controller_reaction_fields[] = {
    QUANTITY(controller_reaction_doc_t, sensor_invalid),
    QUANTITY(controller_reaction_doc_t, position_range),
    QUANTITY(controller_reaction_doc_t, pressure_range),
    QUANTITY(controller_reaction_doc_t, speed_range),
    QUANTITY(controller_reaction_doc_t, position_rate),
    QUANTITY(controller_reaction_doc_t, pressure_rate),
    QUANTITY(controller_reaction_doc_t, following_error),
    QUANTITY(controller_reaction_doc_t, pressurize_timeout),
    QUANTITY(controller_reaction_doc_t, external),
    QUANTITY(controller_reaction_doc_t, control_invalid),
    QUANTITY(controller_reaction_doc_t, stale_input),
    QUANTITY(controller_reaction_doc_t, drive_fault),
    QUANTITY(controller_reaction_doc_t, drive_not_ready),
    QUANTITY(controller_reaction_doc_t, position_frozen),
    QUANTITY(controller_reaction_doc_t, speed_deviation),
    QUANTITY(controller_reaction_doc_t, sensor_stuck),
    CYAML_FIELD_END};

typedef struct {
    controller_estimates_doc_t *estimates;
    controller_design_doc_t *design;
    controller_trajectory_doc_t *trajectory;
    controller_supervisor_doc_t *supervisor;
    controller_limits_doc_t *limits;
    controller_reaction_doc_t *fault_reaction;
} controller_doc_t;

static const cyaml_schema_field_t controller_fields[] = {
    SECTION(controller_doc_t, estimates, controller_estimates_fields),
    SECTION(controller_doc_t, design, controller_design_fields),
    SECTION(controller_doc_t, trajectory, controller_trajectory_fields),
    SECTION(controller_doc_t, supervisor, controller_supervisor_fields),
    SECTION(controller_doc_t, limits, controller_limits_fields),
    SECTION(controller_doc_t, fault_reaction, controller_reaction_fields),
    CYAML_FIELD_END};

static const cyaml_schema_value_t controller_schema = {
    CYAML_VALUE_MAPPING(CYAML_FLAG_POINTER, controller_doc_t, controller_fields)};

/* ------------------------------------------------------------------------
 * Expected units and ranges
 * ---------------------------------------------------------------------- */

typedef enum {
    STORE_NONE = 0,  /* checked here, stored by the caller (program steps) */
    STORE_DOUBLE,    /* double[count] at offset */
    STORE_INT,       /* int at offset (Q_INTEGER) */
    STORE_REAL       /* svsdp_real at offset */
} store_t;

enum {
    Q_MIN_OPEN = 1,      /* min itself is not allowed */
    Q_INTEGER = 2,       /* a whole number */
    Q_SLCAN_BITRATE = 4  /* one of slcan_bitrates */
};

typedef struct {
    const char *key;  /* dotted YAML key; "program[]." applies to every step */
    const char *unit; /* exactly as written in the YAML */
    double min, max;  /* inclusive range (see Q_MIN_OPEN) */
    unsigned flags;   /* Q_* */
    store_t store;
    size_t offset;    /* into the document's destination struct */
    size_t count;     /* 1, or the length of a table quantity */
} quantity_rule_t;

/* The bitrates of the SLCAN "Sn" command. */
static const double slcan_bitrates[] = {10e3, 20e3, 50e3, 100e3, 125e3, 250e3, 500e3, 800e3, 1e6};

/* What configs/controller.yaml fills. */
typedef struct {
    svsdp_design_targets_t targets;
    double friction_scale, mass_scale; /* estimate / nominal, applied to the model */
    double reaction[SVSDP_FAULT_COUNT]; /* stop category of each fault bit */
} controller_values_t;

#define RT_DOUBLE(key, unit, lo, hi, flags, field) \
    {key, unit, lo, hi, flags, STORE_DOUBLE, offsetof(rt_config_t, field), 1}
#define RT_INT(key, lo, hi, field) {key, "1", lo, hi, Q_INTEGER, STORE_INT, offsetof(rt_config_t, field), 1}
#define RT_STEP(key, unit, lo, hi) {key, unit, lo, hi, 0, STORE_NONE, 0, 1}
#define TARGET(key, unit, lo, hi, flags, field) \
    {key, unit, lo, hi, flags, STORE_REAL, offsetof(controller_values_t, targets.field), 1}
#define ESTIMATE(key, field) {key, "1", 0.0, 10.0, Q_MIN_OPEN, STORE_DOUBLE, offsetof(controller_values_t, field), 1}
#define REACTION(key, bit) \
    {"fault_reaction." key, "1", 0.0, 2.0, Q_INTEGER, STORE_DOUBLE, offsetof(controller_values_t, reaction[bit]), 1}

/* configs/runtime.yaml. The initial state and the program's targets are
 * checked against the plant and the design afterwards (check_across). */
static const quantity_rule_t runtime_quantities[] = {
    /*        key                          unit     min      max    flags       field */
    RT_DOUBLE("cycle.period",              "s",     RT_PERIOD_MIN_S, RT_PERIOD_MAX_S, 0, period_s),
    RT_INT(   "cycle.overrun_fault_count",          1,       1e6,               overrun_fault_count),
    RT_DOUBLE("cycle.duration",            "s",     0.0,     1e9,   0,          duration_s),
    RT_DOUBLE("cycle.stop_time",           "s",     0.0,     60.0,  Q_MIN_OPEN, stop_time_s),
    RT_DOUBLE("cycle.progress_period",     "s",     0.0,     3600., 0,          progress_period_s),
    RT_INT(   "realtime.sched_priority",            0,       99,                sched_priority),
    RT_INT(   "realtime.cpu",                       -1,      1023,              cpu),
    RT_INT(   "io.input_timeout_periods",  1, RT_INPUT_TIMEOUT_PERIODS_MAX,         input_timeout_periods),
    RT_DOUBLE("io.enable_wait",            "s",     0.0,     60.0,  0,          enable_wait_s),
    {"io.can_bitrate", "bit/s", 10e3, 1e6, Q_INTEGER | Q_SLCAN_BITRATE, STORE_INT,
     offsetof(rt_config_t, can_bitrate_bps), 1},
    RT_DOUBLE("sim.initial.position",      "m",     0.0,     10.0,  0,          sim_x0_m),
    RT_DOUBLE("sim.initial.pressure_a",    "Pa",    -1.2e5,  1e8,   0,          sim_pA0_Pa),
    RT_DOUBLE("sim.initial.pressure_b",    "Pa",    -1.2e5,  1e8,   0,          sim_pB0_Pa),
    RT_DOUBLE("sim.load_force",            "N",     -1e7,    1e7,   0,          sim_load_force_N),
    RT_INT(   "dds.domain_id",                      0,       230,               dds_domain_id),
    RT_INT(   "dds.telemetry_decimation",           1,       1e6,               telemetry_decimation),
    RT_DOUBLE("dds.command_rate_limit",    "1/s",   0.0,     1e6,   Q_MIN_OPEN, command_rate_limit_hz),
    RT_STEP(  "program[].target",          "m",     0.0,     10.0),
    RT_STEP(  "program[].wait",            "s",     0.0,     1e6),
};

/* configs/controller.yaml: units as harness/svsdp/control/controller.py TARGETS;
 * wide plausibility ranges (svsdp_design checks consistency). */
static const quantity_rule_t controller_quantities[] = {
    ESTIMATE("estimates.friction_scale", friction_scale),
    ESTIMATE("estimates.mass_scale", mass_scale),
    /*     key                                  unit      min   max    flags       field */
    TARGET("design.pset",                       "Pa",     0.0,  1e8,   Q_MIN_OPEN, pset_Pa),
    TARGET("design.motion_damping",             "1",      0.0,  10.0,  Q_MIN_OPEN, motion_damping),
    TARGET("design.motion_crossover_ratio",     "1",      0.0,  10.0,  Q_MIN_OPEN, motion_crossover_ratio),
    TARGET("design.motion_corner_ratio",        "1",      0.0,  100.0, Q_MIN_OPEN, motion_corner_ratio),
    TARGET("design.level_crossover_ratio",      "1",      0.0,  10.0,  Q_MIN_OPEN, level_crossover_ratio),
    TARGET("design.level_corner_ratio",         "1",      0.0,  100.0, Q_MIN_OPEN, level_corner_ratio),
    TARGET("design.level_filter_ratio",         "1",      0.0,  100.0, Q_MIN_OPEN, level_filter_ratio),
    TARGET("design.level_filter_damping",       "1",      0.0,  10.0,  Q_MIN_OPEN, level_filter_damping),
    TARGET("design.friction_velocity",          "m/s",    0.0,  1.0,   Q_MIN_OPEN, friction_velocity_mps),
    TARGET("design.direction_hysteresis",       "rad/s",  0.0,  1e3,   0,          direction_hysteresis_radps),
    TARGET("design.valve_dp_min",               "Pa",     0.0,  1e7,   Q_MIN_OPEN, valve_dp_min_Pa),
    TARGET("design.valve_capacity_margin",      "1",      0.0,  1.0,   Q_MIN_OPEN, valve_capacity_margin),
    TARGET("trajectory.v_max",                  "m/s",    0.0,  10.0,  Q_MIN_OPEN, v_max_mps),
    TARGET("trajectory.a_max",                  "m/s^2",  0.0,  1e3,   Q_MIN_OPEN, a_max_mps2),
    TARGET("trajectory.j_max",                  "m/s^3",  0.0,  1e5,   Q_MIN_OPEN, j_max_mps3),
    TARGET("trajectory.end_margin",             "m",      0.0,  10.0,  0,          end_margin_m),
    TARGET("supervisor.following_error_max",    "m",      0.0,  10.0,  Q_MIN_OPEN, following_error_max_m),
    TARGET("supervisor.pressure_max",           "Pa",     0.0,  1e9,   Q_MIN_OPEN, pressure_max_Pa),
    TARGET("supervisor.pressure_rate_max",      "Pa/s",   0.0,  1e13,  Q_MIN_OPEN, pressure_rate_max_Paps),
    TARGET("supervisor.position_rate_max",      "m/s",    0.0,  1e3,   Q_MIN_OPEN, position_rate_max_mps),
    TARGET("supervisor.pressurize_timeout",     "s",      0.0,  1e4,   Q_MIN_OPEN, pressurize_timeout_s),
    TARGET("supervisor.pressurize_dither",      "m",      0.0,  1.0,   0,          pressurize_dither_m),
    TARGET("supervisor.pressurize_period",      "s",      0.0,  1e3,   Q_MIN_OPEN, pressurize_period_s),
    TARGET("supervisor.safe_valve_a_cmd",       "1",      0.0,  1.0,   0,          safe_valve_a_cmd),
    TARGET("supervisor.safe_valve_b_cmd",       "1",      0.0,  1.0,   0,          safe_valve_b_cmd),
    TARGET("supervisor.drive_enable_timeout",   "s",      0.0,  60.0,  Q_MIN_OPEN, drive_enable_timeout_s),
    TARGET("supervisor.speed_deviation",        "rad/s",  0.0,  1e9,   Q_MIN_OPEN, speed_deviation_radps),
    TARGET("supervisor.speed_deviation_time",   "s",      0.0,  60.0,  Q_MIN_OPEN, speed_deviation_time_s),
    TARGET("supervisor.crosscheck_speed_min",   "rad/s",  0.0,  1e9,   Q_MIN_OPEN, crosscheck_speed_min_radps),
    TARGET("supervisor.crosscheck_displacement", "m",     0.0,  1.0,   Q_MIN_OPEN, crosscheck_displacement_m),
    TARGET("supervisor.crosscheck_ratio_min",   "1",      0.0,  1.0,   Q_MIN_OPEN, crosscheck_ratio_min),
    TARGET("supervisor.crosscheck_ratio_max",   "1",      1.0,  100.0, Q_MIN_OPEN, crosscheck_ratio_max),
    TARGET("supervisor.position_stuck_time",    "s",      0.0,  60.0,  0,          position_stuck_time_s),
    TARGET("supervisor.pressure_stuck_time",    "s",      0.0,  60.0,  0,          pressure_stuck_time_s),
    TARGET("limits.pressure_limit",             "Pa",     0.0,  1e9,   Q_MIN_OPEN, pressure_limit_Pa),
    TARGET("limits.pressure_limit_time_constant", "s",    0.0,  10.0,  Q_MIN_OPEN, pressure_limit_time_constant_s),
    TARGET("limits.quick_stop_deceleration",    "m/s^2",  0.0,  1e3,   Q_MIN_OPEN, quick_stop_a_mps2),
    TARGET("limits.quick_stop_jerk",            "m/s^3",  0.0,  1e5,   Q_MIN_OPEN, quick_stop_j_mps3),
    REACTION("sensor_invalid", 0),   REACTION("position_range", 1),     REACTION("pressure_range", 2),
    REACTION("speed_range", 3),      REACTION("position_rate", 4),      REACTION("pressure_rate", 5),
    REACTION("following_error", 6),  REACTION("pressurize_timeout", 7), REACTION("external", 8),
    REACTION("control_invalid", 9),  REACTION("stale_input", 10),       REACTION("drive_fault", 11),
    REACTION("drive_not_ready", 12), REACTION("position_frozen", 13),   REACTION("speed_deviation", 14),
    REACTION("sensor_stuck", 15),
};

static const char *const statuses[] = {"source", "derived", "inferred", "assumed", "design"};
#define STATUSES_TEXT "one of source, derived, inferred, assumed, design"

/* One kind of YAML file: its schema and where its units come from. */
typedef struct {
    const cyaml_schema_value_t *schema;
    const quantity_rule_t *rules; /* NULL: the plant's parameter table */
    size_t n_rules;
    int require_status;           /* every quantity needs a valid status */
} doc_kind_t;

static const doc_kind_t runtime_kind = {&runtime_schema, runtime_quantities, CYAML_ARRAY_LEN(runtime_quantities), 0};
static const doc_kind_t plant_kind = {&plant_schema, NULL, 0, 1};
static const doc_kind_t controller_kind = {&controller_schema, controller_quantities,
                                           CYAML_ARRAY_LEN(controller_quantities), 1};

/* The file being read and where its messages go. */
typedef struct {
    const doc_kind_t *kind;
    const char *file;
    char *err;
    size_t err_size;
} reader_t;

/* ------------------------------------------------------------------------
 * Messages
 * ---------------------------------------------------------------------- */

typedef struct {
    char s[400];
} text_t;

static text_t text(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static text_t text(const char *fmt, ...) {
    text_t t;
    va_list args;
    va_start(args, fmt);
    vsnprintf(t.s, sizeof t.s, fmt, args);
    va_end(args);
    return t;
}

/* Appends to t (truncating). */
static void append(text_t *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void append(text_t *t, const char *fmt, ...) {
    size_t used = strlen(t->s);
    va_list args;
    va_start(args, fmt);
    vsnprintf(t->s + used, sizeof t->s - used, fmt, args);
    va_end(args);
}

/* "5 s"; dimensionless ("1") values without the unit. */
static text_t value_text(double v, const char *unit) {
    return strcmp(unit, "1") == 0 ? text("%.10g", v) : text("%.10g %s", v, unit);
}

/* What a rule accepts, e.g. "(0, 0.1] s", "an integer in [0, 99]". */
static text_t expected_range(const quantity_rule_t *r) {
    const char *unit = strcmp(r->unit, "1") == 0 ? "" : r->unit;
    const char *space = unit[0] != '\0' ? " " : "";
    text_t t = text("%s", "");
    if (r->flags & Q_SLCAN_BITRATE) {
        append(&t, "one of");
        for (size_t i = 0; i < CYAML_ARRAY_LEN(slcan_bitrates); ++i) {
            append(&t, "%s %.10g", i ? "," : "", slcan_bitrates[i]);
        }
        append(&t, "%s%s", space, unit);
        return t;
    }
    if (r->flags & Q_INTEGER) {
        append(&t, "an integer in ");
    }
    append(&t, "%c%.10g, %.10g]%s%s", (r->flags & Q_MIN_OPEN) ? '(' : '[', r->min, r->max, space, unit);
    return t;
}

/* The same after "value": "in (0, 0.1] s", "an integer in [0, 99]". */
static text_t value_phrase(const quantity_rule_t *r) {
    return (r->flags & (Q_INTEGER | Q_SLCAN_BITRATE)) ? expected_range(r) : text("in %s", expected_range(r).s);
}

/* "FILE: KEY: <message>" into the reader's err; returns -1. */
static int fail(const reader_t *rd, const char *key, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static int fail(const reader_t *rd, const char *key, const char *fmt, ...) {
    int n = key != NULL ? snprintf(rd->err, rd->err_size, "%s: %s: ", rd->file, key)
                        : snprintf(rd->err, rd->err_size, "%s: ", rd->file);
    if (n >= 0 && (size_t)n < rd->err_size) {
        va_list args;
        va_start(args, fmt);
        vsnprintf(rd->err + n, rd->err_size - (size_t)n, fmt, args);
        va_end(args);
    }
    return -1;
}

/* ------------------------------------------------------------------------
 * Finding keys: the schemas are the only description of the layout
 * ---------------------------------------------------------------------- */

static const cyaml_schema_field_t *find_field(const cyaml_schema_value_t *mapping, const char *key, size_t len) {
    if (mapping == NULL || mapping->type != CYAML_MAPPING) {
        return NULL;
    }
    for (const cyaml_schema_field_t *f = mapping->mapping.fields; f->key != NULL; ++f) {
        if (strlen(f->key) == len && strncmp(f->key, key, len) == 0) {
            return f;
        }
    }
    return NULL;
}

/* The loaded data at dotted key (every field on the way is a pointer
 * field); NULL when the schema has no such key or it is absent. */
static const void *lookup(const cyaml_schema_value_t *schema, const void *data, const char *key) {
    for (;;) {
        const size_t len = strcspn(key, ".");
        const cyaml_schema_field_t *f = find_field(schema, key, len);
        if (f == NULL || data == NULL || !(f->value.flags & CYAML_FLAG_POINTER)) {
            return NULL;
        }
        data = *(const void *const *)((const char *)data + f->data_offset);
        if (key[len] == '\0') {
            return data;
        }
        schema = &f->value;
        key += len + 1;
    }
}

/* A row of the plant's parameter table as a rule. */
static quantity_rule_t rule_from_row(const svsdp_plant_param_info_t *row) {
    const quantity_rule_t rule = {row->name, row->unit, row->min, row->max, 0, STORE_DOUBLE, row->offset, row->count};
    return rule;
}

/* The rule for a key ("program[3].wait" matches "program[].wait"). */
static int rule_for(const doc_kind_t *kind, const char *key, quantity_rule_t *rule) {
    char general[KEY_MAX];
    size_t n = 0;
    for (const char *k = key; *k != '\0' && n + 1 < sizeof general; ++k) {
        general[n++] = *k;
        if (*k == '[') {
            k += strspn(k + 1, "0123456789");
        }
    }
    general[n] = '\0';
    if (kind->rules == NULL) {
        for (size_t i = 0; i < svsdp_plant_param_count(); ++i) {
            const svsdp_plant_param_info_t *row = svsdp_plant_param_info(i);
            if (strcmp(row->name, general) == 0) {
                *rule = rule_from_row(row);
                return 1;
            }
        }
        return 0;
    }
    for (size_t i = 0; i < kind->n_rules; ++i) {
        if (strcmp(kind->rules[i].key, general) == 0) {
            *rule = kind->rules[i];
            return 1;
        }
    }
    return 0;
}

/* ------------------------------------------------------------------------
 * Quantity checks
 * ---------------------------------------------------------------------- */

static int in_range(const quantity_rule_t *r, double v) {
    const int above_min = (r->flags & Q_MIN_OPEN) ? v > r->min : v >= r->min;
    if (!(above_min && v <= r->max)) { /* also NaN */
        return 0;
    }
    if ((r->flags & Q_INTEGER) && v != floor(v)) {
        return 0;
    }
    if (r->flags & Q_SLCAN_BITRATE) {
        for (size_t i = 0; i < CYAML_ARRAY_LEN(slcan_bitrates); ++i) {
            if (v == slcan_bitrates[i]) {
                return 1;
            }
        }
        return 0;
    }
    return 1;
}

/* Check quantity q at key against rule; its rule->count values go to v. */
static int check_quantity(const reader_t *rd, const char *key, const quantity_t *q, const quantity_rule_t *rule,
                          double v[VALUES_MAX]) {
    const int table = rule->count > 1;
    const double *given = table ? q->values : q->value;
    const unsigned count = table ? q->values_count : 1;

    if (given == NULL) {
        return fail(rd, key, "no value: expected {value: %s, unit: '%s'} with value %s",
                    table ? "[numbers]" : "number", rule->unit, value_phrase(rule).s);
    }
    text_t shown = table ? text("%s", "[") : text("%.10g", given[0]); /* the number(s) only */
    for (unsigned i = 0; table && i < count; ++i) {
        append(&shown, "%s%.10g", i ? ", " : "", given[i]);
    }
    if (table) {
        append(&shown, "]");
    }
    if (q->unit == NULL) {
        return fail(rd, key, "value %s without a unit: expected unit '%s'", shown.s, rule->unit);
    }
    if (strcmp(q->unit, rule->unit) != 0) {
        return fail(rd, key, "value %s with unit '%s': expected unit '%s'", shown.s, q->unit, rule->unit);
    }
    if (strcmp(rule->unit, "1") != 0) {
        append(&shown, " %s", rule->unit);
    }
    if (q->status != NULL || rd->kind->require_status) {
        int known = 0;
        for (size_t i = 0; q->status != NULL && i < CYAML_ARRAY_LEN(statuses); ++i) {
            known |= strcmp(q->status, statuses[i]) == 0;
        }
        if (!known) {
            return q->status == NULL ? fail(rd, key, "value %s without a status: expected status " STATUSES_TEXT,
                                            shown.s)
                                     : fail(rd, key, "status '%s': expected " STATUSES_TEXT, q->status);
        }
    }
    if (count != rule->count) {
        return fail(rd, key, "%u values %s: expected a list of %zu numbers in %s", count, shown.s, rule->count,
                    expected_range(rule).s);
    }
    for (unsigned i = 0; i < count; ++i) {
        if (!in_range(rule, given[i])) {
            return table ? fail(rd, key, "value %s: element %u is %.10g: expected %s", shown.s, i, given[i],
                                expected_range(rule).s)
                         : fail(rd, key, "value %s: expected %s", shown.s, expected_range(rule).s);
        }
        v[i] = given[i];
    }
    return 0;
}

static void store(const quantity_rule_t *rule, void *base, const double *v) {
    char *at = (char *)base + rule->offset;
    switch (rule->store) {
    case STORE_DOUBLE:
        memcpy(at, v, rule->count * sizeof(double));
        break;
    case STORE_INT: {
        const int i = (int)v[0];
        memcpy(at, &i, sizeof i);
        break;
    }
    case STORE_REAL: {
        const svsdp_real r = (svsdp_real)v[0];
        memcpy(at, &r, sizeof r);
        break;
    }
    case STORE_NONE:
        break;
    }
}

/* Check and store every quantity of rules (those with a store). */
static int quantities_from_doc(const reader_t *rd, const void *doc, const quantity_rule_t *rules, size_t n,
                               void *base) {
    for (size_t i = 0; i < n; ++i) {
        const quantity_t *q;
        double v[VALUES_MAX];
        if (rules[i].store == STORE_NONE) {
            continue;
        }
        q = lookup(rd->kind->schema, doc, rules[i].key);
        if (q == NULL) { /* the schema requires every key: a schema/table mismatch */
            return fail(rd, rules[i].key, "internal error: the schema of rt_config.c has no such key");
        }
        if (check_quantity(rd, rules[i].key, q, &rules[i], v) != 0) {
            return -1;
        }
        store(&rules[i], base, v);
    }
    return 0;
}

/* ------------------------------------------------------------------------
 * Loading a file: libcyaml with its log captured into the message
 * ---------------------------------------------------------------------- */

#define CAPTURE_FRAMES 16

/* libcyaml's error log: the first message and the backtrace (innermost
 * first), e.g. "Load: Invalid ENUM value: jump" then
 * "  in mapping field 'request' (line: 4, column: 15)",
 * "  in sequence entry '2' (line: 4, column: 5)". */
typedef struct {
    char field[64]; /* "in mapping field 'NAME'", or "" */
    long entry;     /* "in sequence entry 'N'" (counted from 1), or 0 */
    unsigned line, column;
} cyaml_frame_t;

typedef struct {
    char message[256];
    cyaml_frame_t frame[CAPTURE_FRAMES];
    int frames;
} cyaml_capture_t;

static void capture_log(cyaml_log_t level, void *ctx, const char *fmt, va_list args) {
    cyaml_capture_t *c = ctx;
    char line[512];
    const char *s = line;
    (void)level;
    vsnprintf(line, sizeof line, fmt, args);
    line[strcspn(line, "\n")] = '\0';
    if (strncmp(s, "Load: ", 6) == 0) {
        s += 6;
    }
    if (strncmp(s, "  in ", 5) == 0) {
        if (c->frames < CAPTURE_FRAMES) {
            cyaml_frame_t *f = &c->frame[c->frames++];
            memset(f, 0, sizeof *f);
            if (sscanf(s, "  in mapping field '%63[^']' (line: %u, column: %u)", f->field, &f->line,
                       &f->column) < 1 &&
                sscanf(s, "  in sequence entry '%ld' (line: %u, column: %u)", &f->entry, &f->line, &f->column) < 1) {
                /* "  in mapping (...)": no name */
                f->field[0] = '\0';
                f->entry = 0;
                f->line = 0;
            }
        }
    } else if (strncmp(s, "Backtrace:", 10) != 0 && c->message[0] == '\0') {
        snprintf(c->message, sizeof c->message, "%.*s", (int)sizeof c->message - 1, s);
    }
}

/* "keys a, b, c" of a mapping schema. */
static text_t keys_of(const cyaml_schema_value_t *mapping) {
    text_t t = text("keys ");
    if (mapping == NULL || mapping->type != CYAML_MAPPING) {
        return text("a key of the schema");
    }
    for (const cyaml_schema_field_t *f = mapping->mapping.fields; f->key != NULL; ++f) {
        append(&t, "%s%s", f == mapping->mapping.fields ? "" : ", ", f->key);
    }
    return t;
}

/* A description of what the schema expects at key (node: its schema). */
static text_t describe(const doc_kind_t *kind, const char *key, const cyaml_schema_value_t *node) {
    quantity_rule_t rule;
    const char *leaf = strrchr(key, '.');
    if (rule_for(kind, key, &rule)) {
        return text("a quantity {value, unit: '%s'} with value %s", rule.unit, value_phrase(&rule).s);
    }
    if (leaf != NULL) {
        char parent[KEY_MAX];
        snprintf(parent, sizeof parent, "%.*s", (int)(leaf - key), key);
        if (rule_for(kind, parent, &rule)) {
            if (strcmp(leaf, ".value") == 0) {
                return rule.count > 1 ? text("a list of %zu numbers in %s", rule.count, expected_range(&rule).s)
                                      : text("a number %s", value_phrase(&rule).s);
            }
            if (strcmp(leaf, ".unit") == 0) {
                return text("the unit '%s'", rule.unit);
            }
        }
    }
    if (node == NULL) {
        return text("what the schema allows");
    }
    switch (node->type) {
    case CYAML_MAPPING:
        return text("a mapping with %s", keys_of(node).s);
    case CYAML_ENUM: {
        text_t t = text("one of ");
        for (uint32_t i = 0; i < node->enumeration.count; ++i) {
            append(&t, "%s%s", i ? ", " : "", node->enumeration.strings[i].str);
        }
        return t;
    }
    case CYAML_SEQUENCE:
        return node->sequence.entry->type == CYAML_MAPPING ? text("a list of mappings with %s", keys_of(node->sequence.entry).s)
                                                           : text("a list");
    case CYAML_FLOAT:
        return text("a number");
    case CYAML_STRING:
        return text("a string");
    default:
        return text("what the schema allows");
    }
}

static const char *event_name(const char *event) {
    if (strncmp(event, "SEQUENCE", 8) == 0) return "a list";
    if (strncmp(event, "MAPPING", 7) == 0) return "a mapping";
    if (strncmp(event, "SCALAR", 6) == 0) return "a single value";
    if (strncmp(event, "ALIAS", 5) == 0) return "an alias";
    return event;
}

/* Turn libcyaml's error (code e, log c) into our message. */
static int cyaml_failure(const reader_t *rd, cyaml_err_t e, const cyaml_capture_t *c) {
    static const char unexpected[] = "Unexpected key: ";
    static const char missing[] = "Missing required mapping field: ";
    static const char invalid[] = "Invalid ";
    static const char expecting[] = "Expecting ";
    static const char twice[] = "Mapping field already seen: ";
    const char *m = c->message;
    const int is_missing = strncmp(m, missing, sizeof missing - 1) == 0;
    const cyaml_schema_value_t *node = rd->kind->schema;
    char key[KEY_MAX] = "";
    text_t where = text("%s", "");
    int first = c->frames - 1, last = 0;

    if (m[0] == '\0') { /* nothing logged: e.g. the file could not be opened */
        return e == CYAML_ERR_FILE_OPEN ? fail(rd, NULL, "cannot open: %s", strerror(errno))
                                        : fail(rd, NULL, "cannot load: %s", cyaml_strerror(e));
    }
    /* For a missing field libcyaml's innermost frame is a sibling, not a parent. */
    if (is_missing && c->frames > 0 && c->frame[0].field[0] != '\0') {
        last = 1;
    }
    for (int i = first; i >= last; --i) {
        size_t used = strlen(key);
        if (c->frame[i].field[0] != '\0') {
            const cyaml_schema_field_t *f = find_field(node, c->frame[i].field, strlen(c->frame[i].field));
            snprintf(key + used, sizeof key - used, "%s%s", used ? "." : "", c->frame[i].field);
            node = f != NULL ? &f->value : NULL;
        } else if (c->frame[i].entry > 0) {
            snprintf(key + used, sizeof key - used, "[%ld]", c->frame[i].entry - 1);
            node = node != NULL && node->type == CYAML_SEQUENCE ? node->sequence.entry : NULL;
        }
    }
    if (c->frames > 0 && c->frame[0].line > 0 && !is_missing) {
        where = text(" (line %u, column %u)", c->frame[0].line, c->frame[0].column);
    }

    if (strncmp(m, unexpected, sizeof unexpected - 1) == 0 || is_missing) {
        const char *name = m + (is_missing ? sizeof missing : sizeof unexpected) - 1;
        size_t used = strlen(key);
        snprintf(key + used, sizeof key - used, "%s%s", used ? "." : "", name);
        if (!is_missing) {
            return fail(rd, key, "unknown key '%s': expected %s", name, keys_of(node).s);
        }
        const cyaml_schema_field_t *f = find_field(node, name, strlen(name));
        return fail(rd, key, "missing: expected %s", describe(rd->kind, key, f != NULL ? &f->value : NULL).s);
    }
    if (key[0] == '\0') {
        snprintf(key, sizeof key, "(top level)");
    }
    if (strncmp(m, invalid, sizeof invalid - 1) == 0 && strstr(m, " value: ") != NULL) {
        return fail(rd, key, "value '%s'%s: expected %s", strstr(m, " value: ") + 8, where.s,
                    describe(rd->kind, key, node).s);
    }
    if (strncmp(m, expecting, sizeof expecting - 1) == 0 && strstr(m, "got event: ") != NULL) {
        return fail(rd, key, "%s given%s: expected %s", event_name(strstr(m, "got event: ") + 11), where.s,
                    describe(rd->kind, key, node).s);
    }
    if (strncmp(m, twice, sizeof twice - 1) == 0) {
        return fail(rd, key, "given twice%s: expected each key once", where.s);
    }
    if (strncmp(m, "libyaml: ", 9) == 0) {
        return fail(rd, key, "not valid YAML%s: %s", where.s, m + 9);
    }
    return fail(rd, key, "%s%s", m, where.s);
}

/* Load rd->file with rd's schema into *doc (free with free_doc). */
static int load_doc(const reader_t *rd, cyaml_config_t *cc, cyaml_capture_t *capture, void **doc) {
    struct stat st;
    cyaml_err_t e;
    memset(capture, 0, sizeof *capture);
    cc->log_fn = capture_log;
    cc->log_ctx = capture;
    cc->mem_fn = cyaml_mem;
    cc->mem_ctx = NULL;
    cc->log_level = CYAML_LOG_ERROR;
    cc->flags = CYAML_CFG_DEFAULT;
    *doc = NULL;
    if (stat(rd->file, &st) != 0) {
        return fail(rd, NULL, "cannot open (%s): expected a readable YAML file", strerror(errno));
    }
    if (!S_ISREG(st.st_mode)) {
        return fail(rd, NULL, "not a regular file: expected a YAML file");
    }
    e = cyaml_load_file(rd->file, cc, rd->kind->schema, (cyaml_data_t **)doc, NULL);
    if (e != CYAML_OK) {
        return cyaml_failure(rd, e, capture);
    }
    if (*doc == NULL) {
        return fail(rd, NULL, "empty document: expected %s", describe(rd->kind, "", rd->kind->schema).s);
    }
    return 0;
}

static void free_doc(const reader_t *rd, const cyaml_config_t *cc, void *doc) {
    if (doc != NULL) {
        cyaml_free(cc, rd->kind->schema, doc, 0);
    }
}

/* ------------------------------------------------------------------------
 * Paths
 * ---------------------------------------------------------------------- */

/* value (named by key in rd->file) resolved against rd->file's folder into
 * out; it must be a readable regular file. An empty value is allowed only
 * when optional (out is then empty). */
static int resolve_path(const reader_t *rd, const char *key, const char *value, int optional,
                        char out[RT_PATH_MAX]) {
    const char *slash = strrchr(rd->file, '/');
    const int dir_len = (value[0] == '/' || slash == NULL) ? 0 : (int)(slash - rd->file + 1);
    struct stat st;
    out[0] = '\0';
    if (value[0] == '\0') {
        return optional ? 0 : fail(rd, key, "value '': expected a file name (relative to this file's folder)");
    }
    if (snprintf(out, RT_PATH_MAX, "%.*s%s", dir_len, rd->file, value) >= RT_PATH_MAX) {
        return fail(rd, key, "value '%s': expected a path of less than %d characters once resolved", value,
                    RT_PATH_MAX);
    }
    if (stat(out, &st) != 0 || access(out, R_OK) != 0) {
        return fail(rd, key, "value '%s' (%s: %s): expected a readable file%s", value, out, strerror(errno),
                    optional ? " or '' for none" : "");
    }
    if (!S_ISREG(st.st_mode)) {
        return fail(rd, key, "value '%s' (%s: not a regular file): expected a readable file%s", value, out,
                    optional ? " or '' for none" : "");
    }
    return 0;
}

/* ------------------------------------------------------------------------
 * configs/runtime.yaml
 * ---------------------------------------------------------------------- */

/* The files runtime.yaml names that are read here. */
typedef struct {
    char sim_plant[RT_PATH_MAX];
    char controller_plant[RT_PATH_MAX];
    char controller_config[RT_PATH_MAX];
} named_files_t;

static const char *choice_name(const cyaml_strval_t *strings, size_t n, int value) {
    for (size_t i = 0; i < n; ++i) {
        if (strings[i].val == value) {
            return strings[i].str;
        }
    }
    return "?";
}

static int io_from_doc(const reader_t *rd, const io_doc_t *io, rt_config_t *cfg) {
    const char *v = io->default_io;
    const int ok = strcmp(v, "sim") == 0 || (strncmp(v, "slcan:", 6) == 0 && v[6] != '\0') ||
                   (strncmp(v, "socketcan:", 10) == 0 && v[10] != '\0');
    if (!ok) {
        return fail(rd, "io.default", "value '%s': expected sim, slcan:DEVICE or socketcan:IFACE", v);
    }
    if (strlen(v) >= sizeof cfg->io) {
        return fail(rd, "io.default", "value '%s': expected less than %zu characters", v, sizeof cfg->io);
    }
    snprintf(cfg->io, sizeof cfg->io, "%s", v);
    return resolve_path(rd, "io.dbc", io->dbc, 0, cfg->dbc_path);
}

static int program_from_doc(const reader_t *rd, const runtime_doc_t *doc, rt_config_t *cfg) {
    if (doc->program_count > RT_PROGRAM_MAX) {
        return fail(rd, "program", "%u steps: expected at most %d", doc->program_count, RT_PROGRAM_MAX);
    }
    for (unsigned i = 0; i < doc->program_count; ++i) {
        const step_doc_t *s = &doc->program[i];
        rt_program_step_t *out = &cfg->program[i];
        const int actions = (s->request != NULL) + (s->wait_state != NULL) + (s->wait != NULL);
        char key[KEY_MAX], target_key[KEY_MAX], wait_key[KEY_MAX];
        quantity_rule_t rule;
        double v[VALUES_MAX];
        snprintf(key, sizeof key, "program[%u]", i);
        snprintf(target_key, sizeof target_key, "program[%u].target", i);
        snprintf(wait_key, sizeof wait_key, "program[%u].wait", i);
        if (actions != 1) {
            return fail(rd, key, "%s: expected exactly one of request, wait_state, wait",
                        actions == 0 ? "a step without an action" : "a step with more than one action");
        }
        out->target_m = NAN;
        if (s->request != NULL) {
            const char *name = choice_name(request_strings, CYAML_ARRAY_LEN(request_strings), *s->request);
            out->kind = RT_STEP_REQUEST;
            out->request = *s->request;
            if (*s->request == SVSDP_REQUEST_MOVE && s->target == NULL) {
                return fail(rd, target_key, "missing for request 'move': expected target: {value, unit: 'm'}");
            }
            if (*s->request != SVSDP_REQUEST_MOVE && s->target != NULL) {
                return fail(rd, target_key, "given with request '%s': expected a target only with request 'move'", name);
            }
        } else if (s->target != NULL) {
            return fail(rd, target_key, "given without a request: expected a target only with request 'move'");
        }
        if (s->target != NULL) {
            if (!rule_for(rd->kind, target_key, &rule) || check_quantity(rd, target_key, s->target, &rule, v) != 0) {
                return -1;
            }
            out->target_m = v[0];
        }
        if (s->wait_state != NULL) {
            out->kind = RT_STEP_WAIT_STATE;
            out->state = *s->wait_state;
        }
        if (s->wait != NULL) {
            if (!rule_for(rd->kind, wait_key, &rule) || check_quantity(rd, wait_key, s->wait, &rule, v) != 0) {
                return -1;
            }
            out->kind = RT_STEP_WAIT;
            out->seconds = v[0];
        }
    }
    cfg->program_length = (int)doc->program_count;
    return 0;
}

static int runtime_from_doc(const reader_t *rd, const runtime_doc_t *doc, rt_config_t *cfg, named_files_t *files) {
    if (quantities_from_doc(rd, doc, runtime_quantities, CYAML_ARRAY_LEN(runtime_quantities), cfg) != 0) {
        return -1;
    }
    cfg->overrun_policy = (rt_overrun_policy_t)doc->cycle->overrun_policy;
    cfg->lock_memory = doc->realtime->lock_memory;
    cfg->realtime_required = doc->realtime->required;
    cfg->dds_enabled = doc->dds->enabled;
    cfg->dds_scope = (rt_dds_scope_t)doc->dds->scope;
    cfg->program_autostart = doc->program_autostart;
    if (io_from_doc(rd, doc->io, cfg) != 0 ||
        resolve_path(rd, "sim.plant", doc->sim->plant, 0, files->sim_plant) != 0 ||
        resolve_path(rd, "controller.plant", doc->controller->plant, 0, files->controller_plant) != 0 ||
        resolve_path(rd, "controller.config", doc->controller->config, 0, files->controller_config) != 0 ||
        resolve_path(rd, "dds.config", doc->dds->config, 1, cfg->dds_config_path) != 0) {
        return -1;
    }
    if (cfg->dds_scope == RT_DDS_LOOPBACK && cfg->dds_config_path[0] != '\0') {
        return fail(rd, "dds.config", "value '%s' with dds.scope loopback: expected '' (loopback uses the "
                    "runtime's built-in configuration; a file is for dds.scope network)", doc->dds->config);
    }
    if (cfg->dds_scope == RT_DDS_NETWORK && cfg->dds_config_path[0] == '\0') {
        return fail(rd, "dds.config", "value '' with dds.scope network: expected the Cyclone DDS XML that says "
                    "which interfaces and peers (going beyond loopback is never a default)");
    }
    return program_from_doc(rd, doc, cfg);
}

static int load_runtime(const reader_t *rd, rt_config_t *cfg, named_files_t *files) {
    cyaml_config_t cc;
    cyaml_capture_t capture;
    void *doc;
    int rc = load_doc(rd, &cc, &capture, &doc);
    if (rc == 0) {
        rc = runtime_from_doc(rd, doc, cfg, files);
    }
    free_doc(rd, &cc, doc);
    return rc;
}

/* ------------------------------------------------------------------------
 * Plant and controller YAMLs
 * ---------------------------------------------------------------------- */

/* Every row of the plant's parameter table, then the plant's own checks. */
static int load_plant(const reader_t *rd, svsdp_plant_params_t *params, svsdp_plant_model_t *model) {
    cyaml_config_t cc;
    cyaml_capture_t capture;
    void *doc;
    int rc = load_doc(rd, &cc, &capture, &doc);
    for (size_t i = 0; rc == 0 && i < svsdp_plant_param_count(); ++i) {
        const svsdp_plant_param_info_t *row = svsdp_plant_param_info(i);
        const quantity_t *q = lookup(rd->kind->schema, doc, row->name);
        const quantity_rule_t rule = rule_from_row(row);
        double v[VALUES_MAX];
        if (q == NULL || row->count > VALUES_MAX) {
            rc = fail(rd, row->name, "internal error: the plant schema of rt_config.c has no such key");
        } else if ((rc = check_quantity(rd, row->name, q, &rule, v)) == 0) {
            store(&rule, params, v);
        }
    }
    if (rc == 0) {
        params->load_hold_concept = ((const plant_doc_t *)doc)->load_hold->concept;
    }
    free_doc(rd, &cc, doc);
    if (rc == 0) {
        char msg[256];
        if (svsdp_plant_create(model, params, msg, sizeof msg) != SVSDP_PLANT_OK) {
            return fail(rd, NULL, "%s", msg);
        }
    }
    return rc;
}

/* The stop categories of fault_reaction as the two masks of the targets. */
static int reaction_masks(const reader_t *rd, controller_values_t *values) {
    values->targets.stop1_faults = values->targets.stop2_faults = 0u;
    for (int bit = 0; bit < SVSDP_FAULT_COUNT; ++bit) {
        const int category = (int)values->reaction[bit];
        const unsigned mask = 1u << bit;
        if (category != SVSDP_STOP_0 && (mask & (unsigned)SVSDP_FAULTS_STOP0_ONLY) != 0u) {
            char key[KEY_MAX];
            const char *name = svsdp_fault_name(bit);
            size_t n = (size_t)snprintf(key, sizeof key, "fault_reaction.");
            for (size_t i = 0; name[i] != '\0' && n + 1 < sizeof key; ++i) {
                key[n++] = (char)(name[i] >= 'A' && name[i] <= 'Z' ? name[i] - 'A' + 'a' : name[i]);
            }
            key[n] = '\0';
            return fail(rd, key, "value %d: expected 0 (STOP 0): without a valid measurement or drive there is "
                        "nothing to decelerate with", category);
        }
        values->targets.stop1_faults |= category == SVSDP_STOP_1 ? mask : 0u;
        values->targets.stop2_faults |= category == SVSDP_STOP_2 ? mask : 0u;
    }
    return 0;
}

static int load_controller(const reader_t *rd, controller_values_t *values) {
    cyaml_config_t cc;
    cyaml_capture_t capture;
    void *doc;
    int rc = load_doc(rd, &cc, &capture, &doc);
    if (rc == 0) {
        rc = quantities_from_doc(rd, doc, controller_quantities, CYAML_ARRAY_LEN(controller_quantities), values);
    }
    free_doc(rd, &cc, doc);
    return rc == 0 ? reaction_masks(rd, values) : rc;
}

/* The design model from the nominal plant, as harness/svsdp/control/controller.py
 * MODEL, with the controller's estimates applied (ESTIMATES). */
static void fill_model(svsdp_design_model_t *m, const svsdp_plant_params_t *p, const controller_values_t *c) {
    m->piston_diameter_m = (svsdp_real)p->piston_diameter_m;
    m->rod_diameter_m = (svsdp_real)p->rod_diameter_m;
    m->stroke_m = (svsdp_real)p->stroke_m;
    m->dead_volume_a_m3 = (svsdp_real)p->dead_volume_a_m3;
    m->dead_volume_b_m3 = (svsdp_real)p->dead_volume_b_m3;
    m->moving_mass_kg = (svsdp_real)(p->moving_mass_kg * c->mass_scale);
    m->viscous_friction_Nspm = (svsdp_real)(p->viscous_friction_Nspm * c->friction_scale);
    m->coulomb_friction_N = (svsdp_real)(p->coulomb_friction_N * c->friction_scale);
    m->bulk_modulus_oil_Pa = (svsdp_real)p->bulk_modulus_oil_Pa;
    m->air_fraction = (svsdp_real)p->air_fraction;
    m->polytropic_index = (svsdp_real)p->polytropic_index;
    m->atmospheric_pressure_Pa = (svsdp_real)p->atmospheric_pressure_Pa;
    m->tank_pressure_Pa = (svsdp_real)p->tank_pressure_Pa;
    m->p1_displacement_m3prad = (svsdp_real)p->p1_displacement_m3prad;
    m->p2_displacement_m3prad = (svsdp_real)p->p2_displacement_m3prad;
    m->p3_displacement_m3prad = (svsdp_real)p->p3_displacement_m3prad;
    m->p1_leakage_m3psPa = (svsdp_real)p->p1_leakage_m3psPa;
    m->p2_leakage_m3psPa = (svsdp_real)p->p2_leakage_m3psPa;
    m->valve_flow_coefficient = (svsdp_real)p->valve_flow_coefficient;
    for (int i = 0; i < SVSDP_VALVE_TABLE_POINTS; ++i) {
        m->valve_opening_at_command[i] = (svsdp_real)p->valve_opening_at_command[i];
    }
    m->valve_natural_frequency_radps = (svsdp_real)p->valve_natural_frequency_radps;
    m->valve_damping = (svsdp_real)p->valve_damping;
    m->drive_natural_frequency_radps = (svsdp_real)p->drive_natural_frequency_radps;
    m->drive_damping = (svsdp_real)p->drive_damping;
    m->drive_speed_limit_radps = (svsdp_real)p->drive_speed_limit_radps;
    m->load_hold_concept = p->load_hold_concept; /* SVSDP_PLANT_HOLD_* and SVSDP_HOLD_* share values */
    m->hold_valve_time_constant_s = (svsdp_real)p->hold_valve_time_constant_s;
}

/* ------------------------------------------------------------------------
 * Checks across files
 * ---------------------------------------------------------------------- */

static int check_across(const reader_t *rt, const reader_t *controller, const rt_config_t *cfg,
                        const svsdp_plant_model_t *sim_plant, double nominal_relief_Pa, const char *sim_plant_file,
                        const char *controller_plant_file, const char *controller_file) {
    const svsdp_plant_params_t *p = &sim_plant->p;
    const double p_floor = p->min_absolute_pressure_Pa - p->atmospheric_pressure_Pa;
    const double target_min = (double)cfg->targets.end_margin_m;
    const double target_max = (double)(cfg->model.stroke_m - cfg->targets.end_margin_m);
    const double pressures[2] = {cfg->sim_pA0_Pa, cfg->sim_pB0_Pa};
    svsdp_plant_state_t state;

    if (!(cfg->sim_x0_m >= 0.0 && cfg->sim_x0_m <= p->stroke_m)) {
        return fail(rt, "sim.initial.position", "value %s: expected [0, %.10g] m (cylinder.stroke of %s)",
                    value_text(cfg->sim_x0_m, "m").s, p->stroke_m, sim_plant_file);
    }
    for (int i = 0; i < 2; ++i) {
        if (!(pressures[i] >= p_floor)) {
            return fail(rt, i == 0 ? "sim.initial.pressure_a" : "sim.initial.pressure_b",
                        "value %s: expected at least %.10g Pa (fluid.min_absolute_pressure less "
                        "fluid.atmospheric_pressure of %s)",
                        value_text(pressures[i], "Pa").s, p_floor, sim_plant_file);
        }
    }
    if (svsdp_plant_reset(sim_plant, &state, cfg->sim_x0_m, cfg->sim_pA0_Pa, cfg->sim_pB0_Pa) != SVSDP_PLANT_OK) {
        return fail(rt, "sim.initial", "the plant of %s refused the initial state: expected x in [0, stroke], "
                    "pressures above the vapour floor", sim_plant_file);
    }
    const double relief = fmin(p->relief_setting_Pa, nominal_relief_Pa);
    if (!((double)cfg->targets.pressure_limit_Pa < relief)) {
        return fail(controller, "limits.pressure_limit", "value %s: expected below %.10g Pa (relief_valves.setting "
                    "of %s and %s: the motion must yield before a relief valve opens)",
                    value_text((double)cfg->targets.pressure_limit_Pa, "Pa").s, relief, sim_plant_file,
                    controller_plant_file);
    }
    if (!(cfg->targets.pressure_limit_Pa < cfg->targets.pressure_max_Pa)) {
        return fail(controller, "limits.pressure_limit", "value %s: expected below supervisor.pressure_max "
                    "%.10g Pa (the limit acts before the plausibility check faults)",
                    value_text((double)cfg->targets.pressure_limit_Pa, "Pa").s, (double)cfg->targets.pressure_max_Pa);
    }
    for (int i = 0; i < cfg->program_length; ++i) {
        const rt_program_step_t *s = &cfg->program[i];
        if (s->kind == RT_STEP_REQUEST && s->request == SVSDP_REQUEST_MOVE &&
            !(s->target_m >= target_min && s->target_m <= target_max)) {
            char key[KEY_MAX];
            snprintf(key, sizeof key, "program[%d].target", i);
            return fail(rt, key, "value %s: expected [%.10g, %.10g] m (cylinder.stroke of %s less "
                        "trajectory.end_margin of %s at both ends)",
                        value_text(s->target_m, "m").s, target_min, target_max, controller_plant_file,
                        controller_file);
        }
    }
    return 0;
}

/* ------------------------------------------------------------------------
 * rt_config_load
 * ---------------------------------------------------------------------- */

static int load_all(const char *path, rt_config_t *cfg, char *err, size_t err_size) {
    const reader_t rt = {&runtime_kind, path, err, err_size};
    named_files_t files;
    svsdp_plant_model_t sim_plant, nominal;
    controller_values_t values;
    svsdp_controller_params_t scratch;
    int code;

    if (strlen(path) >= sizeof cfg->source_path) {
        return fail(&rt, NULL, "path longer than %zu characters", sizeof cfg->source_path - 1);
    }
    snprintf(cfg->source_path, sizeof cfg->source_path, "%s", path);
    if (load_runtime(&rt, cfg, &files) != 0) {
        return -1;
    }
    const reader_t sim = {&plant_kind, files.sim_plant, err, err_size};
    const reader_t plant = {&plant_kind, files.controller_plant, err, err_size};
    const reader_t controller = {&controller_kind, files.controller_config, err, err_size};
    if (load_plant(&sim, &cfg->plant, &sim_plant) != 0) {
        return -1;
    }
    if (strcmp(files.controller_plant, files.sim_plant) == 0) {
        nominal = sim_plant;
    } else if (load_plant(&plant, &nominal.p, &nominal) != 0) {
        return -1;
    }
    memset(&values, 0, sizeof values);
    if (load_controller(&controller, &values) != 0) {
        return -1;
    }
    fill_model(&cfg->model, &nominal.p, &values);
    cfg->targets = values.targets;
    code = svsdp_design(&cfg->model, &cfg->targets, &scratch, NULL);
    if (code != SVSDP_OK) {
        return fail(&controller, NULL, "design refused the parameters (code %d) with the model of %s: expected "
                    "targets svsdp_design accepts (lib/include/svsdp/design.h)", code, files.controller_plant);
    }
    snprintf(cfg->sim_plant_path, sizeof cfg->sim_plant_path, "%s", files.sim_plant);
    return check_across(&rt, &controller, cfg, &sim_plant, nominal.p.relief_setting_Pa, files.sim_plant,
                        files.controller_plant, files.controller_config);
}

int rt_config_load(const char *path, rt_config_t *cfg, char *err, size_t err_size) {
    char none[1];
    if (err == NULL || err_size == 0) {
        err = none;
        err_size = sizeof none;
    }
    err[0] = '\0';
    if (cfg == NULL) {
        snprintf(err, err_size, "rt_config_load: cfg is NULL");
        return -1;
    }
    if (path == NULL) {
        const char *env = getenv("SVSDP_CONFIG");
        path = env != NULL && env[0] != '\0' ? env : DEFAULT_CONFIG;
    }
    memset(cfg, 0, sizeof *cfg);
    if (load_all(path, cfg, err, err_size) != 0) {
        memset(cfg, 0, sizeof *cfg);
        return -1;
    }
    return 0;
}
