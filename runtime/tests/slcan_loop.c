/*
 * slcan_loop.c - a stand-in runtime for the CAN end-to-end tests
 * (tests/test_can_slcan.py): the real slcan driver (rt_io_slcan, i.e.
 * rt_slcan + rt_can_frames + the code cantools generates from the DBC) in a
 * fixed-period loop, with an "echo controller" so that a test can see what
 * the driver decoded in what it sends back:
 *
 *   enable       = no input stale
 *   wm_ref_radps = measured speed wm_radps         (DriveCommand.SpeedRef)
 *   valve_a_cmd  = position x_m                    (ValveCommand.ValveA)
 *   valve_b_cmd  = pA_Pa / 400e5, clamped to [0,1] (ValveCommand.ValveB)
 *   state        = 5 (FAULT) when an input is stale, else 2 (READY)
 *   faults       = stale bits << 8
 *   cycle        = the loop count                  (RuntimeStatus.Cycle)
 *
 * Usage: slcan_loop [slcan:]PATH|socketcan:IF [PERIOD_S [TIMEOUT_PERIODS [BITRATE]]]
 * stdin: 'c' prints the counters as one JSON line on stdout, 'q' (or EOF)
 * prints them and exits. Exit 2 when the driver does not open (message on
 * stderr).
 */
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "rt_io.h"

static void print_counters(const rt_io_driver_t *drv, void *ctx, unsigned stale, uint32_t cycle)
{
    rt_io_counters_t c;
    drv->counters(ctx, &c);
    printf("{\"rx_frames\": %llu, \"tx_frames\": %llu, \"unknown_id\": %llu, \"wrong_dlc\": %llu, "
           "\"out_of_range\": %llu, \"malformed\": %llu, \"overflow\": %llu, \"tx_errors\": %llu, "
           "\"timeouts\": %llu, \"stale\": %u, \"cycle\": %lu}\n",
           (unsigned long long)c.rx_frames, (unsigned long long)c.tx_frames,
           (unsigned long long)c.unknown_id, (unsigned long long)c.wrong_dlc,
           (unsigned long long)c.out_of_range, (unsigned long long)c.malformed,
           (unsigned long long)c.overflow, (unsigned long long)c.tx_errors,
           (unsigned long long)c.timeouts, stale, (unsigned long)cycle);
    fflush(stdout);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s DEVICE [PERIOD_S [TIMEOUT_PERIODS [BITRATE]]]\n", argv[0]);
        return 2;
    }
    static rt_config_t cfg;
    cfg.period_s = argc > 2 ? atof(argv[2]) : 1e-3;
    cfg.input_timeout_periods = argc > 3 ? atoi(argv[3]) : 3;
    cfg.can_bitrate_bps = argc > 4 ? atoi(argv[4]) : 1000000;
    /* DEVICE: "socketcan:IF", "slcan:PATH" or a PATH */
    const rt_io_driver_t *drv = &rt_io_slcan;
    const char *device = argv[1];
    if (strncmp(device, "socketcan:", 10) == 0) {
        drv = &rt_io_socketcan;
        device += 10;
    } else if (strncmp(device, "slcan:", 6) == 0) {
        device += 6;
    }

    void *ctx = NULL;
    char err[256];
    if (drv->open(&ctx, &cfg, device, err, sizeof err) != 0) {
        fprintf(stderr, "%s\n", err);
        return 2;
    }
    fprintf(stderr, "slcan_loop: %s open, period %g s\n", argv[1], cfg.period_s);

    rt_inputs_t in;
    memset(&in, 0, sizeof in);
    const int64_t period_ns = (int64_t)(cfg.period_s * 1e9);
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    for (uint32_t cycle = 0;; cycle++) {
        struct timespec now;
        clock_gettime(CLOCK_MONOTONIC, &now);
        const int64_t now_ns = (int64_t)now.tv_sec * 1000000000LL + now.tv_nsec;
        drv->read_inputs(ctx, now_ns, &in);

        rt_outputs_t out;
        memset(&out, 0, sizeof out);
        out.enable = in.stale == 0;
        out.wm_ref_radps = in.wm_radps;
        out.valve_a_cmd = in.x_m;
        double vb = in.pA_Pa / 400e5;
        out.valve_b_cmd = vb < 0.0 ? 0.0 : (vb > 1.0 ? 1.0 : vb);
        out.state = in.stale ? 5 : 2;
        out.faults = in.stale << 8;
        out.cycle = cycle;
        drv->write_outputs(ctx, now_ns, &out);

        /* the test's commands (not part of a real cycle) */
        struct pollfd p = {.fd = 0, .events = POLLIN};
        if (poll(&p, 1, 0) > 0) {
            char cmd[64];
            ssize_t r = read(0, cmd, sizeof cmd);
            int quit = r <= 0;
            for (ssize_t i = 0; i < r; i++) {
                if (cmd[i] == 'c')
                    print_counters(drv, ctx, in.stale, cycle);
                if (cmd[i] == 'q')
                    quit = 1;
            }
            if (quit) {
                print_counters(drv, ctx, in.stale, cycle);
                break;
            }
        }

        next.tv_nsec += period_ns;
        while (next.tv_nsec >= 1000000000L) {
            next.tv_nsec -= 1000000000L;
            next.tv_sec++;
        }
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL) == EINTR) {
        }
    }
    drv->close(ctx);
    return 0;
}
