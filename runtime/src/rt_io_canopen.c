/*
 * rt_io_canopen.c - the "canopen" I/O driver: the CANopen master core
 * (runtime/canopen, co.h) on the node set of configs/canopen.yaml
 * (rt_canopen_config.h) over SLCAN or SocketCAN.
 *
 *   --io canopen:slcan:DEVICE[@BAUD]   --io canopen:socketcan:IFACE
 *   --canopen FILE                      (default configs/canopen.yaml)
 *
 * Start-up, a state machine advanced by the cycle (read_inputs takes the
 * frames, write_outputs sends what the phase wants), never blocking:
 *   RESET   NMT reset communication to all nodes;
 *   BOOT    wait for every node's boot-up, at most RT_CO_BOOT_TIMEOUT_S: a
 *           node missing then is a fault naming it (phase FAILED, nothing is
 *           ever enabled, the inputs stay stale);
 *   SDO     per node, in parallel across nodes, one transfer at a time:
 *           the node's configuration (rt_canopen_boot.h): 0x1017 heartbeat
 *           producer time; read 0x1000; every configured PDO's mapping
 *           written in CiA 301's order (or read back: pdo_mapping fixed, or
 *           a refused mapping write) with its transmission type and COB-ID;
 *           the PDOs it does not list set not valid; the drive's 0x6060 /
 *           0x6061 with the fallback mode. A fault
 *           (a refused SDO, a timeout RT_CO_SDO_TIMEOUT_US per response
 *           tried RT_CO_BOOT_RETRIES times more, a mapping read back that
 *           differs) names the node, the object, what was found and
 *           expected (phase FAILED);
 *   START   NMT start to all nodes;
 *   RUN     the cycle: every sync_period_cycles cycles the RPDOs, then the
 *           SYNC (the nodes apply the RPDOs and answer with their TPDOs).
 * In RUN the TPDOs are unpacked into rt_inputs_t with the DBC path's
 * freshness rules (rt_can_update_stale: stale before the first, or older
 * than (input_timeout_periods + sync_period_cycles) periods; held between
 * two; a node whose TPDO timed out while its heartbeat is fine is named in
 * the status); a node whose heartbeat times out or that is not operational makes
 * its inputs stale; an EMCY of the drive (code != 0) sets SVSDP_DRIVE_FAULT
 * until its error reset EMCY (code 0) or a completed fault reset; an EMCY
 * of a sensor node makes its inputs stale until its error reset. EMCYs are
 * counted per node, the last node and code are shown in the status.
 *
 * The CiA 402 power state machine (co_402_step) wants operation enabled
 * only while the controller's drive_enable is set, the network runs, every
 * node is operational and no input is stale; else it disables in order
 * (5 disable operation, then 6/8 shutdown: ready to switch on). The target
 * velocity is 0 unless the drive shows operation enabled. A drive in fault
 * (statusword) sets SVSDP_DRIVE_FAULT; a fault reset (15, the rising edge of
 * bit 7, co_402_step) is tried only after the controller's RESET_FAULT
 * (rt_outputs_t.reset_fault), for at most RT_CO_RESET_WINDOW_S.
 *
 * Receiving: SLCAN in a reader thread (as rt_io_slcan.c: a tty read may
 * block in the kernel) queueing frames for the cycle; SocketCAN with
 * recvmsg(MSG_DONTWAIT) in the cycle. Sending in the cycle (a write only
 * queues). No allocation after open.
 */
#include <errno.h>
#include <math.h>
#include <net/if.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/raw.h>

#include "co/co.h"
#include "rt_can_frames.h"
#include "rt_canopen_boot.h"
#include "rt_canopen_config.h"
#include "rt_io.h"
#include "rt_slcan.h"
#include "rt_spsc.h"

#define RT_CO_BOOT_TIMEOUT_S 2.0    /* every boot-up within this after the reset communication */
#define RT_CO_SDO_TIMEOUT_US 200000 /* per SDO response */
#define RT_CO_RESET_WINDOW_S 1.0    /* a RESET_FAULT lets the stepper try the fault reset this long */
#define RX_QUEUE 1024
#define RX_BUDGET 256               /* SocketCAN frames per cycle at most */
#define TX_MAX 24                   /* frames one cycle sends at most */
#define READER_POLL_MS 50

RT_SPSC_DEFINE(rt_co_rxq, rt_can_frame_t, RX_QUEUE);

typedef enum { PH_RESET = 0, PH_BOOT, PH_SDO, PH_START, PH_RUN, PH_FAILED } phase_t;
static const char *const phase_names[] = {"reset", "boot", "sdo", "start", "run", "failed"};

typedef struct {
    co_sdo_client_t sdo;
    co_hb_t hb;
    rt_co_boot_t boot;           /* its SDO configuration (phase SDO) */
    int configured;              /* boot done */
    uint32_t bootups_at_reset;
    unsigned inputs;             /* RT_STALE_* bits this node delivers */
    int emcy_active;             /* a sensor's EMCY since its last error reset */
    atomic_uint_least64_t emcy_count;
} node_t;

typedef struct {
    rt_co_rxq_t queue;           /* first: cache-line aligned members */
    rt_canopen_config_t co;
    int is_slcan;
    rt_slcan_t link;
    int fd;                      /* SocketCAN */
    pthread_t thread;
    int thread_started;
    atomic_bool stop;
    atomic_uint_least64_t reader_rx, reader_malformed, reader_overflow, reader_tx_errors;
    rt_io_counters_t reader_local;
    rt_io_counters_t counters;

    rt_can_map_t fresh;          /* freshness of the three inputs */
    rt_co_values_t values;
    node_t node[RT_CO_NODES];
    co_sync_t sync;
    co_402_t drive402;
    int mode;                    /* the mode of operation in use */
    phase_t phase;
    int64_t phase_ns;
    uint32_t run_cycles;
    int nmt_pending;             /* co_nmt_cmd_t to send in write_outputs, 0 none */
    int all_operational;
    unsigned last_stale;
    int drive_emcy;              /* drive EMCY since its error reset */
    int was_reset_request;
    int64_t reset_until_ns;
    int64_t period_ns;

    /* what the status shows (written by the cycle, read by the monitor) */
    atomic_int shown_phase;
    atomic_uint shown_missing;   /* node-role bits: no boot-up / heartbeat lost / not operational */
    atomic_uint shown_lost;
    atomic_uint shown_sdo_fail;  /* role + 1 of the node whose configuration failed, 0 none (release) */
    char fault_text[256];        /* its fault: written once before shown_sdo_fail */
    atomic_uint shown_pdos_written, shown_pdos_read_back, shown_pdos_disabled, shown_pdos_left_valid;
    atomic_uint shown_pdo_timeout; /* node-role bits: a TPDO older than the input timeout, heartbeat fine */
    atomic_uint shown_emcy_node, shown_emcy_code;
    atomic_int shown_402;
    atomic_int shown_mode;
} co_ctx_t;

/* ---------------------------------------------------------------- transport */

static void queue_frame(void *user, const rt_can_frame_t *f) {
    co_ctx_t *x = user;
    if (rt_co_rxq_push(&x->queue, f) != 0)
        x->reader_local.overflow++;
}

static void *reader_main(void *arg) {
    co_ctx_t *x = arg;
    while (!atomic_load_explicit(&x->stop, memory_order_acquire)) {
        struct pollfd p = {.fd = x->link.fd, .events = POLLIN};
        const int n = poll(&p, 1, READER_POLL_MS);
        if (n > 0 && (p.revents & (POLLIN | POLLHUP | POLLERR))) {
            rt_slcan_poll(&x->link, 65536, queue_frame, x, &x->reader_local);
            atomic_store_explicit(&x->reader_rx, x->reader_local.rx_frames, memory_order_relaxed);
            atomic_store_explicit(&x->reader_malformed, x->reader_local.malformed, memory_order_relaxed);
            atomic_store_explicit(&x->reader_overflow, x->reader_local.overflow, memory_order_relaxed);
            atomic_store_explicit(&x->reader_tx_errors, x->reader_local.tx_errors, memory_order_relaxed);
            if (p.revents & (POLLHUP | POLLERR) && !(p.revents & POLLIN)) {
                struct timespec pause = {0, 10 * 1000000};
                nanosleep(&pause, NULL);
            }
        }
    }
    return NULL;
}

static int socketcan_open_fd(const char *device, char *err, size_t err_size) {
    if (device[0] == '\0' || strlen(device) >= IFNAMSIZ) {
        snprintf(err, err_size, "canopen: socketcan: bad interface name '%s'", device);
        return -1;
    }
    const int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        snprintf(err, err_size, "canopen: socketcan: socket(AF_CAN) failed: %s", strerror(errno));
        return -1;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, device, strlen(device) + 1);
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    if (ioctl(fd, SIOCGIFINDEX, &ifr) != 0) {
        snprintf(err, err_size, "canopen: socketcan: no CAN interface '%s': %s", device, strerror(errno));
        close(fd);
        return -1;
    }
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) != 0) {
        snprintf(err, err_size, "canopen: socketcan: bind to '%s' failed: %s", device, strerror(errno));
        close(fd);
        return -1;
    }
    return fd;
}

/* One received frame, or 0 when none is waiting (never blocks). */
static int next_frame(co_ctx_t *x, rt_can_frame_t *f) {
    if (x->is_slcan)
        return rt_co_rxq_pop(&x->queue, f) ? 1 : 0;
    struct can_frame cf;
    for (;;) {
        const ssize_t r = recv(x->fd, &cf, sizeof cf, MSG_DONTWAIT);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0)
            return 0;
        if ((size_t)r != sizeof cf || cf.len > CAN_MAX_DLEN) {
            x->counters.malformed++;
            continue;
        }
        x->counters.rx_frames++;
        memset(f, 0, sizeof *f);
        f->id = cf.can_id;
        f->dlc = cf.len;
        memcpy(f->data, cf.data, cf.len);
        return 1;
    }
}

static void send_frames(co_ctx_t *x, const co_frame_t *frames, size_t n) {
    rt_can_frame_t out[TX_MAX];
    for (size_t i = 0; i < n; i++) {
        memset(&out[i], 0, sizeof out[i]);
        out[i].id = frames[i].id & RT_CAN_SFF_MASK;
        out[i].dlc = frames[i].len;
        memcpy(out[i].data, frames[i].data, frames[i].len);
    }
    if (x->is_slcan) {
        for (size_t i = 0; i < n; i += 8) /* rt_slcan_send writes at most 8 frames a call */
            (void)rt_slcan_send(&x->link, out + i, n - i < 8 ? n - i : 8, &x->counters);
        return;
    }
    for (size_t i = 0; i < n; i++) {
        struct can_frame cf;
        memset(&cf, 0, sizeof cf);
        cf.can_id = out[i].id;
        cf.len = out[i].dlc;
        memcpy(cf.data, out[i].data, out[i].dlc);
        if (write(x->fd, &cf, sizeof cf) == (ssize_t)sizeof cf)
            x->counters.tx_frames++;
        else
            x->counters.tx_errors++;
    }
}

/* ------------------------------------------------------------------ set-up */

static void plan_sdo(co_ctx_t *x) {
    for (int r = 0; r < RT_CO_NODES; r++) {
        const int drive = r == RT_CO_DRIVE;
        rt_co_boot_plan(&x->node[r].boot, &x->co.node[r], drive ? (int)x->co.mode : 0,
                        drive ? (int)x->co.mode_fallback : 0);
        x->node[r].configured = 0;
    }
}

static int co_open(void **ctx, const rt_config_t *cfg, const char *device, char *err, size_t err_size) {
    *ctx = NULL;
    const size_t size = (sizeof(co_ctx_t) + RT_SPSC_CACHE_LINE - 1) / RT_SPSC_CACHE_LINE * RT_SPSC_CACHE_LINE;
    co_ctx_t *x = aligned_alloc(RT_SPSC_CACHE_LINE, size);
    if (x == NULL) {
        snprintf(err, err_size, "canopen: out of memory");
        return -1;
    }
    memset(x, 0, sizeof *x);
    rt_co_rxq_init(&x->queue);
    atomic_init(&x->stop, false);
    x->fd = -1;
    const char *path = cfg->canopen_path[0] ? cfg->canopen_path : NULL;
    if (rt_canopen_config_load(path, cfg->period_s, &x->co, err, err_size) != 0)
        goto fail;
    if (rt_can_map_init_params(&x->fresh, cfg->period_s, cfg->input_timeout_periods + x->co.sync_period_cycles,
                               err, err_size) != 0)
        goto fail;
    x->period_ns = (int64_t)llround(cfg->period_s * 1e9);
    for (int r = 0; r < RT_CO_NODES; r++) {
        const rt_co_node_t *c = &x->co.node[r];
        if (co_sdo_client_init(&x->node[r].sdo, (uint8_t)c->node_id, RT_CO_SDO_TIMEOUT_US) != CO_OK ||
            co_hb_init(&x->node[r].hb, (uint8_t)c->node_id, (uint32_t)lround(c->hb_consumer_s * 1e6)) != CO_OK) {
            snprintf(err, err_size, "canopen: node %s: bad node ID %d", c->name, c->node_id);
            goto fail;
        }
    }
    x->node[RT_CO_DRIVE].inputs = RT_STALE_DRIVE;
    x->node[RT_CO_POSITION].inputs = RT_STALE_POSITION;
    x->node[RT_CO_IO].inputs = RT_STALE_PRESSURES;
    (void)co_sync_init(&x->sync, 0, 0);
    (void)co_402_init(&x->drive402, (uint32_t)lround(x->co.cia402_step_timeout_s * 1e6));
    x->mode = (int)x->co.mode;
    plan_sdo(x);
    x->phase = PH_RESET;
    x->nmt_pending = CO_NMT_RESET_COMMUNICATION;
    atomic_init(&x->shown_402, CO_402_UNKNOWN);
    atomic_init(&x->shown_mode, x->mode);

    if (strncmp(device, "slcan:", 6) == 0) {
        x->is_slcan = 1;
        if (rt_slcan_open(&x->link, device + 6, x->co.bitrate_bps, err, err_size) != 0)
            goto fail;
        const int e = pthread_create(&x->thread, NULL, reader_main, x);
        if (e != 0) {
            snprintf(err, err_size, "canopen: cannot start the reader thread: %s", strerror(e));
            rt_slcan_close(&x->link);
            goto fail;
        }
        x->thread_started = 1;
        if (cfg->sched_priority > 1) {
            struct sched_param sp = {.sched_priority = cfg->sched_priority - 1};
            (void)pthread_setschedparam(x->thread, SCHED_FIFO, &sp);
        }
    } else if (strncmp(device, "socketcan:", 10) == 0) {
        x->fd = socketcan_open_fd(device + 10, err, err_size);
        if (x->fd < 0)
            goto fail;
    } else {
        snprintf(err, err_size, "canopen: device '%.200s': expected slcan:DEVICE or socketcan:IFACE", device);
        goto fail;
    }
    const rt_co_bus_load_t b = rt_canopen_bus_load(&x->co, cfg->period_s);
    printf("canopen: %s: bus %d bit/s, SYNC every %d x %.10g s, bus_load %.6f of max %.10g "
           "(pdo %.1f bit/s, sync %.1f bit/s, heartbeat %.1f bit/s)\n",
           x->co.source_path, x->co.bitrate_bps, x->co.sync_period_cycles, cfg->period_s, b.load,
           x->co.bus_load_max, b.pdo_bps, b.sync_bps, b.heartbeat_bps);
    for (int r = 0; r < RT_CO_NODES; r++)
        printf("canopen: node %d %s CiA %d\n", x->co.node[r].node_id, x->co.node[r].name, x->co.node[r].profile);
    fflush(stdout);
    *ctx = x;
    return 0;
fail:
    free(x);
    return -1;
}

/* ------------------------------------------------------------------- cycle */

static void enter(co_ctx_t *x, phase_t p, int64_t now_ns) {
    x->phase = p;
    x->phase_ns = now_ns;
    atomic_store_explicit(&x->shown_phase, (int)p, memory_order_relaxed);
}

static void sdo_fail(co_ctx_t *x, int role, int64_t now_ns) {
    (void)rt_co_boot_fault_text(&x->node[role].boot, &x->co.node[role], x->fault_text, sizeof x->fault_text);
    atomic_store_explicit(&x->shown_sdo_fail, (unsigned)role + 1u, memory_order_release);
    enter(x, PH_FAILED, now_ns);
}

static void handle_emcy(co_ctx_t *x, const co_emcy_t *e) {
    for (int r = 0; r < RT_CO_NODES; r++) {
        node_t *n = &x->node[r];
        if (n->sdo.node_id != e->node_id)
            continue;
        if (e->error_code != 0) {
            atomic_fetch_add_explicit(&n->emcy_count, 1, memory_order_relaxed);
            atomic_store_explicit(&x->shown_emcy_node, e->node_id, memory_order_relaxed);
            atomic_store_explicit(&x->shown_emcy_code, e->error_code, memory_order_relaxed);
        }
        if (r == RT_CO_DRIVE)
            x->drive_emcy = e->error_code != 0;
        else
            n->emcy_active = e->error_code != 0;
    }
}

/* A TPDO of the run phase into the values and the freshness stamps. */
static void handle_pdo(co_ctx_t *x, const co_frame_t *f, int64_t now_ns) {
    for (int r = 0; r < RT_CO_NODES; r++) {
        const rt_co_node_t *c = &x->co.node[r];
        for (size_t p = 0; p < c->n_tpdo; p++) {
            if (c->tpdo[p].cob_id != f->id)
                continue;
            const co_pdo_map_t map = {c->tpdo[p].entries, c->tpdo[p].count};
            if (co_pdo_unpack(&map, f, &x->values) < 0) {
                x->counters.wrong_dlc++;
                return;
            }
            const unsigned carries = c->tpdo[p].carries;
            int inputs[3], k = 0;
            if (carries & (RT_CO_PV_STATUSWORD | RT_CO_PV_VELOCITY))
                inputs[k++] = RT_CAN_IN_DRIVE;
            if (carries & RT_CO_PV_POSITION)
                inputs[k++] = RT_CAN_IN_POSITION;
            if (carries & (RT_CO_PV_PRESSURE_A | RT_CO_PV_PRESSURE_B))
                inputs[k++] = RT_CAN_IN_PRESSURES;
            for (int i = 0; i < k; i++) {
                x->fresh.last_ns[inputs[i]] = now_ns;
                x->fresh.missed[inputs[i]] = 0;
                x->fresh.received |= 1u << inputs[i];
                x->fresh.timed_out &= ~(1u << inputs[i]);
            }
            return;
        }
    }
    x->counters.unknown_id++;
}

static void advance_sdo(co_ctx_t *x, int64_t now_ns, co_frame_t *tx, size_t *ntx) {
    const uint64_t now_us = (uint64_t)(now_ns / 1000);
    int all_done = 1;
    unsigned written = 0, read_back = 0, disabled = 0, left_valid = 0;
    for (int r = 0; r < RT_CO_NODES && x->phase == PH_SDO; r++) {
        node_t *n = &x->node[r];
        if (!n->configured) {
            const rt_co_boot_result_t res = rt_co_boot_advance(&n->boot, &n->sdo, now_us, tx, ntx, TX_MAX);
            if (res == RT_CO_BOOT_FAILED) {
                sdo_fail(x, r, now_ns);
                return;
            }
            n->configured = res == RT_CO_BOOT_DONE;
            all_done &= n->configured;
        }
        written += n->boot.pdos_written;
        read_back += n->boot.pdos_read_back;
        disabled += n->boot.pdos_disabled;
        left_valid += n->boot.pdos_left_valid;
    }
    if (x->node[RT_CO_DRIVE].boot.mode != 0)
        x->mode = x->node[RT_CO_DRIVE].boot.mode;
    atomic_store_explicit(&x->shown_mode, x->mode, memory_order_relaxed);
    atomic_store_explicit(&x->shown_pdos_written, written, memory_order_relaxed);
    atomic_store_explicit(&x->shown_pdos_read_back, read_back, memory_order_relaxed);
    atomic_store_explicit(&x->shown_pdos_disabled, disabled, memory_order_relaxed);
    atomic_store_explicit(&x->shown_pdos_left_valid, left_valid, memory_order_relaxed);
    if (all_done && x->phase == PH_SDO) {
        x->nmt_pending = CO_NMT_START;
        enter(x, PH_START, now_ns);
    }
}

static double pressure_Pa(const co_ctx_t *x, int16_t raw) {
    return x->co.pressure_gain_Pa * (double)raw + x->co.pressure_offset_Pa;
}

static void co_read_inputs(void *ctx, int64_t now_ns, rt_inputs_t *in) {
    co_ctx_t *x = ctx;
    const uint64_t now_us = (uint64_t)(now_ns / 1000);
    rt_can_frame_t rf;
    for (size_t i = 0; i < RX_QUEUE && next_frame(x, &rf); i++) {
        if (rf.id & (RT_CAN_EFF_FLAG | RT_CAN_RTR_FLAG)) {
            x->counters.unknown_id++;
            continue;
        }
        co_frame_t f;
        memset(&f, 0, sizeof f);
        f.id = rf.id & RT_CAN_SFF_MASK;
        f.len = rf.dlc;
        memcpy(f.data, rf.data, rf.dlc);
        int used = 0;
        for (int r = 0; r < RT_CO_NODES; r++) {
            if (co_hb_feed(&x->node[r].hb, &f, now_us) != 0)
                used = 1;
            if (co_sdo_feed(&x->node[r].sdo, &f, now_us) != 0)
                used = 1;
        }
        co_emcy_t e;
        if (!used && co_emcy_decode(&f, &e) == 1) {
            handle_emcy(x, &e);
            used = 1;
        }
        if (!used && f.id >= 0x181 && f.id <= 0x57F) {
            if (x->phase == PH_RUN)
                handle_pdo(x, &f, now_ns);
            used = 1;
        }
        if (!used && f.id != 0 && f.id != CO_SYNC_COB_ID && !(f.id >= 0x580 && f.id < 0x680))
            x->counters.unknown_id++;
    }

    /* the start-up */
    unsigned missing = 0, lost = 0;
    switch (x->phase) {
    case PH_BOOT: {
        for (int r = 0; r < RT_CO_NODES; r++)
            if (x->node[r].hb.bootups <= x->node[r].bootups_at_reset)
                missing |= 1u << r;
        atomic_store_explicit(&x->shown_missing, missing, memory_order_relaxed);
        if (missing == 0)
            enter(x, PH_SDO, now_ns);
        else if (now_ns - x->phase_ns > (int64_t)(RT_CO_BOOT_TIMEOUT_S * 1e9))
            enter(x, PH_FAILED, now_ns);
        break;
    }
    default:
        break;
    }

    /* the inputs */
    rt_can_update_stale(&x->fresh, now_ns, in, &x->counters);
    const unsigned pdo_stale = in->stale & x->fresh.received; /* came, then stopped */
    unsigned pdo_timeout = 0;
    int all_op = x->phase == PH_RUN;
    for (int r = 0; r < RT_CO_NODES; r++) {
        node_t *n = &x->node[r];
        const int ok = co_nmt_node_ok(&n->hb, now_us, 1);
        if (x->phase == PH_RUN && !ok) {
            lost |= 1u << r;
            all_op = 0;
        }
        if (x->phase == PH_RUN && ok && (pdo_stale & n->inputs))
            pdo_timeout |= 1u << r;
        if (!ok || n->emcy_active || x->phase != PH_RUN)
            in->stale |= n->inputs;
    }
    in->held &= ~in->stale;
    if (x->phase == PH_RUN) {
        atomic_store_explicit(&x->shown_lost, lost, memory_order_relaxed);
        atomic_store_explicit(&x->shown_pdo_timeout, pdo_timeout, memory_order_relaxed);
    }
    x->all_operational = all_op;
    x->last_stale = in->stale;

    in->x_m = (double)x->values.position * x->co.position_unit_m;
    in->wm_radps = (double)x->values.velocity_actual * x->co.velocity_unit_radps;
    in->torque_Nm = (double)x->values.torque_actual * x->co.torque_unit_Nm;
    in->pA_Pa = pressure_Pa(x, x->values.pressure_a);
    in->pB_Pa = pressure_Pa(x, x->values.pressure_b);
    const co_402_state_t st = (x->fresh.received & RT_STALE_DRIVE) ? co_402_state(x->values.statusword)
                                                                    : CO_402_UNKNOWN;
    atomic_store_explicit(&x->shown_402, (int)st, memory_order_relaxed);
    unsigned ds = 0;
    if (st == CO_402_OPERATION_ENABLED)
        ds |= SVSDP_DRIVE_ENABLED;
    if (st == CO_402_FAULT || st == CO_402_FAULT_REACTION_ACTIVE || x->drive_emcy)
        ds |= SVSDP_DRIVE_FAULT;
    in->drive_status = ds;
}

static int16_t out_raw(double cmd, double gain, double offset) {
    if (!isfinite(cmd))
        cmd = 0.0;
    cmd = cmd < 0.0 ? 0.0 : (cmd > 1.0 ? 1.0 : cmd);
    double raw = nearbyint(gain * cmd + offset);
    raw = raw < -32768.0 ? -32768.0 : (raw > 32767.0 ? 32767.0 : raw);
    return (int16_t)raw;
}

static void co_write_outputs(void *ctx, int64_t now_ns, const rt_outputs_t *out) {
    co_ctx_t *x = ctx;
    const uint64_t now_us = (uint64_t)(now_ns / 1000);
    co_frame_t tx[TX_MAX];
    size_t ntx = 0;
    if (x->nmt_pending != 0) {
        if (co_nmt_command((co_nmt_cmd_t)x->nmt_pending, 0, &tx[ntx]) == CO_OK)
            ntx++;
        if (x->nmt_pending == CO_NMT_RESET_COMMUNICATION) {
            for (int r = 0; r < RT_CO_NODES; r++)
                x->node[r].bootups_at_reset = x->node[r].hb.bootups;
            enter(x, PH_BOOT, now_ns);
        } else if (x->nmt_pending == CO_NMT_START) {
            enter(x, PH_RUN, now_ns); /* enabling waits for every node's operational heartbeat */
        }
        x->nmt_pending = 0;
    } else if (x->phase == PH_SDO) {
        advance_sdo(x, now_ns, tx, &ntx);
    } else if (x->phase == PH_RUN) {
        /* the CiA 402 power state machine */
        const co_402_state_t st = co_402_state(x->values.statusword);
        const int reset_edge = out->reset_fault && !x->was_reset_request;
        x->was_reset_request = out->reset_fault;
        if (reset_edge)
            x->reset_until_ns = now_ns + (int64_t)(RT_CO_RESET_WINDOW_S * 1e9);
        const int may_enable = out->enable && x->all_operational && x->last_stale == 0 && !x->drive_emcy;
        uint16_t cw = 0;
        if (st == CO_402_FAULT || st == CO_402_FAULT_REACTION_ACTIVE) {
            if (now_ns < x->reset_until_ns)
                (void)co_402_step(&x->drive402, CO_402_READY_TO_SWITCH_ON, x->values.statusword, now_us, &cw);
            else
                cw = CO_402_CW_DISABLE_VOLTAGE;
        } else {
            if (now_ns < x->reset_until_ns) { /* the reset is done (or there was no fault state) */
                x->drive_emcy = 0;
                x->reset_until_ns = 0;
            }
            co_402_state_t wanted = CO_402_READY_TO_SWITCH_ON;
            if (may_enable)
                wanted = CO_402_OPERATION_ENABLED;
            else if (st == CO_402_OPERATION_ENABLED)
                wanted = CO_402_SWITCHED_ON; /* 5 disable operation first: in order */
            (void)co_402_step(&x->drive402, wanted, x->values.statusword, now_us, &cw);
        }
        x->values.controlword = cw;
        double v = (may_enable && st == CO_402_OPERATION_ENABLED && isfinite(out->wm_ref_radps))
                       ? out->wm_ref_radps / x->co.velocity_unit_radps
                       : 0.0;
        v = v > 2147483647.0 ? 2147483647.0 : (v < -2147483648.0 ? -2147483648.0 : v);
        x->values.target_velocity = (int32_t)nearbyint(v);
        x->values.modes_of_operation = (int8_t)x->mode;
        x->values.valve_a = out_raw(out->valve_a_cmd, x->co.valve_gain, x->co.valve_offset);
        x->values.valve_b = out_raw(out->valve_b_cmd, x->co.valve_gain, x->co.valve_offset);
        if (x->co.has_pvlh) {
            x->values.hold_valve_a = out_raw(out->hold_valve_a_cmd, x->co.pvlh_gain, x->co.pvlh_offset);
            x->values.hold_valve_b = out_raw(out->hold_valve_b_cmd, x->co.pvlh_gain, x->co.pvlh_offset);
        }
        if (x->run_cycles++ % (uint32_t)x->co.sync_period_cycles == 0) {
            for (int r = 0; r < RT_CO_NODES; r++) {
                const rt_co_node_t *c = &x->co.node[r];
                for (size_t p = 0; p < c->n_rpdo && ntx < TX_MAX - 1; p++) {
                    const co_pdo_map_t map = {c->rpdo[p].entries, c->rpdo[p].count};
                    if (co_pdo_pack(&map, &x->values, &tx[ntx]) >= 0) {
                        tx[ntx].id = c->rpdo[p].cob_id;
                        ntx++;
                    }
                }
            }
            co_sync_frame(&x->sync, &tx[ntx++]);
        }
    }
    if (ntx > 0)
        send_frames(x, tx, ntx);
}

static void co_counters(void *ctx, rt_io_counters_t *out) {
    const co_ctx_t *x = ctx;
    *out = x->counters;
    out->rx_frames += atomic_load_explicit(&x->reader_rx, memory_order_relaxed);
    out->malformed += atomic_load_explicit(&x->reader_malformed, memory_order_relaxed);
    out->overflow += atomic_load_explicit(&x->reader_overflow, memory_order_relaxed);
    out->tx_errors += atomic_load_explicit(&x->reader_tx_errors, memory_order_relaxed);
}

static void names_of(const co_ctx_t *x, unsigned roles, char *buf, size_t n) {
    size_t k = 0;
    buf[0] = '\0';
    for (int r = 0; r < RT_CO_NODES && k < n; r++)
        if (roles & (1u << r))
            k += (size_t)snprintf(buf + k, n - k, "%s%s (node %d)", k ? " " : "", x->co.node[r].name,
                                  x->co.node[r].node_id);
}

/* The driver's state in words, for stderr and the summary (any thread). */
static void co_status(void *ctx, char *buf, size_t n) {
    co_ctx_t *x = ctx;
    const int ph = atomic_load_explicit(&x->shown_phase, memory_order_relaxed);
    const unsigned missing = atomic_load_explicit(&x->shown_missing, memory_order_relaxed);
    const unsigned lost = atomic_load_explicit(&x->shown_lost, memory_order_relaxed);
    const unsigned sdo = atomic_load_explicit(&x->shown_sdo_fail, memory_order_acquire);
    const unsigned pdo_timeout = atomic_load_explicit(&x->shown_pdo_timeout, memory_order_relaxed);
    char miss[160], lst[160], pdo[160];
    names_of(x, missing, miss, sizeof miss);
    names_of(x, lost, lst, sizeof lst);
    names_of(x, pdo_timeout, pdo, sizeof pdo);
    uint64_t emcys = 0;
    for (int r = 0; r < RT_CO_NODES; r++)
        emcys += atomic_load_explicit(&x->node[r].emcy_count, memory_order_relaxed);
    size_t k = (size_t)snprintf(buf, n, "canopen phase %s", phase_names[ph]);
    if (ph == PH_FAILED && missing)
        k += (size_t)snprintf(buf + k, k < n ? n - k : 0, "; no boot-up within %.1f s: missing %s",
                              RT_CO_BOOT_TIMEOUT_S, miss);
    if (sdo)
        k += (size_t)snprintf(buf + k, k < n ? n - k : 0, "; %s", x->fault_text);
    if (ph >= PH_START && ph != PH_FAILED) {
        k += (size_t)snprintf(buf + k, k < n ? n - k : 0, "; pdo maps written %u read back %u, unlisted disabled %u",
                              atomic_load_explicit(&x->shown_pdos_written, memory_order_relaxed),
                              atomic_load_explicit(&x->shown_pdos_read_back, memory_order_relaxed),
                              atomic_load_explicit(&x->shown_pdos_disabled, memory_order_relaxed));
        const unsigned left = atomic_load_explicit(&x->shown_pdos_left_valid, memory_order_relaxed);
        if (left)
            k += (size_t)snprintf(buf + k, k < n ? n - k : 0, " (%u left valid: refused)", left);
    }
    if (lost)
        k += (size_t)snprintf(buf + k, k < n ? n - k : 0, "; heartbeat lost or not operational: %s", lst);
    if (pdo_timeout)
        k += (size_t)snprintf(buf + k, k < n ? n - k : 0, "; TPDO timed out (heartbeat fine): %s", pdo);
    k += (size_t)snprintf(buf + k, k < n ? n - k : 0, "; drive %s, mode %d; emcy %llu",
                          co_402_state_name((co_402_state_t)atomic_load_explicit(&x->shown_402, memory_order_relaxed)),
                          atomic_load_explicit(&x->shown_mode, memory_order_relaxed), (unsigned long long)emcys);
    if (emcys)
        (void)snprintf(buf + k, k < n ? n - k : 0, " (last node %u code 0x%04X)",
                       atomic_load_explicit(&x->shown_emcy_node, memory_order_relaxed),
                       atomic_load_explicit(&x->shown_emcy_code, memory_order_relaxed));
}

static void co_close(void *ctx) {
    co_ctx_t *x = ctx;
    if (x == NULL)
        return;
    if (x->phase == PH_RUN) {
        /* leave the drive disabled and the nodes pre-operational */
        co_frame_t tx[TX_MAX];
        size_t ntx = 0;
        x->values.controlword = CO_402_CW_SHUTDOWN;
        x->values.target_velocity = 0;
        x->values.valve_a = out_raw(0.0, x->co.valve_gain, x->co.valve_offset);
        x->values.valve_b = out_raw(0.0, x->co.valve_gain, x->co.valve_offset);
        for (int r = 0; r < RT_CO_NODES; r++) {
            const rt_co_node_t *c = &x->co.node[r];
            for (size_t p = 0; p < c->n_rpdo && ntx < TX_MAX - 2; p++) {
                const co_pdo_map_t map = {c->rpdo[p].entries, c->rpdo[p].count};
                if (co_pdo_pack(&map, &x->values, &tx[ntx]) >= 0) {
                    tx[ntx].id = c->rpdo[p].cob_id;
                    ntx++;
                }
            }
        }
        co_sync_frame(&x->sync, &tx[ntx++]);
        if (co_nmt_command(CO_NMT_PRE_OPERATIONAL, 0, &tx[ntx]) == CO_OK)
            ntx++;
        send_frames(x, tx, ntx);
    }
    if (x->thread_started) {
        atomic_store_explicit(&x->stop, true, memory_order_release);
        pthread_join(x->thread, NULL);
    }
    if (x->is_slcan)
        rt_slcan_close(&x->link);
    if (x->fd >= 0)
        close(x->fd);
    free(x);
}

const rt_io_driver_t rt_io_canopen = {
    .name = "canopen",
    .open = co_open,
    .read_inputs = co_read_inputs,
    .write_outputs = co_write_outputs,
    .counters = co_counters,
    .close = co_close,
    .status = co_status,
};
