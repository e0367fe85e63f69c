/*
 * rt_runtime.h - the cyclic runtime: read inputs, step the controller,
 * write outputs, on absolute deadlines (CLOCK_MONOTONIC, TIMER_ABSTIME).
 * Everything the cycle touches is allocated before the first cycle.
 */
#ifndef SVSDP_RT_RUNTIME_H
#define SVSDP_RT_RUNTIME_H

#include <signal.h>
#include <stdatomic.h>
#include <stdint.h>

#include "rt_commands.h"
#include "rt_config.h"
#include "rt_dds.h"
#include "rt_io.h"
#include "svsdp_hosted/program.h"
#include "rt_stats.h"
#include "svsdp/controller.h"

/* What the cycle shows the monitor thread (a seqlock snapshot, written
 * every cycle): for the progress lines and the status topic. */
typedef struct {
    uint64_t cycles, overruns;
    double t_s, x_m, error_m, pA_Pa, pB_Pa;
    int state;
    unsigned faults;
    unsigned runtime_faults;            /* RT_FAULT_CAUSE_* behind SVSDP_FAULT_EXTERNAL */
    unsigned stale, drive_status;       /* this cycle's inputs */
    uint64_t fault_cycle;               /* cycle the latched faults began in, 0 none */
    int64_t fault_ns;                   /* its CLOCK_MONOTONIC time */
    rt_io_counters_t io;
    uint64_t input_timeouts;
    rt_tally_t commands, setpoints;
    uint32_t last_command_id;
    double max_abs_error_m, min_pA_Pa, min_pB_Pa;
} rt_snapshot_t;

/* Causes of SVSDP_FAULT_EXTERNAL the runtime reports (fault reason names). */
enum { RT_FAULT_CAUSE_OVERRUNS = 1 };

typedef struct {
    const rt_config_t *cfg;
    const rt_io_driver_t *driver;
    void *io;
    rt_dds_t *dds;                      /* NULL when DDS is off */
    svsdp_controller_params_t params;
    svsdp_controller_state_t ctrl;
    svsdp_controller_outputs_t out;
    rt_inputs_t in;
    svsdp_program_t program;
    rt_histogram_t latency, exec;

    int rt_active;                      /* SCHED_FIFO + mlockall + affinity as asked */
    int autostart;                      /* run the program from the first cycle (sim, or --autostart) */
    volatile sig_atomic_t *stop_signal; /* set by SIGINT/SIGTERM */

    /* bookkeeping of the cycle */
    uint64_t cycles, overruns, skipped_cycles;
    int consecutive_overruns;
    unsigned runtime_faults;            /* RT_FAULT_CAUSE_*, kept while the controller's fault is latched */
    unsigned last_stale;
    unsigned seen_fresh;                /* RT_STALE_* bits of inputs that have arrived at least once */
    uint64_t input_timeouts;            /* an input that had arrived went stale */
    uint64_t held_input_cycles;         /* cycles with an input held: no new frame, within its timeout */
    uint64_t fault_cycle;
    int64_t fault_ns;
    rt_pending_t pending;               /* commands waiting for their cycle */
    rt_tally_t commands, setpoints;
    uint64_t bridge_rate_limited;       /* the bridge's count already in `commands` */
    uint32_t last_command_id;
    int have_setpoint;
    rt_setpoint_t setpoint;             /* the newest checked setpoint, waiting for READY */
    double max_abs_error_m, min_pA_Pa, min_pB_Pa;
    int state_at_stop;                  /* controller state when the stop began */

    /* snapshot seqlock: odd while the cycle writes */
    atomic_uint snapshot_seq;
    rt_snapshot_t snapshot;
    atomic_int finished;                /* set when rt_run returns */
} rt_runtime_t;

/* Run cycles until the duration has passed or a stop signal arrived, then
 * the controlled stop: QUICK_STOP (STOP 1: the quick-stop deceleration,
 * then disabled), DISABLE (STOP 0) if it has not ended within
 * cycle.stop_time. Returns when the drive is disabled. */
void rt_run(rt_runtime_t *rt);

/* A consistent copy of the latest snapshot (any thread; retries while the
 * cycle writes). */
void rt_snapshot_read(rt_runtime_t *rt, rt_snapshot_t *out);

/* The status record from a snapshot and the timing histograms (not for the
 * cycle: reads the whole histogram). */
void rt_status_fill(const rt_runtime_t *rt, const rt_snapshot_t *snap, int running, rt_status_t *st);

/* Comma-separated names of the SVSDP_FAULT_* bits, then of the runtime's
 * causes (RT_FAULT_CAUSE_*: "OVERRUNS"). */
void rt_fault_names(unsigned faults, unsigned causes, char *buf, size_t size);

#endif
