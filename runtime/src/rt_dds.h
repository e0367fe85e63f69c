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

/* A command as the cycle sees it (from svsdp/command). */
typedef struct {
    uint32_t id;
    int kind;            /* svsdp_CommandKind of the IDL: 0 ENABLE ... 6 MOVE_TO; others are invalid */
    double target_m;     /* MOVE_TO only */
} rt_command_t;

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
} rt_status_t;

typedef struct rt_dds rt_dds_t;

/* Create the participant (domain cfg->dds_domain_id; CYCLONEDDS_URI from
 * cfg->dds_config_path when set), the topics, readers and writers, and start
 * the bridge thread. Outside the cycle (allocates). NULL with a message in
 * err on failure. */
rt_dds_t *rt_dds_start(const rt_config_t *cfg, char *err, size_t err_size);

/* In the cycle: lock-free, never block. pop: 1 when one was taken, else 0.
 * push: 0, or -1 when the queue was full (the sample is dropped; counted). */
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
