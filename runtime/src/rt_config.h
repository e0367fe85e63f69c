/*
 * rt_config.h - the runtime's configuration (configs/runtime.yaml and the
 * plant, controller and scenario YAMLs it names), loaded once at start-up
 * with the project's document reader (hosted/). Everything the cycle needs
 * is plain data here.
 */
#ifndef SVSDP_RT_CONFIG_H
#define SVSDP_RT_CONFIG_H

#include <stddef.h>

#include "svsdp/design.h"
#include "svsdp_hosted/config.h"
#include "svsdp_hosted/plant_params.h"
#include "svsdp_hosted/program.h"

#define RT_PATH_MAX SVSDP_CONFIG_PATH_MAX /* paths resolved by the document reader */

/* Ranges of the values other modules also check (one definition). */
#define RT_PERIOD_MIN_S 1e-4                 /* cycle.period */
#define RT_PERIOD_MAX_S 0.1
#define RT_INPUT_TIMEOUT_PERIODS_MAX 100000  /* io.input_timeout_periods */

typedef enum { RT_OVERRUN_SKIP = 0, RT_OVERRUN_FAULT = 1 } rt_overrun_policy_t;

/* dds.scope: where DDS may reach. */
typedef enum {
    RT_DDS_LOOPBACK = 0,  /* this host only (a built-in loopback configuration unless dds.config names one) */
    RT_DDS_NETWORK = 1    /* what the file dds.config says (required): any host on the domain may command */
} rt_dds_scope_t;

typedef struct {
    char source_path[RT_PATH_MAX];       /* the runtime YAML itself */

    /* cycle */
    double period_s;                     /* [RT_PERIOD_MIN_S, RT_PERIOD_MAX_S], default 1e-3 */
    rt_overrun_policy_t overrun_policy;
    int overrun_fault_count;             /* consecutive overruns that fault (policy fault) */
    double duration_s;                   /* 0 = until stopped */
    double stop_time_s;                  /* the controlled stop at exit (STOP 1) may take this long, then STOP 0 */
    double progress_period_s;            /* progress line period, 0 = none */

    /* real time */
    int sched_priority;                  /* SCHED_FIFO priority, 0 = do not ask */
    int lock_memory;                     /* mlockall */
    int cpu;                             /* CPU affinity, -1 = any */
    int realtime_required;               /* exit 2 when refused */

    /* I/O */
    char io[RT_PATH_MAX];                /* default driver: "sim", "slcan:DEV", "socketcan:IF" */
    int input_timeout_periods;           /* stale after this many periods without a frame */
    double enable_wait_s;                /* an ENABLE waits this long for fresh inputs, then is refused */
    int can_bitrate_bps;                 /* SLCAN bitrate */
    char dbc_path[RT_PATH_MAX];          /* resolved against the config's folder */
    char canopen_path[RT_PATH_MAX];      /* --canopen FILE for --io canopen:... ("": configs/canopen.yaml) */

    /* simulation (the sim driver) */
    svsdp_plant_params_t plant;          /* from the plant YAML */
    char sim_plant_path[RT_PATH_MAX];    /* which file, for messages */
    double sim_x0_m, sim_pA0_Pa, sim_pB0_Pa; /* the program's scenario's initial state */
    double sim_load_force_N;

    /* controller */
    svsdp_design_model_t model;          /* from the plant YAML */
    svsdp_design_targets_t targets;      /* from the controller YAML */

    /* DDS */
    int dds_enabled;
    rt_dds_scope_t dds_scope;
    int dds_domain_id;
    int telemetry_decimation;            /* publish every Nth cycle */
    double command_rate_limit_hz;        /* commands per second and writer; stops are never limited */
    char dds_config_path[RT_PATH_MAX];   /* Cyclone XML; "" with scope loopback: the built-in one */

    /* the built-in program: the sequence of a scenario file */
    char program_path[RT_PATH_MAX];
    svsdp_scenario_t program;
    int program_autostart;               /* with --io sim (or --autostart): run it from the first
                                            cycle; else its moves run on START_TRAJECTORY */
} rt_config_t;

/* Load path (NULL: $SVSDP_CONFIG, else configs/runtime.yaml relative to the
 * current directory) and the plant and controller YAMLs it names. 0 on
 * success; -1 with a message in err that names the file, the key, the value
 * and what was expected. */
int rt_config_load(const char *path, rt_config_t *cfg, char *err, size_t err_size);

#endif
