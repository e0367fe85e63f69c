/*
 * rt_io_slcan.c - the "slcan" I/O driver: the DBC frames (rt_can_frames)
 * over a serial-line CAN adapter (rt_slcan). --io slcan:DEV[@BAUD].
 */
#include <stdio.h>
#include <stdlib.h>

#include "rt_can_frames.h"
#include "rt_io.h"
#include "rt_slcan.h"

/* Bytes read per cycle at most: everything that has arrived, up to 64 KiB
 * (the kernel's tty buffer). A full 1 Mbit/s bus is at most ~250 bytes/ms
 * of SLCAN lines, so whatever else a line carries (noise, a flood) is read
 * and counted in the same cycle as the frames behind it and cannot delay
 * them by cycles; parsing 64 KiB costs ~0.1 ms. */
#define RT_IO_SLCAN_RX_BUDGET 65536

typedef struct {
    rt_slcan_t link;
    rt_can_map_t map;
    rt_io_counters_t counters;
    rt_inputs_t *in;               /* during read_inputs */
    int64_t now_ns;
} slcan_ctx_t;

static void on_frame(void *user, const rt_can_frame_t *f)
{
    slcan_ctx_t *x = user;
    (void)rt_can_decode_frame(&x->map, f, x->now_ns, x->in, &x->counters);
}

static int slcan_open(void **ctx, const rt_config_t *cfg, const char *device, char *err, size_t err_size)
{
    *ctx = NULL;
    slcan_ctx_t *x = calloc(1, sizeof *x);
    if (x == NULL) {
        snprintf(err, err_size, "slcan: out of memory");
        return -1;
    }
    if (rt_can_map_init(&x->map, cfg, err, err_size) != 0 ||
        rt_slcan_open(&x->link, device, cfg->can_bitrate_bps, err, err_size) != 0) {
        free(x);
        return -1;
    }
    *ctx = x;
    return 0;
}

static void slcan_read_inputs(void *ctx, int64_t now_ns, rt_inputs_t *in)
{
    slcan_ctx_t *x = ctx;
    x->in = in;
    x->now_ns = now_ns;
    rt_slcan_poll(&x->link, RT_IO_SLCAN_RX_BUDGET, on_frame, x, &x->counters);
    rt_can_update_stale(&x->map, now_ns, in, &x->counters);
    x->in = NULL;
}

static void slcan_write_outputs(void *ctx, int64_t now_ns, const rt_outputs_t *out)
{
    slcan_ctx_t *x = ctx;
    rt_can_frame_t frames[RT_CAN_TX_MAX];
    (void)now_ns;
    size_t n = rt_can_encode_outputs(&x->map, out, frames, &x->counters);
    (void)rt_slcan_send(&x->link, frames, n, &x->counters);
}

static void slcan_counters(void *ctx, rt_io_counters_t *out)
{
    const slcan_ctx_t *x = ctx;
    *out = x->counters;
}

static void slcan_close(void *ctx)
{
    slcan_ctx_t *x = ctx;
    if (x == NULL)
        return;
    rt_slcan_close(&x->link);
    free(x);
}

const rt_io_driver_t rt_io_slcan = {
    .name = "slcan",
    .open = slcan_open,
    .read_inputs = slcan_read_inputs,
    .write_outputs = slcan_write_outputs,
    .counters = slcan_counters,
    .close = slcan_close,
};
