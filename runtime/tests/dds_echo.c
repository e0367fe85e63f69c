/*
 * dds_echo.c - the DDS bridge (rt_dds.c) without the runtime, for
 * tests/test_dds_bridge.py. A fake 1 kHz cycle pushes a telemetry sample
 * every cycle (the bridge decimates), pops commands and setpoints; a status
 * goes out every --status-ms:
 *
 *   status.last_rejection   "echo <id> <kind> <target_m>" of the newest command (a stop
 *                           command, which comes through the stop word: "echo <id> <kind> stop")
 *   status.last_command_id  its id;  status.commands_accepted: commands popped and stops taken
 *   status.commands_rejected: commands the bridge's rate limiter refused
 *   status.rx_frames        setpoints popped;  status.overflow: rt_dds_dropped
 *   telemetry.x_ref_m       setpoints popped (a count);  telemetry.x_m: the newest one
 *
 * and after --duration s (or SIGINT/SIGTERM) the final status (running false)
 * through rt_dds_stop. "ready" on stdout once the bridge runs; a summary line
 * at the end.
 *
 * dds_echo [--domain N] [--config PATH] [--duration S] [--decimation N]
 *          [--status-ms MS] [--ack-timeout S] [--rate-limit HZ]
 *
 * gcc -std=c11 -O2 -Wall -Wextra -Werror -D_GNU_SOURCE -Iruntime/src -Ilib/include \
 *     -Iharness/plant/include -Ibuild/gen runtime/tests/dds_echo.c runtime/src/rt_dds.c \
 *     build/gen/svsdp.c -lddsc -lpthread -o build/tests/dds_echo
 */
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "rt_config.h"
#include "rt_dds.h"

static volatile sig_atomic_t g_stop;

static void on_signal(int sig) {
    (void)sig;
    g_stop = 1;
}

static int64_t now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int usage(const char *why) {
    fprintf(stderr,
            "dds_echo: %s\nusage: dds_echo [--domain N] [--config PATH] [--duration S] [--decimation N]\n"
            "                [--status-ms MS] [--ack-timeout S] [--rate-limit HZ]\n",
            why);
    return 2;
}

int main(int argc, char **argv) {
    static rt_config_t cfg; /* large; only the DDS fields matter */
    memset(&cfg, 0, sizeof cfg);
    cfg.dds_enabled = 1;
    cfg.dds_domain_id = 0;
    cfg.telemetry_decimation = 10;
    cfg.command_rate_limit_hz = 1e6; /* a burst test: every command through */
    double duration_s = 3.0, ack_timeout_s = 2.0;
    long status_ms = 100;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (i + 1 >= argc) {
            return usage("an option without its value");
        }
        const char *v = argv[++i];
        if (strcmp(a, "--domain") == 0) {
            cfg.dds_domain_id = atoi(v);
        } else if (strcmp(a, "--config") == 0) {
            if (strlen(v) >= sizeof cfg.dds_config_path) {
                return usage("--config: path too long");
            }
            strcpy(cfg.dds_config_path, v);
        } else if (strcmp(a, "--duration") == 0) {
            duration_s = atof(v);
        } else if (strcmp(a, "--decimation") == 0) {
            cfg.telemetry_decimation = atoi(v);
        } else if (strcmp(a, "--status-ms") == 0) {
            status_ms = atol(v);
        } else if (strcmp(a, "--rate-limit") == 0) {
            cfg.command_rate_limit_hz = atof(v);
        } else if (strcmp(a, "--ack-timeout") == 0) {
            ack_timeout_s = atof(v);
        } else {
            return usage(a);
        }
    }
    if (status_ms <= 0) {
        return usage("--status-ms must be > 0");
    }

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    char err[512];
    rt_dds_t *dds = rt_dds_start(&cfg, err, sizeof err);
    if (dds == NULL) {
        fprintf(stderr, "dds_echo: %s\n", err);
        return 1;
    }
    printf("ready domain %d decimation %d\n", cfg.dds_domain_id, cfg.telemetry_decimation);
    fflush(stdout);

    rt_status_t st;
    memset(&st, 0, sizeof st);
    strcpy(st.state_name, "ECHO");
    st.state = 1;
    st.running = 1;
    strcpy(st.last_rejection, "none");

    const int64_t period_ns = 1000000;
    const int64_t t0 = now_ns();
    const uint64_t cycles = duration_s > 0 ? (uint64_t)(duration_s * 1e3 + 0.5) : UINT64_MAX;
    const uint64_t status_every = (uint64_t)status_ms;
    uint64_t setpoints = 0, cycle = 0;
    double last_setpoint_m = 0.0;
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    for (; cycle < cycles && !g_stop; cycle++) {
        const double t_s = (double)(now_ns() - t0) * 1e-9;
        rt_stops_t stops;
        rt_dds_take_stops(dds, &stops);
        for (int k = 0; k < RT_STOPS; k++) {
            static const int kinds[RT_STOPS] = {RT_COMMAND_DISABLE, RT_COMMAND_QUICK_STOP, RT_COMMAND_STOP,
                                                RT_COMMAND_HOLD};
            if (stops.bits & (1u << k)) {
                st.commands_accepted++;
                st.last_command_id = stops.id[k];
                snprintf(st.last_rejection, sizeof st.last_rejection, "echo %u %d stop", (unsigned)stops.id[k],
                         kinds[k]);
            }
        }
        rt_dds_stats_t bridge;
        rt_dds_get_stats(dds, &bridge);
        st.commands_rejected = bridge.commands_rate_limited;
        rt_command_t c;
        while (rt_dds_pop_command(dds, &c)) {
            st.commands_accepted++;
            st.last_command_id = c.id;
            snprintf(st.last_rejection, sizeof st.last_rejection, "echo %u %d %.17g", (unsigned)c.id, c.kind,
                     c.target_m);
        }
        rt_setpoint_t sp;
        while (rt_dds_pop_setpoint(dds, &sp)) {
            setpoints++;
            last_setpoint_m = sp.x_m;
        }
        rt_telemetry_t t;
        memset(&t, 0, sizeof t);
        t.cycle = cycle;
        t.t_s = t_s;
        t.x_m = last_setpoint_m;
        t.x_ref_m = (double)setpoints;
        t.state = st.state;
        (void)rt_dds_push_telemetry(dds, &t);
        if (cycle % status_every == 0) {
            st.cycle = cycle;
            st.t_s = t_s;
            st.rx_frames = setpoints;
            st.overflow = rt_dds_dropped(dds);
            (void)rt_dds_push_status(dds, &st);
        }
        next.tv_nsec += period_ns;
        if (next.tv_nsec >= 1000000000) {
            next.tv_nsec -= 1000000000;
            next.tv_sec++;
        }
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL) != 0 && !g_stop) {
        }
    }

    st.cycle = cycle;
    st.t_s = (double)(now_ns() - t0) * 1e-9;
    st.running = 0;
    st.state = 0;
    strcpy(st.state_name, "STOPPED");
    st.rx_frames = setpoints;
    st.overflow = rt_dds_dropped(dds);
    rt_dds_stats_t stats;
    rt_dds_get_stats(dds, &stats);
    rt_dds_stop(dds, &st, ack_timeout_s);
    printf("done cycles %llu commands %llu setpoints %llu telemetry_written %llu status_written %llu "
           "dropped %llu write_errors %llu\n",
           (unsigned long long)cycle, (unsigned long long)st.commands_accepted, (unsigned long long)setpoints,
           (unsigned long long)stats.telemetry_written, (unsigned long long)stats.status_written,
           (unsigned long long)(stats.telemetry_dropped + stats.status_dropped),
           (unsigned long long)stats.write_errors);
    return 0;
}
