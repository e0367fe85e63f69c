/*
 * rt_io_slcan.c - the "slcan" I/O driver: the DBC frames (rt_can_frames)
 * over a serial-line CAN adapter (rt_slcan). --io slcan:DEV[@BAUD].
 *
 * Receiving runs in a reader thread of its own, not in the cycle: on Linux a
 * non-blocking read() of a tty may wait for the kernel's buffer worker
 * (n_tty_read flushes the pending flip buffer, and that worker runs at
 * normal priority), which inside a SCHED_FIFO cycle is a blocking call and a
 * priority inversion. The reader (SCHED_FIFO one below the cycle when
 * allowed, off the cycle's CPU when it has one) waits in poll(), parses the
 * lines and queues the frames; the
 * cycle takes every queued frame without a system call (rt_spsc.h) and
 * decodes it. Sending stays in the cycle: a tty write only queues.
 */
#include <errno.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rt_can_frames.h"
#include "rt_io.h"
#include "rt_slcan.h"
#include "rt_spsc.h"

/* Bytes the reader reads per wake-up at most: everything that has arrived,
 * up to 64 KiB (the kernel's tty buffer). A full 1 Mbit/s bus is at most
 * ~250 bytes/ms of SLCAN lines, so noise on the line is read and counted at
 * once and cannot delay the frames behind it. */
#define RT_IO_SLCAN_RX_BUDGET 65536
/* Frames queued for the cycle: 50 ms of a full bus (1 Mbit/s, ~20 frames/ms). */
#define RX_QUEUE 1024
#define READER_POLL_MS 50

RT_SPSC_DEFINE(rt_slcan_rxq, rt_can_frame_t, RX_QUEUE);

/* Counters the reader thread writes (one writer, relaxed loads elsewhere). */
typedef struct {
    atomic_uint_least64_t rx_frames, malformed, overflow, tx_errors;
} reader_counters_t;

typedef struct {
    rt_slcan_rxq_t queue;          /* first: cache-line aligned members */
    rt_slcan_t link;
    rt_can_map_t map;
    rt_io_counters_t counters;     /* the cycle's: decoding and sending */
    reader_counters_t reader;
    rt_io_counters_t reader_local; /* the reader's running counts, published into `reader` */
    pthread_t thread;
    int thread_started;
    atomic_bool stop;
} slcan_ctx_t;

static void queue_frame(void *user, const rt_can_frame_t *f)
{
    slcan_ctx_t *x = user;
    if (rt_slcan_rxq_push(&x->queue, f) != 0)
        x->reader_local.overflow++; /* the cycle has not taken 50 ms of frames */
}

static void publish(slcan_ctx_t *x)
{
    atomic_store_explicit(&x->reader.rx_frames, x->reader_local.rx_frames, memory_order_relaxed);
    atomic_store_explicit(&x->reader.malformed, x->reader_local.malformed, memory_order_relaxed);
    atomic_store_explicit(&x->reader.overflow, x->reader_local.overflow, memory_order_relaxed);
    atomic_store_explicit(&x->reader.tx_errors, x->reader_local.tx_errors, memory_order_relaxed);
}

static void *reader_main(void *arg)
{
    slcan_ctx_t *x = arg;
    while (!atomic_load_explicit(&x->stop, memory_order_acquire)) {
        struct pollfd p = {.fd = x->link.fd, .events = POLLIN};
        const int n = poll(&p, 1, READER_POLL_MS);
        if (n > 0 && (p.revents & (POLLIN | POLLHUP | POLLERR))) {
            rt_slcan_poll(&x->link, RT_IO_SLCAN_RX_BUDGET, queue_frame, x, &x->reader_local);
            publish(x);
            if (p.revents & (POLLHUP | POLLERR) && !(p.revents & POLLIN)) {
                struct timespec pause = {0, 10 * 1000000}; /* the other end went away: do not spin */
                nanosleep(&pause, NULL);
            }
        }
    }
    return NULL;
}

/* The reader one priority below the cycle when the system allows it, and
 * off the cycle's CPU when the cycle has one: its wake-ups (one per write
 * of the peer) then cost the cycle nothing. */
static void reader_placement(pthread_t thread, int cycle_priority, int cycle_cpu)
{
    if (cycle_priority > 1) {
        struct sched_param sp = {.sched_priority = cycle_priority - 1};
        (void)pthread_setschedparam(thread, SCHED_FIFO, &sp);
    }
    if (cycle_cpu >= 0) {
        cpu_set_t set;
        if (pthread_getaffinity_np(thread, sizeof set, &set) == 0 && CPU_COUNT(&set) > 1) {
            CPU_CLR(cycle_cpu, &set);
            (void)pthread_setaffinity_np(thread, sizeof set, &set);
        }
    }
}

static int slcan_open(void **ctx, const rt_config_t *cfg, const char *device, char *err, size_t err_size)
{
    *ctx = NULL;
    const size_t size = (sizeof(slcan_ctx_t) + RT_SPSC_CACHE_LINE - 1) / RT_SPSC_CACHE_LINE * RT_SPSC_CACHE_LINE;
    slcan_ctx_t *x = aligned_alloc(RT_SPSC_CACHE_LINE, size);
    if (x == NULL) {
        snprintf(err, err_size, "slcan: out of memory");
        return -1;
    }
    memset(x, 0, sizeof *x);
    rt_slcan_rxq_init(&x->queue);
    atomic_init(&x->stop, false);
    if (rt_can_map_init(&x->map, cfg, err, err_size) != 0 ||
        rt_slcan_open(&x->link, device, cfg->can_bitrate_bps, err, err_size) != 0) {
        free(x);
        return -1;
    }
    const int e = pthread_create(&x->thread, NULL, reader_main, x);
    if (e != 0) {
        snprintf(err, err_size, "slcan: cannot start the reader thread: %s", strerror(e));
        rt_slcan_close(&x->link);
        free(x);
        return -1;
    }
    x->thread_started = 1;
    reader_placement(x->thread, cfg->sched_priority, cfg->cpu);
    *ctx = x;
    return 0;
}

static void slcan_read_inputs(void *ctx, int64_t now_ns, rt_inputs_t *in)
{
    slcan_ctx_t *x = ctx;
    rt_can_frame_t f;
    /* what the reader queued before this cycle (at most the queue: no loop without bound) */
    for (size_t i = 0; i < RX_QUEUE && rt_slcan_rxq_pop(&x->queue, &f); i++)
        (void)rt_can_decode_frame(&x->map, &f, now_ns, in, &x->counters);
    rt_can_update_stale(&x->map, now_ns, in, &x->counters);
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
    out->rx_frames += atomic_load_explicit(&x->reader.rx_frames, memory_order_relaxed);
    out->malformed += atomic_load_explicit(&x->reader.malformed, memory_order_relaxed);
    out->overflow += atomic_load_explicit(&x->reader.overflow, memory_order_relaxed);
    out->tx_errors += atomic_load_explicit(&x->reader.tx_errors, memory_order_relaxed);
}

static void slcan_close(void *ctx)
{
    slcan_ctx_t *x = ctx;
    if (x == NULL)
        return;
    if (x->thread_started) {
        atomic_store_explicit(&x->stop, true, memory_order_release);
        pthread_join(x->thread, NULL);
    }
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
