/* The scan loop (rt_runtime.h). */
#include "rt_runtime.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

static const char *const kCommandNames[] = {"ENABLE", "DISABLE", "START_TRAJECTORY", "HOLD",
                                            "RESUME", "RESET_FAULT", "MOVE_TO"};
static const char *const kFaultNames[] = {"SENSOR_INVALID", "POSITION_RANGE", "PRESSURE_RANGE",
                                          "SPEED_RANGE", "POSITION_RATE", "PRESSURE_RATE",
                                          "FOLLOWING_ERROR", "PRESSURIZE_TIMEOUT", "EXTERNAL",
                                          "CONTROL_INVALID"};
enum { COMMAND_KINDS = 7, REQUEST_MOVE = 3, REQUEST_DISABLE = 2 };

/* Causes of SVSDP_FAULT_EXTERNAL that the runtime adds to the fault names. */
enum { RUNTIME_FAULT_STALE = 1, RUNTIME_FAULT_OVERRUN = 2 };

/* An input that has never arrived is stale from the start; it becomes a
 * fault once it has arrived and then stopped, or when it has not arrived
 * within this time after start-up (a rig that is still booting). */
#define STARTUP_GRACE_S 1.0

static int64_t now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static struct timespec to_timespec(int64_t ns) {
    struct timespec ts = {(time_t)(ns / 1000000000), (long)(ns % 1000000000)};
    return ts;
}

void rt_fault_names(unsigned faults, char *buf, size_t size) {
    size_t used = 0;
    buf[0] = '\0';
    for (int i = 0; i < 10 && used < size; ++i) {
        if (faults & (1u << i)) {
            const int n = snprintf(buf + used, size - used, "%s%s", used ? "," : "", kFaultNames[i]);
            used += n > 0 ? (size_t)n : 0;
        }
    }
}

static int enabled_state(int st) {
    return st == SVSDP_STATE_PRESSURIZING || st == SVSDP_STATE_READY || st == SVSDP_STATE_TRACKING ||
           st == SVSDP_STATE_HOLD;
}

/* A DDS command as a controller request. START_TRAJECTORY starts the
 * program's moves instead (no request this cycle). Returns the request, or
 * -1 for a command that is rejected here (reason in why). */
static int command_request(rt_runtime_t *rt, const rt_command_t *cmd, double *target, const char **why) {
    *target = NAN;
    switch (cmd->kind) {
    case 0: return SVSDP_REQUEST_ENABLE;
    case 1: return SVSDP_REQUEST_DISABLE;
    case 2:
        if (rt->out.state != SVSDP_STATE_READY) {
            *why = "NOT_IN_THIS_STATE";
            return -1;
        }
        rt_program_start(&rt->program, rt_program_first_move(rt->cfg));
        return SVSDP_REQUEST_NONE;
    case 3: return SVSDP_REQUEST_HOLD;
    case 4: return SVSDP_REQUEST_RESUME;
    case 5: return SVSDP_REQUEST_RESET_FAULT;
    case 6:
        *target = cmd->target_m;
        return SVSDP_REQUEST_MOVE;
    default:
        *why = "UNKNOWN_COMMAND";
        return -1;
    }
}

static void reject(rt_runtime_t *rt, const rt_command_t *cmd, const char *why) {
    rt->commands_rejected++;
    const char *kind = (cmd->kind >= 0 && cmd->kind < COMMAND_KINDS) ? kCommandNames[cmd->kind] : "?";
    snprintf(rt->last_rejection, sizeof rt->last_rejection, "%u %s: %s", (unsigned)cmd->id, kind, why);
}

static void publish_snapshot(rt_runtime_t *rt, double t_s) {
    const unsigned seq = atomic_load_explicit(&rt->snapshot_seq, memory_order_relaxed);
    atomic_store_explicit(&rt->snapshot_seq, seq + 1u, memory_order_relaxed);
    atomic_thread_fence(memory_order_release);
    rt_snapshot_t *s = &rt->snapshot;
    s->cycles = rt->cycles;
    s->overruns = rt->overruns;
    s->t_s = t_s;
    s->x_m = rt->in.x_m;
    s->error_m = rt->out.x_ref_m - rt->in.x_m;
    s->pA_Pa = rt->in.pA_Pa;
    s->pB_Pa = rt->in.pB_Pa;
    s->state = rt->out.state;
    s->faults = rt->out.faults;
    rt->driver->counters(rt->io, &s->io);
    s->input_timeouts = rt->input_timeouts;
    s->commands_accepted = rt->commands_accepted;
    s->commands_rejected = rt->commands_rejected;
    s->last_command_id = rt->last_command_id;
    memcpy(s->last_rejection, rt->last_rejection, sizeof s->last_rejection);
    s->max_abs_error_m = rt->max_abs_error_m;
    s->min_pA_Pa = rt->min_pA_Pa;
    s->min_pB_Pa = rt->min_pB_Pa;
    atomic_thread_fence(memory_order_release);
    atomic_store_explicit(&rt->snapshot_seq, seq + 2u, memory_order_release);
}

void rt_snapshot_read(rt_runtime_t *rt, rt_snapshot_t *out) {
    for (;;) {
        const unsigned before = atomic_load_explicit(&rt->snapshot_seq, memory_order_acquire);
        if (before & 1u) {
            continue;
        }
        memcpy(out, &rt->snapshot, sizeof *out);
        atomic_thread_fence(memory_order_acquire);
        if (atomic_load_explicit(&rt->snapshot_seq, memory_order_relaxed) == before) {
            return;
        }
    }
}

void rt_status_fill(const rt_runtime_t *rt, const rt_snapshot_t *snap, int running, rt_status_t *st) {
    memset(st, 0, sizeof *st);
    st->cycle = snap->cycles;
    st->t_s = snap->t_s;
    st->state = snap->state;
    snprintf(st->state_name, sizeof st->state_name, "%s", svsdp_state_name(snap->state));
    st->faults = snap->faults;
    rt_fault_names(snap->faults, st->fault_reasons, sizeof st->fault_reasons);
    if (rt->runtime_faults & RUNTIME_FAULT_STALE) {
        strncat(st->fault_reasons, ",STALE_INPUT", sizeof st->fault_reasons - strlen(st->fault_reasons) - 1);
    }
    if (rt->runtime_faults & RUNTIME_FAULT_OVERRUN) {
        strncat(st->fault_reasons, ",OVERRUNS", sizeof st->fault_reasons - strlen(st->fault_reasons) - 1);
    }
    st->rt_active = rt->rt_active;
    st->running = running;
    st->overruns = snap->overruns;
    st->latency_p50_s = rt_histogram_quantile_s(&rt->latency, 0.5);
    st->latency_p99_s = rt_histogram_quantile_s(&rt->latency, 0.99);
    st->latency_p999_s = rt_histogram_quantile_s(&rt->latency, 0.999);
    st->latency_max_s = (double)atomic_load(&rt->latency.max_ns) * 1e-9;
    st->exec_max_s = (double)atomic_load(&rt->exec.max_ns) * 1e-9;
    st->rx_frames = snap->io.rx_frames;
    st->tx_frames = snap->io.tx_frames;
    st->unknown_id = snap->io.unknown_id;
    st->wrong_dlc = snap->io.wrong_dlc;
    st->out_of_range = snap->io.out_of_range;
    st->malformed = snap->io.malformed;
    st->overflow = snap->io.overflow;
    st->input_timeouts = snap->input_timeouts;
    st->commands_accepted = snap->commands_accepted;
    st->commands_rejected = snap->commands_rejected;
    st->last_command_id = snap->last_command_id;
    snprintf(st->last_rejection, sizeof st->last_rejection, "%s", snap->last_rejection);
}

void rt_run(rt_runtime_t *rt) {
    const rt_config_t *cfg = rt->cfg;
    const int64_t period_ns = (int64_t)llround(cfg->period_s * 1e9);
    const int64_t start_ns = now_ns() + period_ns;
    const int64_t end_ns = cfg->duration_s > 0.0 ? start_ns + (int64_t)llround(cfg->duration_s * 1e9) : INT64_MAX;
    const int64_t ramp_ns = (int64_t)llround(cfg->stop_ramp_s * 1e9);
    int64_t next_ns = start_ns;
    int64_t stop_ns = -1;
    int disable_sent = 0;
    rt_program_init(&rt->program);
    if (cfg->program_autostart && cfg->program_length > 0) {
        rt_program_start(&rt->program, 0);
    }
    rt->pending_setpoint_m = NAN;
    rt->max_abs_error_m = 0.0;
    rt->min_pA_Pa = rt->min_pB_Pa = INFINITY;
    rt->out.state = SVSDP_STATE_DISABLED;

    for (;;) {
        const struct timespec deadline = to_timespec(next_ns);
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, NULL) == EINTR) {
        }
        const int64_t wake_ns = now_ns();
        rt_histogram_add(&rt->latency, wake_ns - next_ns);
        const double t_s = (double)rt->cycles * cfg->period_s;

        /* read */
        rt->driver->read_inputs(rt->io, wake_ns, &rt->in);
        rt->seen_fresh |= ~rt->in.stale & (unsigned)(RT_STALE_DRIVE | RT_STALE_PRESSURES | RT_STALE_POSITION);
        const unsigned stale_fault = rt->in.stale & (t_s >= STARTUP_GRACE_S ? ~0u : rt->seen_fresh);
        if (stale_fault & ~rt->last_stale) {
            rt->input_timeouts++;
        }
        rt->last_stale = stale_fault;
        /* the reasons stay shown while the controller's fault is latched */
        if (rt->out.faults == 0u && rt->out.state != SVSDP_STATE_FAULT) {
            rt->runtime_faults = 0u;
        }
        if (stale_fault) {
            rt->runtime_faults |= RUNTIME_FAULT_STALE;
        }
        const int overrun_fault = cfg->overrun_policy == RT_OVERRUN_FAULT &&
                                  rt->consecutive_overruns >= cfg->overrun_fault_count;
        if (overrun_fault) {
            rt->runtime_faults |= RUNTIME_FAULT_OVERRUN;
        }

        /* this cycle's request: a DDS command first, then a setpoint, then the program */
        svsdp_controller_inputs_t cin;
        cin.request = SVSDP_REQUEST_NONE;
        cin.target_m = NAN;
        rt_command_t cmd;
        int have_cmd = 0;
        const int stopping = stop_ns >= 0;
        if (!stopping && rt->dds != NULL && rt_dds_pop_command(rt->dds, &cmd)) {
            const char *why = "";
            double target;
            const int req = command_request(rt, &cmd, &target, &why);
            rt->last_command_id = cmd.id;
            if (req < 0) {
                reject(rt, &cmd, why);
            } else if (req == SVSDP_REQUEST_NONE) {
                rt->commands_accepted++;
            } else {
                cin.request = (svsdp_request_t)req;
                cin.target_m = target;
                have_cmd = 1;
            }
        }
        rt_setpoint_t sp;
        while (rt->dds != NULL && rt_dds_pop_setpoint(rt->dds, &sp)) {
            rt->pending_setpoint_m = sp.x_m; /* the newest wins */
        }
        if (!stopping && cin.request == SVSDP_REQUEST_NONE && !isnan(rt->pending_setpoint_m) &&
            rt->out.state == SVSDP_STATE_READY) {
            cin.request = SVSDP_REQUEST_MOVE;
            cin.target_m = rt->pending_setpoint_m;
            rt->pending_setpoint_m = NAN;
        }
        if (!stopping && cin.request == SVSDP_REQUEST_NONE) {
            double target;
            cin.request = (svsdp_request_t)rt_program_next(&rt->program, cfg, t_s, rt->out.state, &target);
            cin.target_m = target;
        }
        const int ramp_done = stopping && wake_ns - stop_ns >= ramp_ns;
        if (ramp_done && !disable_sent) {
            cin.request = (svsdp_request_t)REQUEST_DISABLE;
            disable_sent = 1;
        }

        /* update */
        cin.x_m = rt->in.x_m;
        cin.pA_Pa = rt->in.pA_Pa;
        cin.pB_Pa = rt->in.pB_Pa;
        cin.wm_radps = rt->in.wm_radps;
        cin.dt_s = cfg->period_s;
        /* the condition as it is now: the supervisor latches it */
        cin.external_faults = (stale_fault || overrun_fault) ? (unsigned)SVSDP_FAULT_EXTERNAL : 0u;
        svsdp_controller_step(&rt->params, &rt->ctrl, &cin, &rt->out);
        if (have_cmd) {
            if (rt->out.refusal != SVSDP_REFUSAL_NONE) {
                reject(rt, &cmd, svsdp_refusal_name(rt->out.refusal));
            } else {
                rt->commands_accepted++;
            }
        }

        /* write */
        rt_outputs_t o;
        o.enable = enabled_state(rt->out.state);
        o.wm_ref_radps = rt->out.wm_ref_radps;
        o.valve_a_cmd = rt->out.valve_a_cmd;
        o.valve_b_cmd = rt->out.valve_b_cmd;
        /* PVLH valves as the controller says: open through the ramp, shut
         * from the DISABLE at its end (the controller's safe outputs) */
        o.hold_valve_a_cmd = rt->out.hold_valve_a_cmd;
        o.hold_valve_b_cmd = rt->out.hold_valve_b_cmd;
        if (stopping) {
            const double left = 1.0 - (double)(wake_ns - stop_ns) / (double)(ramp_ns > 0 ? ramp_ns : 1);
            o.wm_ref_radps *= left > 0.0 ? left : 0.0;
            o.valve_a_cmd = rt->params.safe_valve_a_cmd;
            o.valve_b_cmd = rt->params.safe_valve_b_cmd;
        }
        o.state = rt->out.state;
        o.faults = rt->out.faults;
        o.cycle = (uint32_t)rt->cycles;
        rt->driver->write_outputs(rt->io, wake_ns, &o);

        /* bookkeeping, telemetry */
        if (!stopping && (rt->out.state == SVSDP_STATE_READY || rt->out.state == SVSDP_STATE_TRACKING ||
                          rt->out.state == SVSDP_STATE_HOLD)) {
            const double e = fabs(rt->out.x_ref_m - rt->in.x_m);
            rt->max_abs_error_m = e > rt->max_abs_error_m ? e : rt->max_abs_error_m;
        }
        rt->min_pA_Pa = rt->in.pA_Pa < rt->min_pA_Pa ? rt->in.pA_Pa : rt->min_pA_Pa;
        rt->min_pB_Pa = rt->in.pB_Pa < rt->min_pB_Pa ? rt->in.pB_Pa : rt->min_pB_Pa;
        if (rt->dds != NULL && rt->cycles % (uint64_t)cfg->telemetry_decimation == 0) {
            const rt_telemetry_t tel = {rt->cycles, t_s, rt->in.x_m, rt->out.x_ref_m, rt->out.v_ref_mps,
                                        rt->in.pA_Pa, rt->in.pB_Pa, rt->out.pL_Pa, rt->out.pH_Pa,
                                        rt->out.pH_ref_Pa, rt->in.wm_radps, o.wm_ref_radps, o.valve_a_cmd,
                                        o.valve_b_cmd, rt->out.ql_m3ps, rt->out.qh_m3ps, rt->out.state};
            (void)rt_dds_push_telemetry(rt->dds, &tel);
        }
        rt->cycles++;
        publish_snapshot(rt, t_s);
        const int64_t done_ns = now_ns();
        rt_histogram_add(&rt->exec, done_ns - wake_ns);

        /* next deadline; overruns */
        next_ns += period_ns;
        if (done_ns > next_ns) {
            rt->overruns++;
            rt->consecutive_overruns++;
            /* skip the missed cycles, keeping the phase */
            const int64_t missed = (done_ns - next_ns) / period_ns + 1;
            next_ns += missed * period_ns;
            rt->skipped_cycles += (uint64_t)missed;
        } else {
            rt->consecutive_overruns = 0;
        }

        /* stop: the duration has passed or a signal came; then ramp, disable */
        if (!stopping && (*rt->stop_signal || wake_ns >= end_ns)) {
            stop_ns = wake_ns;
            rt->state_at_stop = rt->out.state;
        }
        if (disable_sent && rt->out.state != SVSDP_STATE_PRESSURIZING && !enabled_state(rt->out.state)) {
            break;
        }
    }
    atomic_store(&rt->finished, 1);
}
