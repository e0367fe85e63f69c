/*
 * rt_config.c - rt_config_load: configs/runtime.yaml and the documents it
 * names, read with the project's one document reader (hosted/): the plant
 * YAMLs (with their include: fragments), the controller YAML, the scenario
 * whose program is the built-in one. runtime.yaml's own quantities are
 * written once, in the RUNTIME_* lists below, from which both its libcyaml
 * schema and its checks follow.
 *
 * Checks across files: the initial state (the program's scenario) against
 * the simulated plant, the design (svsdp_design_from_config), the pressure
 * limit against both plants' relief valves, the program's targets against
 * the stroke.
 */
#include "rt_config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cyaml/cyaml.h>

#include "svsdp/supervisor.h"
#include "svsdp_hosted/config_reader.h"
#include "svsdp_hosted/design_model.h"

#define DEFAULT_CONFIG "configs/runtime.yaml"

/* The bitrates of the SLCAN "Sn" command. */
static const double slcan_bitrates[] = {10e3, 20e3, 50e3, 100e3, 125e3, 250e3, 500e3, 800e3, 1e6};

/* runtime.yaml's quantities, per section: X(section, key, unit, min, max,
 * flags, store, field of rt_config_t, one_of, one_of_count). */
#define RUNTIME_CYCLE(X)                                                                                          \
    X(cycle, period, "s", RT_PERIOD_MIN_S, RT_PERIOD_MAX_S, 0, SVSDP_STORE_DOUBLE, period_s, NULL, 0)             \
    X(cycle, overrun_fault_count, "1", 1, 1e6, SVSDP_KEY_INTEGER, SVSDP_STORE_INT, overrun_fault_count, NULL, 0)  \
    X(cycle, duration, "s", 0.0, 1e9, 0, SVSDP_STORE_DOUBLE, duration_s, NULL, 0)                                 \
    X(cycle, stop_time, "s", 0.0, 60.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_DOUBLE, stop_time_s, NULL, 0)             \
    X(cycle, progress_period, "s", 0.0, 3600.0, 0, SVSDP_STORE_DOUBLE, progress_period_s, NULL, 0)
#define RUNTIME_REALTIME(X)                                                                                       \
    X(realtime, sched_priority, "1", 0, 99, SVSDP_KEY_INTEGER, SVSDP_STORE_INT, sched_priority, NULL, 0)          \
    X(realtime, cpu, "1", -1, 1023, SVSDP_KEY_INTEGER, SVSDP_STORE_INT, cpu, NULL, 0)
#define RUNTIME_IO(X)                                                                                             \
    X(io, input_timeout_periods, "1", 1, RT_INPUT_TIMEOUT_PERIODS_MAX, SVSDP_KEY_INTEGER, SVSDP_STORE_INT,         \
      input_timeout_periods, NULL, 0)                                                                             \
    X(io, enable_wait, "s", 0.0, 60.0, 0, SVSDP_STORE_DOUBLE, enable_wait_s, NULL, 0)                             \
    X(io, can_bitrate, "bit/s", 10e3, 1e6, SVSDP_KEY_INTEGER | SVSDP_KEY_ONE_OF, SVSDP_STORE_INT, can_bitrate_bps, \
      slcan_bitrates, sizeof slcan_bitrates / sizeof slcan_bitrates[0])
#define RUNTIME_SIM(X) X(sim, load_force, "N", -1e7, 1e7, 0, SVSDP_STORE_DOUBLE, sim_load_force_N, NULL, 0)
#define RUNTIME_DDS(X)                                                                                            \
    X(dds, domain_id, "1", 0, 230, SVSDP_KEY_INTEGER, SVSDP_STORE_INT, dds_domain_id, NULL, 0)                    \
    X(dds, telemetry_decimation, "1", 1, 1e6, SVSDP_KEY_INTEGER, SVSDP_STORE_INT, telemetry_decimation, NULL, 0)  \
    X(dds, command_rate_limit, "1/s", 0.0, 1e6, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_DOUBLE, command_rate_limit_hz,    \
      NULL, 0)

#define ROW(section, key, unit, lo, hi, flags, store, field, one_of, n) \
    {#section "." #key, unit, lo, hi, flags, store, offsetof(rt_config_t, field), 1, one_of, n},
static const svsdp_config_key_t runtime_quantities[] = {
    RUNTIME_CYCLE(ROW) RUNTIME_REALTIME(ROW) RUNTIME_IO(ROW) RUNTIME_SIM(ROW) RUNTIME_DDS(ROW)};
#define MEMBER(section, key, ...) svsdp_cfg_quantity_t *key;
#define FIELD(section, key, ...) SVSDP_CFG_NUMBER(CYAML_FLAG_DEFAULT, section##_doc_t, key),

/* Each section: its quantities, then its words (choices, booleans, files). */
typedef struct {
    RUNTIME_CYCLE(MEMBER)
    int overrun_policy;
} cycle_doc_t;
static const cyaml_strval_t overrun_policy_strings[] = {{"skip", RT_OVERRUN_SKIP}, {"fault", RT_OVERRUN_FAULT}};
static const cyaml_schema_field_t cycle_fields[] = {
    RUNTIME_CYCLE(FIELD) SVSDP_CFG_CHOICE(CYAML_FLAG_DEFAULT, cycle_doc_t, overrun_policy, overrun_policy_strings),
    CYAML_FIELD_END};

typedef struct {
    RUNTIME_REALTIME(MEMBER)
    int lock_memory, required;
} realtime_doc_t;
static const cyaml_schema_field_t realtime_fields[] = {
    RUNTIME_REALTIME(FIELD) SVSDP_CFG_BOOLEAN(CYAML_FLAG_DEFAULT, realtime_doc_t, lock_memory),
    SVSDP_CFG_BOOLEAN(CYAML_FLAG_DEFAULT, realtime_doc_t, required), CYAML_FIELD_END};

typedef struct {
    RUNTIME_IO(MEMBER)
    char *default_io; /* key "default" (a C keyword) */
    char *dbc;
} io_doc_t;
static const cyaml_schema_field_t io_fields[] = {
    RUNTIME_IO(FIELD) CYAML_FIELD_STRING_PTR("default", CYAML_FLAG_DEFAULT, io_doc_t, default_io, 0, CYAML_UNLIMITED),
    SVSDP_CFG_TEXT(CYAML_FLAG_DEFAULT, io_doc_t, dbc), CYAML_FIELD_END};

typedef struct {
    RUNTIME_SIM(MEMBER)
    char *plant;
} sim_doc_t;
static const cyaml_schema_field_t sim_fields[] = {
    RUNTIME_SIM(FIELD) SVSDP_CFG_TEXT(CYAML_FLAG_DEFAULT, sim_doc_t, plant), CYAML_FIELD_END};

typedef struct {
    char *plant, *config;
} controller_doc_t;
static const cyaml_schema_field_t controller_fields[] = {
    SVSDP_CFG_TEXT(CYAML_FLAG_DEFAULT, controller_doc_t, plant),
    SVSDP_CFG_TEXT(CYAML_FLAG_DEFAULT, controller_doc_t, config), CYAML_FIELD_END};

typedef struct {
    RUNTIME_DDS(MEMBER)
    int enabled, scope;
    char *config;
} dds_doc_t;
static const cyaml_strval_t dds_scope_strings[] = {{"loopback", RT_DDS_LOOPBACK}, {"network", RT_DDS_NETWORK}};
static const cyaml_schema_field_t dds_fields[] = {
    RUNTIME_DDS(FIELD) SVSDP_CFG_BOOLEAN(CYAML_FLAG_DEFAULT, dds_doc_t, enabled),
    SVSDP_CFG_CHOICE(CYAML_FLAG_DEFAULT, dds_doc_t, scope, dds_scope_strings),
    SVSDP_CFG_TEXT(CYAML_FLAG_DEFAULT, dds_doc_t, config), CYAML_FIELD_END};

typedef struct {
    cycle_doc_t *cycle;
    realtime_doc_t *realtime;
    io_doc_t *io;
    sim_doc_t *sim;
    controller_doc_t *controller;
    dds_doc_t *dds;
    int program_autostart;
    char *program;
} runtime_doc_t;

static const cyaml_schema_field_t runtime_fields[] = {
    SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, runtime_doc_t, cycle, cycle_fields),
    SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, runtime_doc_t, realtime, realtime_fields),
    SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, runtime_doc_t, io, io_fields),
    SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, runtime_doc_t, sim, sim_fields),
    SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, runtime_doc_t, controller, controller_fields),
    SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, runtime_doc_t, dds, dds_fields),
    SVSDP_CFG_BOOLEAN(CYAML_FLAG_DEFAULT, runtime_doc_t, program_autostart),
    SVSDP_CFG_TEXT(CYAML_FLAG_DEFAULT, runtime_doc_t, program),
    CYAML_FIELD_END};

static const cyaml_schema_value_t runtime_schema = {
    CYAML_VALUE_MAPPING(CYAML_FLAG_POINTER, runtime_doc_t, runtime_fields)};

static const svsdp_cfg_doc_kind_t runtime_kind = {&runtime_schema, runtime_quantities,
                                                  sizeof runtime_quantities / sizeof runtime_quantities[0], 0};

/* The files runtime.yaml names that are read here. */
typedef struct {
    char sim_plant[SVSDP_CONFIG_PATH_MAX];
    char controller_plant[SVSDP_CONFIG_PATH_MAX];
    char controller_config[SVSDP_CONFIG_PATH_MAX];
} named_files_t;

static int io_from_doc(const svsdp_cfg_reader_t *rd, const io_doc_t *io, rt_config_t *cfg) {
    const char *v = io->default_io;
    const int ok = strcmp(v, "sim") == 0 || (strncmp(v, "slcan:", 6) == 0 && v[6] != '\0') ||
                   (strncmp(v, "socketcan:", 10) == 0 && v[10] != '\0');
    if (!ok) {
        return svsdp_cfg_fail(rd, "io.default", "value '%s': expected sim, slcan:DEVICE or socketcan:IFACE", v);
    }
    if (strlen(v) >= sizeof cfg->io) {
        return svsdp_cfg_fail(rd, "io.default", "value '%s': expected less than %zu characters", v, sizeof cfg->io);
    }
    snprintf(cfg->io, sizeof cfg->io, "%s", v);
    return svsdp_cfg_resolve_path(rd, "io.dbc", io->dbc, 0, cfg->dbc_path);
}

static int runtime_from_doc(const svsdp_cfg_reader_t *rd, const runtime_doc_t *doc, rt_config_t *cfg,
                            named_files_t *files) {
    if (svsdp_cfg_quantities(rd, doc, cfg) != 0) {
        return -1;
    }
    cfg->overrun_policy = (rt_overrun_policy_t)doc->cycle->overrun_policy;
    cfg->lock_memory = doc->realtime->lock_memory;
    cfg->realtime_required = doc->realtime->required;
    cfg->dds_enabled = doc->dds->enabled;
    cfg->dds_scope = (rt_dds_scope_t)doc->dds->scope;
    cfg->program_autostart = doc->program_autostart;
    if (io_from_doc(rd, doc->io, cfg) != 0 ||
        svsdp_cfg_resolve_path(rd, "sim.plant", doc->sim->plant, 0, files->sim_plant) != 0 ||
        svsdp_cfg_resolve_path(rd, "controller.plant", doc->controller->plant, 0, files->controller_plant) != 0 ||
        svsdp_cfg_resolve_path(rd, "controller.config", doc->controller->config, 0, files->controller_config) != 0 ||
        svsdp_cfg_resolve_path(rd, "dds.config", doc->dds->config, 1, cfg->dds_config_path) != 0 ||
        svsdp_cfg_resolve_path(rd, "program", doc->program, 0, cfg->program_path) != 0) {
        return -1;
    }
    if (cfg->dds_scope == RT_DDS_LOOPBACK && cfg->dds_config_path[0] != '\0') {
        return svsdp_cfg_fail(rd, "dds.config", "value '%s' with dds.scope loopback: expected '' (loopback uses the "
                              "runtime's built-in configuration; a file is for dds.scope network)", doc->dds->config);
    }
    if (cfg->dds_scope == RT_DDS_NETWORK && cfg->dds_config_path[0] == '\0') {
        return svsdp_cfg_fail(rd, "dds.config", "value '' with dds.scope network: expected the Cyclone DDS XML that "
                              "says which interfaces and peers (going beyond loopback is never a default)");
    }
    return 0;
}

static int load_runtime(const svsdp_cfg_reader_t *rd, rt_config_t *cfg, named_files_t *files) {
    cyaml_config_t cc;
    void *doc = NULL;
    int rc = svsdp_cfg_load_doc(rd, &cc, CYAML_CFG_DEFAULT, &doc);
    if (rc == 0) {
        rc = runtime_from_doc(rd, doc, cfg, files);
    }
    svsdp_cfg_free_doc(rd, &cc, doc);
    return rc;
}

/* Checks across files; messages name the file and key to change. */
static int check_across(const rt_config_t *cfg, const svsdp_plant_params_t *nominal, const named_files_t *files,
                        svsdp_config_error_t *err) {
    const svsdp_cfg_doc_kind_t none = {NULL, NULL, 0, 0};
    const svsdp_cfg_reader_t program = {&none, cfg->program_path, err};
    const svsdp_cfg_reader_t controller = {&none, files->controller_config, err};
    const svsdp_plant_params_t *p = &cfg->plant;
    const double p_floor = p->min_absolute_pressure_Pa - p->atmospheric_pressure_Pa;
    const double target_min = (double)cfg->targets.end_margin_m;
    const double target_max = (double)(cfg->model.stroke_m - cfg->targets.end_margin_m);
    const double pressures[2] = {cfg->sim_pA0_Pa, cfg->sim_pB0_Pa};
    if (!(cfg->sim_x0_m >= 0.0 && cfg->sim_x0_m <= p->stroke_m)) {
        return svsdp_cfg_fail(&program, "initial.position", "value %s: expected [0, %.10g] m (cylinder.stroke of %s)",
                              svsdp_cfg_value_text(cfg->sim_x0_m, "m").s, p->stroke_m, files->sim_plant);
    }
    for (int i = 0; i < 2; ++i) {
        if (!(pressures[i] >= p_floor)) {
            return svsdp_cfg_fail(&program, i == 0 ? "initial.pressure_a" : "initial.pressure_b",
                                  "value %s: expected at least %.10g Pa (fluid.min_absolute_pressure less "
                                  "fluid.atmospheric_pressure of %s)",
                                  svsdp_cfg_value_text(pressures[i], "Pa").s, p_floor, files->sim_plant);
        }
    }
    const double relief = fmin(p->relief_setting_Pa, nominal->relief_setting_Pa);
    if (!((double)cfg->targets.pressure_limit_Pa < relief)) {
        return svsdp_cfg_fail(&controller, "limits.pressure_limit", "value %s: expected below %.10g Pa "
                              "(relief_valves.setting of %s and %s: the motion must yield before a relief valve opens)",
                              svsdp_cfg_value_text((double)cfg->targets.pressure_limit_Pa, "Pa").s, relief,
                              files->sim_plant, files->controller_plant);
    }
    for (int i = 0; i < cfg->program.length; ++i) {
        const svsdp_program_step_t *s = &cfg->program.steps[i];
        if (s->kind == SVSDP_STEP_REQUEST && s->request == SVSDP_REQUEST_MOVE &&
            !(s->target_m >= target_min && s->target_m <= target_max)) {
            char key[SVSDP_CFG_KEY_MAX];
            snprintf(key, sizeof key, "sequence[%d].target", i);
            return svsdp_cfg_fail(&program, key, "value %s: expected [%.10g, %.10g] m (cylinder.stroke of %s less "
                                  "trajectory.end_margin of %s at both ends)",
                                  svsdp_cfg_value_text(s->target_m, "m").s, target_min, target_max,
                                  files->controller_plant, files->controller_config);
        }
    }
    return 0;
}

static int load_all(const char *path, rt_config_t *cfg, svsdp_config_error_t *err) {
    const svsdp_cfg_reader_t rt = {&runtime_kind, path, err};
    named_files_t files;
    svsdp_plant_params_t nominal;
    svsdp_controller_config_t controller;
    svsdp_controller_params_t scratch;

    if (strlen(path) >= sizeof cfg->source_path) {
        return svsdp_cfg_fail(&rt, NULL, "path longer than %zu characters", sizeof cfg->source_path - 1);
    }
    snprintf(cfg->source_path, sizeof cfg->source_path, "%s", path);
    if (load_runtime(&rt, cfg, &files) != 0 ||
        svsdp_config_load_plant(files.sim_plant, NULL, 0, &cfg->plant, err) != 0 ||
        svsdp_config_load_plant(files.controller_plant, NULL, 0, &nominal, err) != 0 ||
        svsdp_config_load_controller(files.controller_config, NULL, 0, &controller, err) != 0 ||
        svsdp_scenario_load(cfg->program_path, NULL, 0, &cfg->program, err) != 0) {
        return -1;
    }
    if (svsdp_design_from_config(&nominal, files.controller_plant, &controller, files.controller_config, &cfg->model,
                                 &scratch, NULL, err) != 0) {
        return -1;
    }
    cfg->targets = controller.targets;
    cfg->sim_x0_m = cfg->program.x0_m;
    cfg->sim_pA0_Pa = cfg->program.pA0_Pa;
    cfg->sim_pB0_Pa = cfg->program.pB0_Pa;
    snprintf(cfg->sim_plant_path, sizeof cfg->sim_plant_path, "%s", files.sim_plant);
    return check_across(cfg, &nominal, &files, err);
}

int rt_config_load(const char *path, rt_config_t *cfg, char *err, size_t err_size) {
    svsdp_config_error_t *e;
    char none[1];
    int rc;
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
    e = calloc(1, sizeof *e);
    if (e == NULL) {
        snprintf(err, err_size, "%s: out of memory", path);
        return -1;
    }
    memset(cfg, 0, sizeof *cfg);
    rc = load_all(path, cfg, e);
    if (rc != 0) {
        snprintf(err, err_size, "%s", e->text);
        memset(cfg, 0, sizeof *cfg);
    }
    free(e);
    return rc;
}
