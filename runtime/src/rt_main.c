/*
 * svsdp-runtime: the PLC-style cyclic runtime of the SvSDP drive.
 *
 *   svsdp-runtime [--config FILE] [--io sim|slcan:DEVICE|socketcan:IFACE|
 *                 canopen:slcan:DEVICE|canopen:socketcan:IFACE] [--canopen CANOPEN.yaml]
 *                 [--duration S] [--summary FILE.json] [--autostart]
 *   svsdp-runtime [--config FILE] --check-canopen CANOPEN.yaml
 *
 * --check-canopen loads and checks a CANopen bus configuration
 * (configs/canopen.yaml) at the runtime configuration's cycle.period,
 * prints its node set and bus load, and exits (0, or 2 on an error).
 *
 * The built-in program (runtime.yaml program) runs from the first cycle
 * only with --io sim (program_autostart: true) or with --autostart; on real
 * I/O the runtime waits for an operator's DDS command.
 *
 * Exit status: 0 finished without a latched fault, 3 finished in FAULT,
 * 2 usage or configuration error. SIGINT/SIGTERM: controlled stop.
 * The main thread sets everything up, runs the cycle in its own (real-time)
 * thread, prints a progress line per second, publishes the status, and
 * writes the summary at the end.
 */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include "rt_canopen_config.h"
#include "rt_runtime.h"
#include "svsdp/design.h"

static volatile sig_atomic_t g_stop; /* the signal handler's flag: the one global */

static void on_signal(int sig) {
    (void)sig;
    g_stop = 1;
}

static void usage(FILE *f) {
    fprintf(f, "usage: svsdp-runtime [--config FILE] [--io sim|slcan:DEVICE|socketcan:IFACE|"
               "canopen:slcan:DEVICE|canopen:socketcan:IFACE]\n"
               "                     [--canopen CANOPEN.yaml] [--duration S] [--summary FILE.json] [--autostart]\n"
               "       svsdp-runtime [--config FILE] --check-canopen CANOPEN.yaml\n"
               "  --autostart  run the built-in program from the first cycle on real I/O too\n"
               "               (with --io sim it does when program_autostart is true)\n"
               "  --canopen    the node set of --io canopen:... (default configs/canopen.yaml)\n");
}

/* The driver of --io SPEC (NULL with a message in err); *is_sim for sim. */
static const rt_io_driver_t *driver_for(const char *spec, const char **device, int *is_sim, char *err,
                                        size_t err_size) {
    static const rt_io_driver_t *const drivers[] = {&rt_io_slcan, &rt_io_socketcan, &rt_io_canopen};
    *is_sim = strcmp(spec, "sim") == 0 || strncmp(spec, "sim:", 4) == 0;
    if (*is_sim) {
        *device = spec[3] == ':' ? spec + 4 : "";
        return rt_io_sim_load(err, err_size);
    }
    for (size_t i = 0; i < sizeof drivers / sizeof drivers[0]; ++i) {
        const size_t n = strlen(drivers[i]->name);
        if (strncmp(spec, drivers[i]->name, n) == 0 && (spec[n] == '\0' || spec[n] == ':')) {
            *device = spec[n] == ':' ? spec + n + 1 : "";
            return drivers[i];
        }
    }
    snprintf(err, err_size, "--io: value '%.200s': expected sim, slcan:DEVICE, socketcan:IFACE, "
             "canopen:slcan:DEVICE or canopen:socketcan:IFACE", spec);
    return NULL;
}

/* SCHED_FIFO, mlockall and CPU affinity as configured; what was refused is
 * written to why. 1 when everything asked for is active. */
static int setup_realtime(const rt_config_t *cfg, pthread_attr_t *attr, char *why, size_t n) {
    int ok = 1;
    why[0] = '\0';
    if (cfg->lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
        snprintf(why + strlen(why), n - strlen(why), "mlockall: %s; ", strerror(errno));
        ok = 0;
    }
    if (cfg->sched_priority > 0) {
        /* PM QoS: no deep C-state exit in the wake-up path (as cyclictest
         * does); kept for the process's life. Not having it is no error. */
        const int fd = open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
        const int32_t zero = 0;
        if (fd < 0 || write(fd, &zero, sizeof zero) != (ssize_t)sizeof zero) {
            snprintf(why + strlen(why), n - strlen(why), "/dev/cpu_dma_latency: %s (not required); ",
                     strerror(errno));
        }
    }
    pthread_attr_init(attr);
    if (cfg->sched_priority > 0) {
        struct sched_param sp = {.sched_priority = cfg->sched_priority};
        pthread_attr_setinheritsched(attr, PTHREAD_EXPLICIT_SCHED);
        pthread_attr_setschedpolicy(attr, SCHED_FIFO);
        pthread_attr_setschedparam(attr, &sp);
    }
    if (cfg->cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(cfg->cpu, &set);
        pthread_attr_setaffinity_np(attr, sizeof set, &set);
    }
    return ok;
}

static void *cycle_thread(void *arg) {
    rt_run(arg);
    return NULL;
}

/* The design the run used, as the harness reports it (svsdp analyze). */
static void write_design(FILE *f, const svsdp_design_report_t *d) {
    fprintf(f, "  \"design\": {\"bulk_modulus_Pa\": %.17g, \"x_slowest_m\": %.17g, \"h_slowest\": %.17g, "
               "\"omega_h_min_radps\": %.17g, \"kad_slowest_m3psPa\": %.17g, \"ql_max_m3ps\": %.17g, "
               "\"position_kp_ps\": %.17g, \"position_ti_s\": %.17g, \"level_crossover_radps\": %.17g, "
               "\"level_ti_s\": %.17g, \"drive_lag_s\": %.17g, \"force_crossover_radps\": %.17g, "
               "\"force_ti_s\": %.17g, \"force_min_N\": %.17g, \"force_max_N\": %.17g},\n",
            d->bulk_modulus_Pa, d->x_slowest_m, d->h_slowest, d->omega_h_min_radps, d->kad_slowest_m3psPa,
            d->ql_max_m3ps, d->position_kp_ps, d->position_ti_s, d->level_crossover_radps, d->level_ti_s,
            d->drive_lag_s, d->force_crossover_radps, d->force_ti_s, d->force_min_N, d->force_max_N);
}

static void write_summary(const char *path, const rt_runtime_t *rt, const rt_status_t *st,
                          const svsdp_design_report_t *design, const char *io_status) {
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        fprintf(stderr, "svsdp-runtime: cannot write summary %s: %s\n", path, strerror(errno));
        return;
    }
    const rt_config_t *cfg = rt->cfg;
    fprintf(f, "{\n  \"cycles\": %llu,\n  \"overruns\": %llu,\n  \"skipped_cycles\": %llu,\n",
            (unsigned long long)rt->cycles, (unsigned long long)rt->overruns,
            (unsigned long long)rt->skipped_cycles);
    fprintf(f, "  \"period_s\": %.9g,\n  \"latency_p50_s\": %.9g,\n  \"latency_p99_s\": %.9g,\n", cfg->period_s,
            st->latency_p50_s, st->latency_p99_s);
    fprintf(f, "  \"latency_p999_s\": %.9g,\n  \"latency_max_s\": %.9g,\n  \"exec_max_s\": %.9g,\n",
            st->latency_p999_s, st->latency_max_s, st->exec_max_s);
    fprintf(f, "  \"exec_p999_s\": %.9g,\n", rt_histogram_quantile_s(&rt->exec, 0.999));
    fprintf(f, "  \"rt_active\": %s,\n  \"io\": \"%s\",\n", rt->rt_active ? "true" : "false", rt->driver->name);
    fprintf(f, "  \"io_status\": \"%s\",\n", io_status);
    write_design(f, design);
    fprintf(f, "  \"max_abs_tracking_error_m\": %.9g,\n  \"min_pA_Pa\": %.9g,\n  \"min_pB_Pa\": %.9g,\n",
            rt->max_abs_error_m, rt->min_pA_Pa, rt->min_pB_Pa);
    fprintf(f, "  \"final_state\": \"%s\",\n  \"state_at_stop\": \"%s\",\n", svsdp_state_name(rt->out.state),
            svsdp_state_name(rt->state_at_stop));
    fprintf(f, "  \"fault_reasons\": [");
    const char *p = st->fault_reasons;
    int first = 1;
    while (*p) {
        const char *comma = strchr(p, ',');
        const size_t len = comma ? (size_t)(comma - p) : strlen(p);
        if (len > 0) {
            fprintf(f, "%s\"%.*s\"", first ? "" : ", ", (int)len, p);
            first = 0;
        }
        p += len + (comma ? 1 : 0);
    }
    fprintf(f, "],\n  \"faults\": %u,\n", rt->out.faults);
    fprintf(f, "  \"held_input_cycles\": %llu,\n", (unsigned long long)rt->held_input_cycles);
    fprintf(f, "  \"rx_frames\": %llu,\n  \"tx_frames\": %llu,\n  \"unknown_id\": %llu,\n  \"wrong_dlc\": %llu,\n",
            (unsigned long long)st->rx_frames, (unsigned long long)st->tx_frames,
            (unsigned long long)st->unknown_id, (unsigned long long)st->wrong_dlc);
    fprintf(f, "  \"out_of_range\": %llu,\n  \"malformed\": %llu,\n  \"overflow\": %llu,\n  \"input_timeouts\": %llu,\n",
            (unsigned long long)st->out_of_range, (unsigned long long)st->malformed,
            (unsigned long long)st->overflow, (unsigned long long)st->input_timeouts);
    fprintf(f, "  \"commands_accepted\": %llu,\n  \"commands_rejected\": %llu,\n  \"last_rejection\": \"%s\",\n",
            (unsigned long long)st->commands_accepted, (unsigned long long)st->commands_rejected,
            st->last_rejection);
    fprintf(f, "  \"command_rejections\": \"%s\",\n  \"setpoints_accepted\": %llu,\n  \"setpoints_rejected\": %llu,\n",
            st->command_rejections, (unsigned long long)st->setpoints_accepted,
            (unsigned long long)st->setpoints_rejected);
    fprintf(f, "  \"last_setpoint_rejection\": \"%s\",\n  \"autostart\": %s,\n", st->last_setpoint_rejection,
            rt->autostart ? "true" : "false");
    fprintf(f, "  \"fault_cycle\": %llu,\n  \"fault_time_s\": %.9f\n}\n", (unsigned long long)st->fault_cycle,
            st->fault_time_s);
    fclose(f);
}

/* --check-canopen: load and check, print the node set and the bus load. */
static int check_canopen(const char *path, const rt_config_t *cfg) {
    static rt_canopen_config_t co;
    char err[1024];
    if (rt_canopen_config_load(path, cfg->period_s, &co, err, sizeof err) != 0) {
        fprintf(stderr, "svsdp-runtime: %s\n", err);
        return 2;
    }
    const rt_co_bus_load_t b = rt_canopen_bus_load(&co, cfg->period_s);
    printf("%s: bus %d bit/s, SYNC every %d x %.10g s (%s)\n", co.source_path, co.bitrate_bps,
           co.sync_period_cycles, cfg->period_s, cfg->source_path);
    for (int i = 0; i < RT_CO_NODES; ++i) {
        const rt_co_node_t *n = &co.node[i];
        printf("node %d %s CiA %d heartbeat %.10g s (consumer %.10g s) pdo_mapping %s", n->node_id, n->name,
               n->profile, n->hb_producer_s, n->hb_consumer_s,
               n->pdo_mapping == RT_CO_PDO_MAPPING_FIXED ? "fixed" : "write");
        for (size_t p = 0; p < n->n_rpdo; ++p) {
            printf(" rpdo 0x%03X %u bits type %u", (unsigned)n->rpdo[p].cob_id, n->rpdo[p].bits,
                   (unsigned)n->rpdo[p].transmission_type);
        }
        for (size_t p = 0; p < n->n_tpdo; ++p) {
            printf(" tpdo 0x%03X %u bits type %u", (unsigned)n->tpdo[p].cob_id, n->tpdo[p].bits,
                   (unsigned)n->tpdo[p].transmission_type);
        }
        printf("\n");
    }
    printf("bus_load %.6f of max %.10g (pdo %.1f bit/s, sync %.1f bit/s, heartbeat %.1f bit/s, "
           "%.0f bits per SYNC, worst-case stuffing)\n", b.load, co.bus_load_max, b.pdo_bps, b.sync_bps,
           b.heartbeat_bps, b.bits_per_sync);
    return 0;
}

int main(int argc, char **argv) {
    const char *config_path = NULL, *io_spec = NULL, *summary_path = NULL, *canopen_path = NULL;
    const char *canopen_file = NULL;
    double duration = NAN;
    int autostart_flag = 0;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const int has_value = i + 1 < argc;
        if (strcmp(a, "--config") == 0 && has_value) {
            config_path = argv[++i];
        } else if (strcmp(a, "--io") == 0 && has_value) {
            io_spec = argv[++i];
        } else if (strcmp(a, "--check-canopen") == 0 && has_value) {
            canopen_path = argv[++i];
        } else if (strcmp(a, "--canopen") == 0 && has_value) {
            canopen_file = argv[++i];
        } else if (strcmp(a, "--summary") == 0 && has_value) {
            summary_path = argv[++i];
        } else if (strcmp(a, "--duration") == 0 && has_value) {
            char *end;
            duration = strtod(argv[++i], &end);
            if (*end != '\0' || !(duration >= 0.0) || !isfinite(duration)) {
                fprintf(stderr, "svsdp-runtime: --duration: value '%s': expected seconds >= 0\n", argv[i]);
                return 2;
            }
        } else if (strcmp(a, "--autostart") == 0) {
            autostart_flag = 1;
        } else if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else {
            fprintf(stderr, "svsdp-runtime: unknown or incomplete argument '%s'\n", a);
            usage(stderr);
            return 2;
        }
    }

    static rt_config_t cfg;
    char err[512];
    if (rt_config_load(config_path, &cfg, err, sizeof err) != 0) {
        fprintf(stderr, "svsdp-runtime: %s\n", err);
        return 2;
    }
    if (canopen_path != NULL) {
        return check_canopen(canopen_path, &cfg);
    }
    if (!isnan(duration)) {
        cfg.duration_s = duration;
    }
    if (canopen_file != NULL) {
        if (strlen(canopen_file) >= sizeof cfg.canopen_path) {
            fprintf(stderr, "svsdp-runtime: --canopen: path too long\n");
            return 2;
        }
        snprintf(cfg.canopen_path, sizeof cfg.canopen_path, "%s", canopen_file);
    }
    const char *spec = io_spec ? io_spec : cfg.io;
    const char *device = "";
    int is_sim;
    const rt_io_driver_t *driver = driver_for(spec, &device, &is_sim, err, sizeof err);
    if (driver == NULL) {
        fprintf(stderr, "svsdp-runtime: %s\n", err);
        return 2;
    }

    static rt_runtime_t rt;
    memset(&rt, 0, sizeof rt);
    rt.cfg = &cfg;
    rt.driver = driver;
    rt.stop_signal = &g_stop;
    /* nothing moves on a real machine unless an operator asked for it */
    rt.autostart = autostart_flag || (is_sim && cfg.program_autostart);
    if (autostart_flag && cfg.program.length == 0) {
        fprintf(stderr, "svsdp-runtime: --autostart: %s has no program\n", cfg.source_path);
        return 2;
    }
    svsdp_design_report_t report;
    const int rc = svsdp_design(&cfg.model, &cfg.targets, &rt.params, &report);
    if (rc != SVSDP_OK) {
        fprintf(stderr, "svsdp-runtime: %s: the controller design refused the parameters (code %d)\n",
                cfg.source_path, rc);
        return 2;
    }
    if (driver->open(&rt.io, &cfg, device, err, sizeof err) != 0) {
        fprintf(stderr, "svsdp-runtime: %s\n", err);
        return 2;
    }
    rt_inputs_t first = {0};
    driver->read_inputs(rt.io, 0, &first);
    if (svsdp_controller_init(&rt.params, &rt.ctrl, isfinite(first.x_m) ? first.x_m : cfg.sim_x0_m) != SVSDP_OK) {
        fprintf(stderr, "svsdp-runtime: svsdp_controller_init refused the designed parameters\n");
        driver->close(rt.io);
        return 2;
    }
    rt_histogram_reset(&rt.latency);
    rt_histogram_reset(&rt.exec);
    if (cfg.dds_enabled) {
        rt.dds = rt_dds_start(&cfg, err, sizeof err);
        if (rt.dds == NULL) {
            fprintf(stderr, "svsdp-runtime: %s\n", err);
            driver->close(rt.io);
            return 2;
        }
    }

    pthread_attr_t attr;
    char why[256];
    rt.rt_active = setup_realtime(&cfg, &attr, why, sizeof why);
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    pthread_t thread;
    int err_thread = pthread_create(&thread, &attr, cycle_thread, &rt);
    if (err_thread != 0 && (cfg.sched_priority > 0 || cfg.cpu >= 0)) {
        /* the system refused the priority or the CPU: run without, and say so */
        snprintf(why + strlen(why), sizeof why - strlen(why), "SCHED_FIFO priority %d / CPU %d: %s; ",
                 cfg.sched_priority, cfg.cpu, strerror(err_thread));
        rt.rt_active = 0;
        pthread_attr_destroy(&attr);
        pthread_attr_init(&attr);
        err_thread = pthread_create(&thread, &attr, cycle_thread, &rt);
    }
    if (err_thread != 0) {
        fprintf(stderr, "svsdp-runtime: cannot start the cycle thread: %s\n", strerror(err_thread));
        return 2;
    }
    if (!rt.rt_active) {
        fprintf(stderr, "svsdp-runtime: real time not active (rt_active: false): %s\n", why);
        if (cfg.realtime_required) {
            g_stop = 1;
            pthread_join(thread, NULL);
            fprintf(stderr, "svsdp-runtime: %s: realtime.required is true: exiting\n", cfg.source_path);
            return 2;
        }
    }
    printf("svsdp-runtime: io %s%s%s, period %.3f ms, duration %s, rt_active %s, program %s\n", driver->name,
           *device ? " " : "", device, cfg.period_s * 1e3, cfg.duration_s > 0 ? "set" : "until stopped",
           rt.rt_active ? "true" : "false",
           rt.autostart ? "runs from the first cycle" : "waits for a DDS command (ENABLE, START_TRAJECTORY)");
    fflush(stdout);

    /* monitor: progress each progress_period, status each 100 ms */
    const struct timespec tick = {0, 100000000};
    double next_progress = cfg.progress_period_s;
    rt_snapshot_t snap;
    rt_status_t st;
    static char io_status[512], io_status_shown[512];
    while (!atomic_load(&rt.finished)) {
        nanosleep(&tick, NULL);
        if (driver->status != NULL) { /* the driver's own state, when it changes */
            driver->status(rt.io, io_status, sizeof io_status);
            if (strcmp(io_status, io_status_shown) != 0) {
                fprintf(stderr, "svsdp-runtime: %s\n", io_status);
                memcpy(io_status_shown, io_status, sizeof io_status);
            }
        }
        rt_snapshot_read(&rt, &snap);
        if (rt.dds != NULL) {
            rt_status_fill(&rt, &snap, 1, &st);
            (void)rt_dds_push_status(rt.dds, &st);
        }
        if (cfg.progress_period_s > 0 && snap.t_s >= next_progress) {
            next_progress += cfg.progress_period_s;
            printf("t %7.3f s  %-12s  x %7.2f mm  e %+7.3f mm  pA %6.2f bar  pB %6.2f bar\n", snap.t_s,
                   svsdp_state_name(snap.state), snap.x_m * 1e3, snap.error_m * 1e3, snap.pA_Pa / 1e5,
                   snap.pB_Pa / 1e5);
            fflush(stdout);
        }
    }
    pthread_join(thread, NULL);
    rt_snapshot_read(&rt, &snap);
    rt_status_fill(&rt, &snap, 0, &st);
    if (rt.dds != NULL) {
        rt_dds_stop(rt.dds, &st, 2.0);
    }
    if (driver->status != NULL) {
        driver->status(rt.io, io_status, sizeof io_status);
        fprintf(stderr, "svsdp-runtime: %s\n", io_status);
    }
    driver->close(rt.io);

    printf("summary: %llu cycles, %llu overruns, max tracking error %.3f mm, min pA %.2f bar, min pB %.2f bar,\n"
           "         latency p99.9 %.1f us, max %.1f us, exec max %.1f us, final state %s%s%s\n",
           (unsigned long long)rt.cycles, (unsigned long long)rt.overruns, rt.max_abs_error_m * 1e3,
           rt.min_pA_Pa / 1e5, rt.min_pB_Pa / 1e5, st.latency_p999_s * 1e6, st.latency_max_s * 1e6,
           st.exec_max_s * 1e6, svsdp_state_name(rt.out.state), st.fault_reasons[0] ? ", faults " : "",
           st.fault_reasons);
    if (summary_path != NULL) {
        write_summary(summary_path, &rt, &st, &report, io_status);
        printf("  summary: %s\n", summary_path);
    }
    return rt.out.state == SVSDP_STATE_FAULT ? 3 : 0;
}
