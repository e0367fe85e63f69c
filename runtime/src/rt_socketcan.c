/*
 * rt_socketcan.c - the "socketcan" I/O driver: the DBC frames
 * (rt_can_frames) over a Linux raw CAN socket. --io socketcan:IF (can0,
 * vcan0, slcan0 of slcand ...). The bitrate is the interface's (ip link set
 * IF type can bitrate 1000000), not cfg->can_bitrate_bps.
 *
 * Non-blocking socket; read_inputs drains it with recvmsg (the socket's
 * drop counter SO_RXQ_OVFL counts overflow, controller error frames count
 * overflow and tx_errors), write_outputs sends each frame with MSG_DONTWAIT
 * (a full queue, ENOBUFS/EAGAIN, counts tx_errors).
 */
#include <errno.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include "rt_can_frames.h"
#include "rt_io.h"

_Static_assert(RT_CAN_EFF_FLAG == CAN_EFF_FLAG && RT_CAN_RTR_FLAG == CAN_RTR_FLAG,
               "rt_can_frame_t.id is a can_id");

/* Frames read per cycle at most (1 Mbit/s carries ~8 frames per ms). */
#define RT_IO_SOCKETCAN_RX_BUDGET 256

typedef struct {
    int fd;
    rt_can_map_t map;
    rt_io_counters_t counters;
    uint32_t drops;                /* last SO_RXQ_OVFL value */
    uint64_t rx_errors;            /* recvmsg failures other than EAGAIN */
} socketcan_ctx_t;

static int socketcan_open(void **ctx, const rt_config_t *cfg, const char *device, char *err, size_t err_size)
{
    *ctx = NULL;
    if (device == NULL || device[0] == '\0') {
        snprintf(err, err_size, "socketcan: no interface given (--io socketcan:can0)");
        return -1;
    }
    if (strlen(device) >= IFNAMSIZ) {
        snprintf(err, err_size, "socketcan: interface name '%s' too long", device);
        return -1;
    }
    socketcan_ctx_t *x = calloc(1, sizeof *x);
    if (x == NULL) {
        snprintf(err, err_size, "socketcan: out of memory");
        return -1;
    }
    if (rt_can_map_init(&x->map, cfg, err, err_size) != 0) {
        free(x);
        return -1;
    }
    x->fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (x->fd < 0) {
        snprintf(err, err_size, "socketcan: socket(AF_CAN) failed: %s%s", strerror(errno),
                 errno == EAFNOSUPPORT ? " (no SocketCAN in this kernel)" : "");
        free(x);
        return -1;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, device, strlen(device) + 1);
    if (ioctl(x->fd, SIOCGIFINDEX, &ifr) != 0) {
        snprintf(err, err_size, "socketcan: no CAN interface '%s': %s", device, strerror(errno));
        goto fail;
    }
    can_err_mask_t mask = CAN_ERR_CRTL | CAN_ERR_BUSOFF | CAN_ERR_TX_TIMEOUT;
    if (setsockopt(x->fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) != 0) {
        snprintf(err, err_size, "socketcan: %s: CAN_RAW_ERR_FILTER: %s", device, strerror(errno));
        goto fail;
    }
    int one = 1;
    (void)setsockopt(x->fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one); /* optional */
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(x->fd, (struct sockaddr *)&addr, sizeof addr) != 0) {
        snprintf(err, err_size, "socketcan: bind to '%s' failed: %s", device, strerror(errno));
        goto fail;
    }
    *ctx = x;
    return 0;
fail:
    close(x->fd);
    free(x);
    return -1;
}

static void error_frame(socketcan_ctx_t *x, const struct can_frame *cf)
{
    if ((cf->can_id & CAN_ERR_CRTL) && cf->len >= 2) {
        if (cf->data[1] & CAN_ERR_CRTL_RX_OVERFLOW)
            x->counters.overflow++;
        if (cf->data[1] & CAN_ERR_CRTL_TX_OVERFLOW)
            x->counters.tx_errors++;
    }
    if (cf->can_id & (CAN_ERR_BUSOFF | CAN_ERR_TX_TIMEOUT))
        x->counters.tx_errors++;
}

static void socketcan_read_inputs(void *ctx, int64_t now_ns, rt_inputs_t *in)
{
    socketcan_ctx_t *x = ctx;
    for (int i = 0; i < RT_IO_SOCKETCAN_RX_BUDGET; i++) {
        struct can_frame cf;
        union {
            char buf[CMSG_SPACE(sizeof(uint32_t))];
            struct cmsghdr align;
        } control;
        struct iovec iov = {.iov_base = &cf, .iov_len = sizeof cf};
        struct msghdr msg;
        memset(&msg, 0, sizeof msg);
        msg.msg_iov = &iov;
        msg.msg_iovlen = 1;
        msg.msg_control = control.buf;
        msg.msg_controllen = sizeof control.buf;
        ssize_t r = recvmsg(x->fd, &msg, MSG_DONTWAIT);
        if (r < 0) {
            if (errno == EINTR)
                continue;
            if (errno != EAGAIN && errno != EWOULDBLOCK)
                x->rx_errors++;
            break;
        }
        for (struct cmsghdr *cm = CMSG_FIRSTHDR(&msg); cm != NULL; cm = CMSG_NXTHDR(&msg, cm)) {
            if (cm->cmsg_level == SOL_SOCKET && cm->cmsg_type == SO_RXQ_OVFL) {
                uint32_t drops;
                memcpy(&drops, CMSG_DATA(cm), sizeof drops);
                x->counters.overflow += (uint32_t)(drops - x->drops);
                x->drops = drops;
            }
        }
        if ((size_t)r != sizeof cf || cf.len > CAN_MAX_DLEN) {
            x->counters.malformed++;
            continue;
        }
        if (cf.can_id & CAN_ERR_FLAG) {
            error_frame(x, &cf);
            continue;
        }
        x->counters.rx_frames++;
        rt_can_frame_t f;
        memset(&f, 0, sizeof f);
        f.id = cf.can_id;
        f.dlc = cf.len;
        memcpy(f.data, cf.data, cf.len);
        (void)rt_can_decode_frame(&x->map, &f, now_ns, in, &x->counters);
    }
    rt_can_update_stale(&x->map, now_ns, in, &x->counters);
}

static void socketcan_write_outputs(void *ctx, int64_t now_ns, const rt_outputs_t *out)
{
    socketcan_ctx_t *x = ctx;
    rt_can_frame_t frames[RT_CAN_TX_MAX];
    (void)now_ns;
    size_t n = rt_can_encode_outputs(&x->map, out, frames, &x->counters);
    for (size_t i = 0; i < n; i++) {
        struct can_frame cf;
        memset(&cf, 0, sizeof cf);
        cf.can_id = frames[i].id;
        cf.len = frames[i].dlc;
        memcpy(cf.data, frames[i].data, frames[i].dlc);
        ssize_t w;
        do
            w = send(x->fd, &cf, sizeof cf, MSG_DONTWAIT);
        while (w < 0 && errno == EINTR);
        if (w == (ssize_t)sizeof cf)
            x->counters.tx_frames++;
        else
            x->counters.tx_errors++;
    }
}

static void socketcan_counters(void *ctx, rt_io_counters_t *out)
{
    const socketcan_ctx_t *x = ctx;
    *out = x->counters;
}

static void socketcan_close(void *ctx)
{
    socketcan_ctx_t *x = ctx;
    if (x == NULL)
        return;
    close(x->fd);
    free(x);
}

const rt_io_driver_t rt_io_socketcan = {
    .name = "socketcan",
    .open = socketcan_open,
    .read_inputs = socketcan_read_inputs,
    .write_outputs = socketcan_write_outputs,
    .counters = socketcan_counters,
    .close = socketcan_close,
};
