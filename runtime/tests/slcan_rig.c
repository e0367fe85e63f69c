/*
 * slcan_rig.c - a deterministic rig for the runtime's SLCAN end-to-end
 * tests and the fault-reaction benchmark: the drive, the valve amplifiers
 * and the sensors of configs/svsdp.dbc on the master side of a pty, with the
 * plant simulator (harness/plant) stepped one control period per cycle of
 * the runtime (lock-step on its DriveCommand and the ValveCommand after it:
 * the rig's time is the runtime's cycle count, so no clock of the rig races
 * the runtime's). The feedback frames of the new plant state go out at
 * once, microseconds after the commands, and fault injections change them
 * from the next cycle on.
 *
 *   slcan_rig --config RUNTIME.yaml [--silent] [--priority N] [--cpu N] [--x0 M] [--pa PA] [--pb PA]
 *
 * Run it SCHED_FIFO below the runtime's cycle (--priority, default 70) and
 * on the runtime's CPU (realtime.cpu, --cpu): the rig then answers as soon
 * as the cycle sleeps, and whatever delays that CPU delays both alike, so a
 * loaded machine cannot make the rig miss a cycle the runtime made.
 *
 * The plant, its initial state, the load force and the period come from the
 * runtime configuration (sim.*, cycle.period), as for --io sim. stdout: JSON
 * lines, the first {"event": "ready", "pty": PATH}: run the runtime with
 * --io slcan:PATH. stdin: one command per line, each answered by a JSON line:
 *
 *   talk | silent             send the feedback frames, or none (a dead bus)
 *   drop drive|pressures|position   stop one feedback frame (a lost sensor)
 *   freeze position           keep sending the position of that moment
 *   pressure_a PA             send this chamber A pressure (an implausible value)
 *   drive_fault 0|1           DriveFeedback.Status bit 1
 *   power_stage 0|1           0: Status bit 0 (power stage enabled) stays clear
 *   garbage N                 N bytes of non-SLCAN noise on the line at once
 *   raw LINE                  LINE and '\r' as they are (a frame of another length or ID)
 *   watch                     no change: only the effect and safe events (time a command)
 *   load N                    the external force from now on
 *   clear                     undo every injection
 *   report                    counters and the plant's state
 *   quit                      exit (also on EOF)
 *
 * An injection answers {"event": "inject", ...}; it takes effect with the
 * next DriveCommand, whose arrival time (CLOCK_MONOTONIC, the runtime's
 * clock too) is then printed as {"event": "effect", "t_ns": ...}. The first
 * DriveCommand after that with Enable = 0 prints {"event": "safe", "t_ns":
 * ..., "frames": N} (N DriveCommand frames after the effect; with that
 * cycle's valve commands). "blind"
 * counters: commands that enabled the drive, turned it or opened a valve
 * while the rig had never sent feedback. Exit status 2 on a usage or
 * configuration error.
 */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <pty.h>
#include <sched.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "rt_config.h"
#include "rt_slcan.h"
#include "svsdp_dbc.h"
#include "svsdp_plant.h"

enum { FB_DRIVE = 1, FB_PRESSURES = 2, FB_POSITION = 4, FB_ALL = 7 };

typedef struct {
    int fd, slave;
    rt_slcan_rx_t rx;
    rt_io_counters_t counters;
    svsdp_plant_model_t model;
    svsdp_plant_state_t state;
    int substeps;
    double step_s;
    double load_N;
    /* the last commands */
    int enable;
    double speed_ref, valve_a, valve_b, hold_a, hold_b;
    int runtime_state, runtime_faults;
    /* injections */
    unsigned feedback;      /* FB_* frames sent */
    int freeze;             /* position frozen at frozen_x */
    double frozen_x;
    double pressure_a;      /* NaN: the plant's */
    int drive_fault, power_stage_off;
    int pending_effect;     /* an injection waits for the next DriveCommand */
    int watching_safe;      /* after the effect: waiting for Enable = 0 */
    int64_t safe_ns;        /* that DriveCommand's arrival, until its cycle's ValveCommand is in */
    int64_t command_ns;     /* arrival of the last DriveCommand */
    long frames_since_effect;
    /* counters */
    long drive_commands, valve_commands, hold_commands, status_frames, feedback_sent;
    int talked;             /* feedback was ever sent */
    long blind_enable, blind_speed, blind_valve;
    double blind_max_speed;
    long write_errors;
} rig_t;

static int64_t mono_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void emit(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void emit(const char *fmt, ...) {
    va_list args;
    va_start(args, fmt);
    vprintf(fmt, args);
    va_end(args);
    putchar('\n');
    fflush(stdout);
}

static void write_all(rig_t *r, const char *buf, size_t n) {
    while (n > 0) {
        ssize_t w = write(r->fd, buf, n);
        if (w > 0) {
            buf += w;
            n -= (size_t)w;
        } else if (w < 0 && (errno == EAGAIN || errno == EINTR)) {
            struct pollfd p = {.fd = r->fd, .events = POLLOUT};
            (void)poll(&p, 1, 10);
        } else {
            r->write_errors++;
            return;
        }
    }
}

static void send_frame(rig_t *r, uint32_t id, const uint8_t *data, int len) {
    rt_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.dlc = (uint8_t)len;
    memcpy(f.data, data, (size_t)len);
    char line[RT_SLCAN_FRAME_LINE_MAX];
    const size_t n = rt_slcan_format_frame(&f, line, sizeof line);
    if (n > 0) {
        write_all(r, line, n);
    }
}

static double clampd(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

static void send_feedback(rig_t *r) {
    const svsdp_plant_outputs_t *o = &r->state.out;
    uint8_t data[8];
    if (r->feedback & FB_DRIVE) {
        struct svsdp_dbc_drive_feedback_t m;
        svsdp_dbc_drive_feedback_init(&m);
        m.speed = svsdp_dbc_drive_feedback_speed_encode(clampd(o->wm_radps, -320.0, 320.0));
        m.torque = svsdp_dbc_drive_feedback_torque_encode(clampd(o->motor_torque_Nm, -100.0, 100.0));
        const unsigned status = (r->enable && !r->power_stage_off ? 1u : 0u) | (r->drive_fault ? 2u : 0u) |
                                (o->drive_limited ? 4u : 0u);
        m.status = svsdp_dbc_drive_feedback_status_encode((double)status);
        send_frame(r, SVSDP_DBC_DRIVE_FEEDBACK_FRAME_ID, data, svsdp_dbc_drive_feedback_pack(data, &m, sizeof data));
    }
    if (r->feedback & FB_PRESSURES) {
        struct svsdp_dbc_chamber_pressures_t m;
        svsdp_dbc_chamber_pressures_init(&m);
        const double pa = isnan(r->pressure_a) ? o->pA_Pa : r->pressure_a;
        m.pressure_a = svsdp_dbc_chamber_pressures_pressure_a_encode(clampd(pa, -1e5, 400e5));
        m.pressure_b = svsdp_dbc_chamber_pressures_pressure_b_encode(clampd(o->pB_Pa, -1e5, 400e5));
        send_frame(r, SVSDP_DBC_CHAMBER_PRESSURES_FRAME_ID, data,
                   svsdp_dbc_chamber_pressures_pack(data, &m, sizeof data));
    }
    if (r->feedback & FB_POSITION) {
        struct svsdp_dbc_position_t m;
        svsdp_dbc_position_init(&m);
        /* round to the 1 um LSB, as a sensor would */
        const double x = clampd(r->freeze ? r->frozen_x : o->x_m, 0.0, 1.0);
        m.position = svsdp_dbc_position_position_encode(x + 0.5e-6);
        send_frame(r, SVSDP_DBC_POSITION_FRAME_ID, data, svsdp_dbc_position_pack(data, &m, sizeof data));
    }
    if (r->feedback) {
        r->talked = 1;
        r->feedback_sent++;
    }
}

static void step_plant(rig_t *r) {
    const svsdp_plant_inputs_t u = {r->enable ? r->speed_ref : 0.0, r->valve_a, r->valve_b, r->load_N, r->hold_a,
                                    r->hold_b};
    if (svsdp_plant_advance(&r->model, &r->state, &u, r->substeps, r->step_s) != SVSDP_PLANT_OK) {
        emit("{\"event\": \"plant_error\", \"t_s\": %.6f}", r->state.t_s);
    }
}

static void on_drive_command(rig_t *r, const rt_can_frame_t *f) {
    struct svsdp_dbc_drive_command_t m;
    if (svsdp_dbc_drive_command_unpack(&m, f->data, f->dlc) != 0) {
        return;
    }
    const int64_t t = mono_ns();
    r->drive_commands++;
    r->enable = (int)svsdp_dbc_drive_command_enable_decode(m.enable) != 0;
    r->speed_ref = svsdp_dbc_drive_command_speed_ref_decode(m.speed_ref);
    if (!r->talked) {
        r->blind_enable += r->enable;
        r->blind_speed += r->speed_ref != 0.0;
        r->blind_valve += r->valve_a != 0.0 || r->valve_b != 0.0;
        r->blind_max_speed = fmax(r->blind_max_speed, fabs(r->speed_ref));
    }
    if (r->watching_safe) {
        r->frames_since_effect++;
        if (!r->enable) {
            r->watching_safe = 0;
            r->safe_ns = t; /* reported with the same cycle's ValveCommand */
        }
    }
    r->command_ns = t;
}

/* The cycle's ValveCommand follows its DriveCommand: the plant takes both
 * for one period, then the sensors answer. */
static void end_of_cycle(rig_t *r) {
    step_plant(r);
    if (r->pending_effect) {
        r->pending_effect = 0;
        r->watching_safe = 1;
        r->frames_since_effect = 0;
        if (r->freeze && isnan(r->frozen_x)) {
            r->frozen_x = r->state.out.x_m;
        }
        emit("{\"event\": \"effect\", \"t_ns\": %lld, \"x_m\": %.6f, \"enable\": %d}", (long long)r->command_ns,
             r->state.out.x_m, r->enable);
    }
    send_feedback(r);
}

static void on_frame(void *user, const rt_can_frame_t *f) {
    rig_t *r = user;
    switch (f->id) {
    case SVSDP_DBC_DRIVE_COMMAND_FRAME_ID:
        on_drive_command(r, f);
        break;
    case SVSDP_DBC_VALVE_COMMAND_FRAME_ID: {
        struct svsdp_dbc_valve_command_t m;
        if (svsdp_dbc_valve_command_unpack(&m, f->data, f->dlc) == 0) {
            r->valve_commands++;
            r->valve_a = svsdp_dbc_valve_command_valve_a_decode(m.valve_a);
            r->valve_b = svsdp_dbc_valve_command_valve_b_decode(m.valve_b);
            end_of_cycle(r);
            if (r->safe_ns != 0) {
                emit("{\"event\": \"safe\", \"t_ns\": %lld, \"frames\": %ld, \"speed_ref\": %.4f, "
                     "\"valve_a\": %.4f, \"valve_b\": %.4f}",
                     (long long)r->safe_ns, r->frames_since_effect, r->speed_ref, r->valve_a, r->valve_b);
                r->safe_ns = 0;
            }
        }
        break;
    }
    case SVSDP_DBC_HOLD_VALVE_COMMAND_FRAME_ID: {
        struct svsdp_dbc_hold_valve_command_t m;
        if (svsdp_dbc_hold_valve_command_unpack(&m, f->data, f->dlc) == 0) {
            r->hold_commands++;
            r->hold_a = svsdp_dbc_hold_valve_command_hold_valve_a_decode(m.hold_valve_a);
            r->hold_b = svsdp_dbc_hold_valve_command_hold_valve_b_decode(m.hold_valve_b);
        }
        break;
    }
    case SVSDP_DBC_RUNTIME_STATUS_FRAME_ID: {
        struct svsdp_dbc_runtime_status_t m;
        if (svsdp_dbc_runtime_status_unpack(&m, f->data, f->dlc) == 0) {
            r->status_frames++;
            r->runtime_state = (int)svsdp_dbc_runtime_status_state_decode(m.state);
            r->runtime_faults = (int)svsdp_dbc_runtime_status_faults_decode(m.faults);
        }
        break;
    }
    default:
        break;
    }
}

static void report(const rig_t *r) {
    const svsdp_plant_outputs_t *o = &r->state.out;
    emit("{\"event\": \"report\", \"drive_commands\": %ld, \"valve_commands\": %ld, \"hold_commands\": %ld, "
         "\"status_frames\": %ld, \"feedback_sent\": %ld, \"rx_frames\": %llu, \"malformed\": %llu, "
         "\"write_errors\": %ld, \"enable\": %d, \"speed_ref\": %.4f, \"valve_a\": %.6f, \"valve_b\": %.6f, "
         "\"hold_a\": %.6f, \"hold_b\": %.6f, \"runtime_state\": %d, \"runtime_faults\": %d, \"t_s\": %.6f, "
         "\"x_m\": %.9f, \"xdot_mps\": %.9f, \"pA_Pa\": %.3f, \"pB_Pa\": %.3f, \"wm_radps\": %.6f, "
         "\"q_rva_m3ps\": %.6e, \"q_rvb_m3ps\": %.6e, \"blind_enable\": %ld, \"blind_speed\": %ld, "
         "\"blind_valve\": %ld, \"blind_max_speed\": %.4f}",
         r->drive_commands, r->valve_commands, r->hold_commands, r->status_frames, r->feedback_sent,
         (unsigned long long)r->counters.rx_frames, (unsigned long long)r->counters.malformed, r->write_errors,
         r->enable, r->speed_ref, r->valve_a, r->valve_b, r->hold_a, r->hold_b, r->runtime_state,
         r->runtime_faults, o->t_s, o->x_m, o->xdot_mps, o->pA_Pa, o->pB_Pa, o->wm_radps, o->q_rva_m3ps,
         o->q_rvb_m3ps, r->blind_enable, r->blind_speed, r->blind_valve, r->blind_max_speed);
}

static void inject(rig_t *r, const char *what) {
    r->pending_effect = 1;
    emit("{\"event\": \"inject\", \"what\": \"%s\", \"t_ns\": %lld}", what, (long long)mono_ns());
}

/* One stdin command; 0 to quit. */
static int command(rig_t *r, char *line) {
    char word[32] = "", arg[64] = "";
    const int n = sscanf(line, "%31s %63s", word, arg);
    if (n < 1) {
        return 1;
    }
    if (strcmp(word, "quit") == 0) {
        return 0;
    } else if (strcmp(word, "report") == 0) {
        report(r);
    } else if (strcmp(word, "talk") == 0) {
        r->feedback = FB_ALL;
        inject(r, "talk");
    } else if (strcmp(word, "silent") == 0) {
        r->feedback = 0;
        inject(r, "silent");
    } else if (strcmp(word, "drop") == 0 && n == 2) {
        const unsigned bit = strcmp(arg, "drive") == 0 ? FB_DRIVE
                             : strcmp(arg, "pressures") == 0 ? FB_PRESSURES
                             : strcmp(arg, "position") == 0 ? FB_POSITION : 0u;
        if (bit == 0) {
            emit("{\"event\": \"error\", \"what\": \"drop: drive, pressures or position\"}");
            return 1;
        }
        r->feedback &= ~bit;
        inject(r, "drop");
    } else if (strcmp(word, "freeze") == 0 && strcmp(arg, "position") == 0) {
        r->freeze = 1;
        r->frozen_x = NAN; /* the position when it takes effect */
        inject(r, "freeze");
    } else if (strcmp(word, "pressure_a") == 0 && n == 2) {
        r->pressure_a = atof(arg);
        inject(r, "pressure_a");
    } else if (strcmp(word, "drive_fault") == 0 && n == 2) {
        r->drive_fault = atoi(arg) != 0;
        inject(r, "drive_fault");
    } else if (strcmp(word, "power_stage") == 0 && n == 2) {
        r->power_stage_off = atoi(arg) == 0;
        inject(r, "power_stage");
    } else if (strcmp(word, "garbage") == 0 && n == 2) {
        static const char noise[] = "xyz?!G#\r~~~~~~~~\n";
        long left = atol(arg);
        inject(r, "garbage");
        while (left > 0) {
            const size_t k = (size_t)(left < (long)(sizeof noise - 1) ? left : (long)(sizeof noise - 1));
            write_all(r, noise, k);
            left -= (long)k;
        }
    } else if (strcmp(word, "watch") == 0) {
        inject(r, "watch");
    } else if (strcmp(word, "raw") == 0 && n == 2) {
        write_all(r, arg, strlen(arg));
        write_all(r, "\r", 1);
        emit("{\"event\": \"raw\"}");
    } else if (strcmp(word, "load") == 0 && n == 2) {
        r->load_N = atof(arg);
        emit("{\"event\": \"load\", \"load_force_N\": %.3f}", r->load_N);
    } else if (strcmp(word, "clear") == 0) {
        r->feedback = FB_ALL;
        r->freeze = 0;
        r->pressure_a = NAN;
        r->drive_fault = 0;
        r->power_stage_off = 0;
        r->watching_safe = 0;
        emit("{\"event\": \"clear\"}");
    } else {
        emit("{\"event\": \"error\", \"what\": \"unknown command\"}");
    }
    return 1;
}

static int usage(const char *why) {
    fprintf(stderr, "slcan_rig: %s\nusage: slcan_rig --config RUNTIME.yaml [--silent] [--priority N] "
                    "[--cpu N] [--x0 M] [--pa PA] [--pb PA]\n", why);
    return 2;
}

int main(int argc, char **argv) {
    static rt_config_t cfg;
    static rig_t r;
    const char *config_path = NULL;
    int silent = 0, priority = 70, cpu = -1;
    double x0 = NAN, pa0 = NAN, pb0 = NAN;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--silent") == 0) {
            silent = 1;
        } else if (i + 1 >= argc) {
            return usage("an option without its value");
        } else if (strcmp(a, "--config") == 0) {
            config_path = argv[++i];
        } else if (strcmp(a, "--priority") == 0) {
            priority = atoi(argv[++i]);
        } else if (strcmp(a, "--cpu") == 0) {
            cpu = atoi(argv[++i]);
        } else if (strcmp(a, "--x0") == 0) {
            x0 = atof(argv[++i]);
        } else if (strcmp(a, "--pa") == 0) {
            pa0 = atof(argv[++i]);
        } else if (strcmp(a, "--pb") == 0) {
            pb0 = atof(argv[++i]);
        } else {
            return usage(a);
        }
    }
    if (config_path == NULL) {
        return usage("--config is required");
    }
    char err[512];
    if (rt_config_load(config_path, &cfg, err, sizeof err) != 0) {
        fprintf(stderr, "slcan_rig: %s\n", err);
        return 2;
    }
    if (svsdp_plant_create(&r.model, &cfg.plant, err, sizeof err) != SVSDP_PLANT_OK) {
        fprintf(stderr, "slcan_rig: %s\n", err);
        return 2;
    }
    r.step_s = cfg.plant.integration_step_s;
    r.substeps = (int)lround(cfg.period_s / r.step_s);
    if (r.substeps < 1) {
        return usage("cycle.period shorter than the plant step");
    }
    if (svsdp_plant_reset(&r.model, &r.state, isnan(x0) ? cfg.sim_x0_m : x0, isnan(pa0) ? cfg.sim_pA0_Pa : pa0,
                          isnan(pb0) ? cfg.sim_pB0_Pa : pb0) != SVSDP_PLANT_OK) {
        return usage("initial state refused by the plant");
    }
    r.load_N = cfg.sim_load_force_N;
    r.hold_a = r.hold_b = 1.0; /* open until the first HoldValveCommand (as a drive without PVLH valves) */
    r.pressure_a = NAN;
    r.frozen_x = NAN;
    r.feedback = silent ? 0u : (unsigned)FB_ALL;
    rt_slcan_rx_init(&r.rx);

    /* real time when allowed: lock-step answers must not wait for a CPU */
    (void)mlockall(MCL_CURRENT | MCL_FUTURE);
    if (priority > 0) {
        struct sched_param sp = {.sched_priority = priority};
        (void)sched_setscheduler(0, SCHED_FIFO, &sp);
    }
    if (cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(cpu, &set);
        (void)sched_setaffinity(0, sizeof set, &set);
    }

    char path[256];
    if (openpty(&r.fd, &r.slave, path, NULL, NULL) != 0) {
        fprintf(stderr, "slcan_rig: openpty: %s\n", strerror(errno));
        return 2;
    }
    struct termios t;
    if (tcgetattr(r.slave, &t) == 0) {
        cfmakeraw(&t);
        (void)tcsetattr(r.slave, TCSANOW, &t);
    }
    (void)fcntl(r.fd, F_SETFL, fcntl(r.fd, F_GETFL) | O_NONBLOCK);
    emit("{\"event\": \"ready\", \"pty\": \"%s\", \"period_s\": %.9g, \"x_m\": %.6f}", path, cfg.period_s,
         r.state.out.x_m);

    char in_line[256];
    size_t in_len = 0;
    for (;;) {
        struct pollfd p[2] = {{.fd = r.fd, .events = POLLIN}, {.fd = STDIN_FILENO, .events = POLLIN}};
        if (poll(p, 2, 100) < 0 && errno != EINTR) {
            break;
        }
        if (p[0].revents & POLLIN) {
            char buf[4096];
            ssize_t n;
            while ((n = read(r.fd, buf, sizeof buf)) > 0) {
                rt_slcan_rx_feed(&r.rx, buf, (size_t)n, on_frame, &r, &r.counters);
            }
        }
        if (p[1].revents & (POLLIN | POLLHUP)) {
            char c;
            ssize_t n = read(STDIN_FILENO, &c, 1);
            if (n <= 0) {
                break; /* EOF: the test has gone */
            }
            if (c == '\n' || in_len + 1 == sizeof in_line) {
                in_line[in_len] = '\0';
                in_len = 0;
                if (!command(&r, in_line)) {
                    break;
                }
            } else {
                in_line[in_len++] = c;
            }
        }
    }
    report(&r);
    close(r.fd);
    close(r.slave);
    return 0;
}
