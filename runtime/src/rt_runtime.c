/* The scan loop (rt_runtime.h). */
#include "rt_runtime.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

static int64_t now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static struct timespec to_timespec(int64_t ns) {
    struct timespec ts = {(time_t)(ns / 1000000000), (long)(ns % 1000000000)};
    return ts;
}

static void append_name(char *buf, size_t size, size_t *used, const char *name) {
    if (*used < size) {
        const int n = snprintf(buf + *used, size - *used, "%s%s", *used ? "," : "", name);
        *used += n > 0 ? (size_t)n : 0;
    }
}

void rt_fault_names(unsigned faults, unsigned causes, char *buf, size_t size) {
    size_t used = 0;
    buf[0] = '\0';
    for (int i = 0; i < SVSDP_FAULT_COUNT; ++i) {
        if (faults & (1u << i)) {
            append_name(buf, size, &used, svsdp_fault_name(i));
        }
    }
    if (causes & RT_FAULT_CAUSE_OVERRUNS) {
        append_name(buf, size, &used, "OVERRUNS");
    }
}

static void stale_names(unsigned stale, char *buf, size_t size) {
    static const char *const names[] = {"DRIVE", "PRESSURES", "POSITION"};
    size_t used = 0;
    buf[0] = '\0';
    for (int i = 0; i < 3; ++i) {
        if (stale & (1u << i)) {
            append_name(buf, size, &used, names[i]);
        }
    }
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
    s->runtime_faults = rt->runtime_faults;
    s->stale = rt->in.stale;
    s->drive_status = rt->in.drive_status;
    s->fault_cycle = rt->fault_cycle;
    s->fault_ns = rt->fault_ns;
    rt->driver->counters(rt->io, &s->io);
    s->input_timeouts = rt->input_timeouts;
    s->commands = rt->commands;
    s->setpoints = rt->setpoints;
    s->last_command_id = rt->last_command_id;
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
    rt_fault_names(snap->faults, snap->runtime_faults, st->fault_reasons, sizeof st->fault_reasons);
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
    st->commands_accepted = snap->commands.accepted;
    st->commands_rejected = snap->commands.rejected;
    st->last_command_id = snap->last_command_id;
    snprintf(st->last_rejection, sizeof st->last_rejection, "%s", snap->commands.last);
    rt_tally_format(&snap->commands, st->command_rejections, sizeof st->command_rejections);
    st->setpoints_accepted = snap->setpoints.accepted;
    st->setpoints_rejected = snap->setpoints.rejected;
    snprintf(st->last_setpoint_rejection, sizeof st->last_setpoint_rejection, "%s", snap->setpoints.last);
    stale_names(snap->stale, st->stale_inputs, sizeof st->stale_inputs);
    st->drive_status = snap->drive_status;
    st->fault_cycle = snap->fault_cycle;
    st->fault_time_s = (double)snap->fault_ns * 1e-9;
}

/* This cycle's request from the operator: a stop first, else the oldest
 * pending command, else the newest setpoint (rt_commands.h). *cmd is the
 * command whose outcome the controller decides (have_cmd). */
typedef struct {
    int request;
    double target_m;
    int have_cmd;        /* cmd's outcome is the controller's refusal */
    rt_command_t cmd;
    int from_setpoint;   /* the request is the pending setpoint's MOVE */
} rt_request_t;

static void describe_setpoint(const rt_setpoint_t *sp, char *buf, size_t size) {
    snprintf(buf, size, "%llu %.6g m", (unsigned long long)sp->seq, sp->x_m);
}

static void drop_setpoint(rt_runtime_t *rt, int reason) {
    if (rt->have_setpoint) {
        char what[64];
        describe_setpoint(&rt->setpoint, what, sizeof what);
        rt_tally_reject(&rt->setpoints, reason, what);
        rt->have_setpoint = 0;
    }
}

/* Commands and setpoints from DDS; the request of this cycle in *r. */
static void operator_request(rt_runtime_t *rt, int shutting_down, rt_request_t *r) {
    const rt_config_t *cfg = rt->cfg;
    r->request = SVSDP_REQUEST_NONE;
    r->target_m = NAN;
    r->have_cmd = 0;
    r->from_setpoint = 0;
    if (rt->dds == NULL) {
        return;
    }
    rt_dds_stats_t bridge;
    rt_dds_get_stats(rt->dds, &bridge);
    if (bridge.commands_rate_limited > rt->bridge_rate_limited) {
        char what[48];
        snprintf(what, sizeof what, "%u", (unsigned)bridge.last_rate_limited_id);
        rt_tally_add(&rt->commands, RT_REASON_RATE_LIMITED, bridge.commands_rate_limited - rt->bridge_rate_limited,
                     what);
        rt->bridge_rate_limited = bridge.commands_rate_limited;
    }
    rt_command_t c;
    for (size_t i = 0; i < RT_PENDING_MAX && rt_dds_pop_command(rt->dds, &c); ++i) {
        rt_pending_push(&rt->pending, &c, &rt->commands);
    }
    rt_stops_t stops;
    rt_dds_take_stops(rt->dds, &stops);

    /* setpoints: the newest checked one waits for READY (latest wins) */
    rt_setpoint_t sp;
    while (rt_dds_pop_setpoint(rt->dds, &sp)) {
        const int reason = shutting_down ? RT_REASON_SHUTTING_DOWN
                                         : rt_setpoint_check(&sp, &rt->params.supervisor);
        char what[64];
        describe_setpoint(&sp, what, sizeof what);
        if (reason != 0) {
            rt_tally_reject(&rt->setpoints, reason, what);
            continue;
        }
        if (rt->have_setpoint) {
            rt_tally_accept(&rt->setpoints); /* superseded: the stream's newest wins */
        }
        rt->setpoint = sp;
        rt->have_setpoint = 1;
    }
    if (rt->have_setpoint && rt->out.state != SVSDP_STATE_READY && rt->out.state != SVSDP_STATE_TRACKING) {
        drop_setpoint(rt, SVSDP_REFUSAL_NOT_IN_THIS_STATE);
    }

    if (stops.bits != 0u) {
        int which;
        r->request = rt_stop_request(stops.bits, &which);
        rt->last_command_id = stops.id[which];
        for (int i = 0; i < RT_STOPS; ++i) {
            if (stops.bits & (1u << i)) {
                rt_tally_accept(&rt->commands); /* stops are never refused; the strongest acts */
            }
        }
        rt_pending_supersede(&rt->pending, stops.count, &rt->commands);
        if (which != RT_STOP_HOLD) {
            svsdp_program_init(&rt->program); /* an operator's stop ends the program */
            drop_setpoint(rt, RT_REASON_SUPERSEDED_BY_STOP);
        }
        return;
    }
    if (shutting_down) {
        rt_pending_reject_all(&rt->pending, RT_REASON_SHUTTING_DOWN, &rt->commands);
        return;
    }
    while (rt_pending_peek(&rt->pending, &c)) {
        int request, reason;
        double target;
        char what[48];
        snprintf(what, sizeof what, "%u %s", (unsigned)c.id, rt_command_name(c.kind));
        rt->last_command_id = c.id;
        const rt_action_t action = rt_command_check(&c, &rt->params.supervisor, &request, &target, &reason);
        if (action == RT_ACTION_REJECT) {
            rt_tally_reject(&rt->commands, reason, what);
            rt_pending_pop(&rt->pending);
            continue; /* a rejection costs no request: look at the next one */
        }
        if (action == RT_ACTION_START) {
            if (rt->out.state == SVSDP_STATE_READY) {
                svsdp_program_start(&rt->program, svsdp_program_first_move(&cfg->program));
                rt_tally_accept(&rt->commands);
            } else {
                rt_tally_reject(&rt->commands, SVSDP_REFUSAL_NOT_IN_THIS_STATE, what);
            }
            rt_pending_pop(&rt->pending);
            continue;
        }
        r->request = request;
        r->target_m = target;
        r->have_cmd = 1;
        r->cmd = c;
        return;
    }
    if (rt->have_setpoint && rt->out.state == SVSDP_STATE_READY) {
        r->request = SVSDP_REQUEST_MOVE;
        r->target_m = rt->setpoint.x_m;
        r->from_setpoint = 1;
    }
}

/* An ENABLE refused INPUTS_NOT_READY may be tried again for io.enable_wait
 * from its first refusal (the one rule for the operator's and the
 * program's): 1 while it waits. *until_ns: 0 when no ENABLE waits. */
static int enable_waits(int64_t *until_ns, int refused_not_ready, int64_t wake_ns, double wait_s) {
    if (!refused_not_ready) {
        *until_ns = 0;
        return 0;
    }
    if (*until_ns == 0) {
        *until_ns = wake_ns + (int64_t)llround(wait_s * 1e9);
    }
    if (wake_ns < *until_ns) {
        return 1;
    }
    *until_ns = 0;
    return 0;
}

/* The outcome of this cycle's command or setpoint, from the controller. */
static void operator_outcome(rt_runtime_t *rt, const rt_request_t *r, int64_t wake_ns) {
    const int refusal = rt->out.refusal;
    if (r->have_cmd) {
        const int not_ready = refusal == SVSDP_REFUSAL_INPUTS_NOT_READY && r->cmd.kind == RT_COMMAND_ENABLE;
        if (enable_waits(&rt->pending.held_until_ns, not_ready, wake_ns, rt->cfg->enable_wait_s)) {
            rt->pending.held = 1; /* again next cycle */
            return;
        }
        if (refusal == SVSDP_REFUSAL_NONE) {
            rt_tally_accept(&rt->commands);
        } else {
            char what[48];
            snprintf(what, sizeof what, "%u %s", (unsigned)r->cmd.id, rt_command_name(r->cmd.kind));
            rt_tally_reject(&rt->commands, refusal, what);
        }
        rt_pending_pop(&rt->pending);
    } else if (r->from_setpoint) {
        if (refusal == SVSDP_REFUSAL_NONE) {
            rt_tally_accept(&rt->setpoints);
            rt->have_setpoint = 0;
        } else {
            drop_setpoint(rt, refusal);
        }
    }
}

void rt_run(rt_runtime_t *rt) {
    const rt_config_t *cfg = rt->cfg;
    const int64_t period_ns = (int64_t)llround(cfg->period_s * 1e9);
    const int64_t start_ns = now_ns() + period_ns;
    const int64_t end_ns = cfg->duration_s > 0.0 ? start_ns + (int64_t)llround(cfg->duration_s * 1e9) : INT64_MAX;
    const int64_t stop_time_ns = (int64_t)llround(cfg->stop_time_s * 1e9);
    int64_t next_ns = start_ns;
    int64_t stop_ns = -1;
    int quick_stop_sent = 0, disable_sent = 0;
    int64_t program_enable_until_ns = 0;
    svsdp_program_init(&rt->program);
    if (rt->autostart && cfg->program.length > 0) {
        svsdp_program_start(&rt->program, 0);
    }
    rt_pending_init(&rt->pending);
    rt->have_setpoint = 0;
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
        if (rt->in.stale & ~rt->last_stale & rt->seen_fresh) {
            rt->input_timeouts++; /* an input that had arrived went stale */
        }
        if (rt->in.held != 0u) {
            rt->held_input_cycles++; /* a lock-step peer's answer that came late, or a slower frame */
        }
        rt->last_stale = rt->in.stale;
        rt->seen_fresh |= ~rt->in.stale & (unsigned)(RT_STALE_DRIVE | RT_STALE_PRESSURES | RT_STALE_POSITION);
        /* the causes stay shown while the controller's fault is latched */
        if (rt->out.faults == 0u) {
            rt->runtime_faults = 0u;
        }
        const int overrun_fault = cfg->overrun_policy == RT_OVERRUN_FAULT &&
                                  rt->consecutive_overruns >= cfg->overrun_fault_count;
        if (overrun_fault) {
            rt->runtime_faults |= RT_FAULT_CAUSE_OVERRUNS;
        }

        /* this cycle's request: the stop at exit, an operator's, the program's */
        const int stopping = stop_ns >= 0;
        rt_request_t req;
        operator_request(rt, stopping, &req);
        if (stopping && req.request != SVSDP_REQUEST_DISABLE) {
            req.have_cmd = req.from_setpoint = 0;
            req.request = SVSDP_REQUEST_NONE;
            if (!quick_stop_sent) {
                req.request = SVSDP_REQUEST_QUICK_STOP;
                quick_stop_sent = 1;
            } else if (!disable_sent && wake_ns - stop_ns >= stop_time_ns) {
                req.request = SVSDP_REQUEST_DISABLE; /* the stop took too long: STOP 0 */
                disable_sent = 1;
            }
        }
        int from_program = 0;
        if (!stopping && req.request == SVSDP_REQUEST_NONE) {
            double target;
            req.request = svsdp_program_next(&rt->program, &cfg->program, t_s, rt->out.state, &target);
            req.target_m = target;
            from_program = req.request != SVSDP_REQUEST_NONE;
        }

        /* update */
        svsdp_controller_inputs_t cin;
        cin.x_m = rt->in.x_m;
        cin.pA_Pa = rt->in.pA_Pa;
        cin.pB_Pa = rt->in.pB_Pa;
        cin.wm_radps = rt->in.wm_radps;
        cin.dt_s = cfg->period_s;
        cin.request = (int32_t)req.request;
        cin.target_m = req.target_m;
        cin.move_v_max_mps = cin.move_a_max_mps2 = cin.move_j_max_mps3 = 0.0; /* the configured limits */
        /* force requests come from the program only (no operator command yet); no load limit */
        cin.force_N = from_program ? (svsdp_real)svsdp_program_force_N(&rt->program, &cfg->program) : (svsdp_real)NAN;
        cin.load_limit_active = 0;
        cin.load_limit_N = SVSDP_R(0.0);
        cin.stale = rt->in.stale;
        cin.held = rt->in.held;
        cin.drive_status = rt->in.drive_status;
        /* the condition as it is now: the supervisor latches it */
        cin.external_faults = overrun_fault ? (unsigned)SVSDP_FAULT_EXTERNAL : 0u;
        const unsigned faults_before = rt->out.faults;
        svsdp_controller_step(&rt->params, &rt->ctrl, &cin, &rt->out);
        operator_outcome(rt, &req, wake_ns);
        if (from_program && req.request == SVSDP_REQUEST_ENABLE &&
            enable_waits(&program_enable_until_ns, rt->out.refusal == SVSDP_REFUSAL_INPUTS_NOT_READY, wake_ns,
                         cfg->enable_wait_s)) {
            svsdp_program_again(&rt->program); /* the program's ENABLE waits for the inputs too */
        }
        if (rt->out.faults != 0u && faults_before == 0u) {
            rt->fault_cycle = rt->cycles;
            rt->fault_ns = wake_ns;
        } else if (rt->out.faults == 0u) {
            rt->fault_cycle = 0;
            rt->fault_ns = 0;
        }
        if (rt->out.state == SVSDP_STATE_FAULT) {
            svsdp_program_init(&rt->program); /* a fault ends the program */
        }

        /* write */
        rt_outputs_t o;
        o.enable = rt->out.drive_enable;
        o.wm_ref_radps = rt->out.wm_ref_radps;
        o.valve_a_cmd = rt->out.valve_a_cmd;
        o.valve_b_cmd = rt->out.valve_b_cmd;
        o.hold_valve_a_cmd = rt->out.hold_valve_a_cmd;
        o.hold_valve_b_cmd = rt->out.hold_valve_b_cmd;
        o.reset_fault = req.request == SVSDP_REQUEST_RESET_FAULT;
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

        /* stop: the duration has passed or a signal came; then STOP 1 */
        if (!stopping && (*rt->stop_signal || wake_ns >= end_ns)) {
            stop_ns = wake_ns;
            rt->state_at_stop = rt->out.state;
        }
        if (stopping && quick_stop_sent && !rt->out.drive_enable) {
            break; /* disabled, the safe outputs written */
        }
    }
    /* the last cycle's overrun came after its snapshot: the final status
     * must count what the summary counts */
    publish_snapshot(rt, rt->cycles > 0u ? (double)(rt->cycles - 1u) * cfg->period_s : 0.0);
    atomic_store(&rt->finished, 1);
}
