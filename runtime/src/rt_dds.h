/*
 * rt_dds.h - the DDS bridge (Cyclone DDS C API). All DDS work runs in the
 * bridge's own thread; the cycle only pushes to and pops from lock-free
 * single-producer/single-consumer queues (rt_spsc.h) and never waits.
 * Topics and types: configs/svsdp.idl.
 */
#ifndef SVSDP_RT_DDS_H
#define SVSDP_RT_DDS_H

#include <stddef.h>
#include <stdint.h>

#include "rt_config.h"

/* Command kinds (the IDL's CommandKind; rt_dds.c checks they agree). */
enum {
    RT_COMMAND_ENABLE = 0,
    RT_COMMAND_DISABLE = 1,
    RT_COMMAND_START_TRAJECTORY = 2,
    RT_COMMAND_HOLD = 3,
    RT_COMMAND_RESUME = 4,
    RT_COMMAND_RESET_FAULT = 5,
    RT_COMMAND_MOVE_TO = 6,
    RT_COMMAND_STOP = 7,
    RT_COMMAND_QUICK_STOP = 8,
    RT_COMMAND_KINDS = 9
};

/* The stop commands, strongest first: a bit each in the stop word. They
 * never queue: the bridge sets their bit, the cycle takes all bits at once. */
enum { RT_STOP_DISABLE = 0, RT_STOP_QUICK_STOP = 1, RT_STOP_STOP = 2, RT_STOP_HOLD = 3, RT_STOPS = 4 };

/* A command as the cycle sees it (from svsdp/command). */
typedef struct {
    uint32_t id;
    int32_t kind;        /* RT_COMMAND_*; any other value is counted and rejected (UNKNOWN_COMMAND) */
    double target_m;     /* MOVE_TO only */
    uint32_t stops_before; /* stop commands the bridge had seen before this one (rt_dds_take_stops) */
} rt_command_t;

/* The stop commands that arrived since the last call. */
typedef struct {
    unsigned bits;               /* 1 << RT_STOP_*: which kinds */
    uint32_t id[RT_STOPS];       /* the newest command id of each */
    uint32_t count;              /* stop commands seen so far (compare rt_command_t.stops_before) */
} rt_stops_t;

/* A setpoint sample (from svsdp/setpoint). */
typedef struct {
    uint64_t seq;
    double x_m;
} rt_setpoint_t;

/* What the cycle publishes on svsdp/telemetry (field by field the IDL's). */
typedef struct {
    uint64_t cycle;
    double t_s, x_m, x_ref_m, xdot_ref_mps, pA_Pa, pB_Pa, pL_Pa, pH_Pa, pH_ref_Pa;
    double wm_radps, wm_ref_radps, valve_a_cmd, valve_b_cmd, ql_m3ps, qh_m3ps;
    int32_t state;
} rt_telemetry_t;

/* What the cycle publishes on svsdp/status (field by field the IDL's). */
typedef struct {
    uint64_t cycle;
    double t_s;
    int32_t state;
    char state_name[24];
    uint32_t faults;
    char fault_reasons[256];
    int rt_active, running;
    uint64_t overruns;
    double latency_p50_s, latency_p99_s, latency_p999_s, latency_max_s, exec_max_s;
    uint64_t rx_frames, tx_frames, unknown_id, wrong_dlc, out_of_range, malformed, overflow, input_timeouts;
    uint64_t commands_accepted, commands_rejected;
    uint32_t last_command_id;
    char last_rejection[128];
    char command_rejections[256];
    uint64_t setpoints_accepted, setpoints_rejected;
    char last_setpoint_rejection[128];
    char stale_inputs[32];
    uint32_t drive_status;
    uint64_t fault_cycle;
    double fault_time_s;
} rt_status_t;

typedef struct rt_dds rt_dds_t;

/* Create the participant (domain cfg->dds_domain_id; CYCLONEDDS_URI from
 * cfg->dds_config_path when set, else, with dds.scope loopback, the built-in
 * loopback configuration RT_DDS_LOOPBACK_XML), the topics, readers and
 * writers, and start the bridge thread. Outside the cycle (allocates). NULL
 * with a message in err on failure. */
rt_dds_t *rt_dds_start(const rt_config_t *cfg, char *err, size_t err_size);

/* In the cycle: lock-free, never block. pop: 1 when one was taken, else 0.
 * push: 0, or -1 when the queue was full (the sample is dropped; counted).
 * Commands: the stop kinds (DISABLE, QUICK_STOP, STOP, HOLD) never reach
 * the command queue: take_stops returns them (and clears them) at once,
 * whatever is queued. The other kinds are rate-limited per writer in the
 * bridge (cfg->command_rate_limit_hz, a burst of RATE_BURST) and queued in
 * order; those over the limit, and those that find the queue full, are
 * counted (rt_dds_stats_t) and never queued. */
void rt_dds_take_stops(rt_dds_t *dds, rt_stops_t *out);
int rt_dds_pop_command(rt_dds_t *dds, rt_command_t *out);
int rt_dds_pop_setpoint(rt_dds_t *dds, rt_setpoint_t *out);
int rt_dds_push_telemetry(rt_dds_t *dds, const rt_telemetry_t *t);
int rt_dds_push_status(rt_dds_t *dds, const rt_status_t *s);

/* Samples dropped because a queue was full, so far: telemetry and status
 * (the pushes). The bridge takes from DDS only what fits in the cycle-bound
 * queues and leaves the rest in the readers' histories: commands are never
 * dropped (keep all; a full history pushes back on the writers), setpoints
 * are superseded (keep last 8: the newest win) and not counted. */
uint64_t rt_dds_dropped(const rt_dds_t *dds);

/* Telemetry decimation: rt_dds_push_telemetry queues a sample only when
 * t->cycle % telemetry_decimation == 0 (<= 0 in the config counts as 1) and
 * returns 0 without doing anything for the others, so the cycle may push
 * every cycle or decimate itself with the same rule (idempotent). This
 * tells in advance, so that the cycle can skip filling the sample. */
int rt_dds_telemetry_due(const rt_dds_t *dds, uint64_t cycle);

/* Counters of the bridge; any thread, lock-free (each counter has one writer). */
typedef struct {
    uint64_t telemetry_dropped, status_dropped;      /* push found the queue full */
    uint64_t telemetry_written, status_written;      /* dds_write succeeded */
    uint64_t write_errors;                           /* dds_write failed */
    uint64_t commands_received, setpoints_received;  /* taken from DDS, queued for the cycle */
    uint64_t stops_received;                         /* stop commands (the stop word) */
    uint64_t commands_rate_limited;                  /* over a writer's rate: rejected RATE_LIMITED */
    uint64_t commands_queue_full;                    /* the command queue was full: rejected QUEUE_FULL */
    uint32_t last_rate_limited_id;                   /* the newest of those, for the status */
} rt_dds_stats_t;
void rt_dds_get_stats(const rt_dds_t *dds, rt_dds_stats_t *out);

/* Publish `final` (reliable, transient-local), wait until the writers have
 * delivered it or timeout_s passed, stop the thread, delete everything.
 * Call it once, after the producers (cycle, monitor) have stopped pushing.
 * The thread is stopped first (it writes what is still queued), so `final`
 * is the last status written and the one a late reader gets. NULL final:
 * nothing is published. Outside the cycle (blocks up to timeout_s). */
void rt_dds_stop(rt_dds_t *dds, const rt_status_t *final, double timeout_s);

#endif
