/*
 * rt_slcan.c - SLCAN (Lawicel / CANable ASCII protocol) over a serial
 * device: line parser and formatter, line assembly with overflow handling,
 * and the non-blocking transport. See rt_slcan.h.
 */
#include "rt_slcan.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

/* ---- line parser and formatter ---------------------------------------- */

static int hex_digit(char ch)
{
    if (ch >= '0' && ch <= '9')
        return ch - '0';
    if (ch >= 'A' && ch <= 'F')
        return ch - 'A' + 10;
    if (ch >= 'a' && ch <= 'f')
        return ch - 'a' + 10;
    return -1;
}

static int parse_hex(const char *s, size_t n, uint32_t *out)
{
    uint32_t v = 0;
    for (size_t i = 0; i < n; i++) {
        int d = hex_digit(s[i]);
        if (d < 0)
            return 0;
        v = (v << 4) | (uint32_t)d;
    }
    *out = v;
    return 1;
}

static int printable(const char *s, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if ((unsigned char)s[i] < 0x20 || (unsigned char)s[i] > 0x7e)
            return 0;
    return 1;
}

static rt_slcan_line_t parse_frame(const char *line, size_t len, rt_can_frame_t *frame)
{
    const char kind = line[0];
    const int ext = kind == 'T' || kind == 'R';
    const int rtr = kind == 'r' || kind == 'R';
    const size_t id_len = ext ? 8 : 3;
    uint32_t id, v;

    if (len < 1 + id_len + 1 || !parse_hex(line + 1, id_len, &id) ||
        id > (ext ? RT_CAN_EFF_MASK : RT_CAN_SFF_MASK))
        return RT_SLCAN_LINE_MALFORMED;
    const char d = line[1 + id_len];
    if (d < '0' || d > '8')
        return RT_SLCAN_LINE_MALFORMED;
    const unsigned dlc = (unsigned)(d - '0');
    const size_t body = 1 + id_len + 1 + (rtr ? 0 : 2u * dlc);
    if (len != body && len != body + 4)  /* + optional time stamp */
        return RT_SLCAN_LINE_MALFORMED;
    if (len == body + 4 && !parse_hex(line + body, 4, &v))
        return RT_SLCAN_LINE_MALFORMED;

    rt_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id | (ext ? RT_CAN_EFF_FLAG : 0u) | (rtr ? RT_CAN_RTR_FLAG : 0u);
    f.dlc = (uint8_t)dlc;
    if (!rtr) {
        for (unsigned i = 0; i < dlc; i++) {
            if (!parse_hex(line + 1 + id_len + 1 + 2 * i, 2, &v))
                return RT_SLCAN_LINE_MALFORMED;
            f.data[i] = (uint8_t)v;
        }
    }
    *frame = f;
    return RT_SLCAN_LINE_FRAME;
}

rt_slcan_line_t rt_slcan_parse_line(const char *line, size_t len, rt_can_frame_t *frame, unsigned *status)
{
    uint32_t v;

    if (len == 0)
        return RT_SLCAN_LINE_IGNORED;      /* OK reply, or "\r\n" */
    switch (line[0]) {
    case 't': case 'T': case 'r': case 'R':
        return parse_frame(line, len, frame);
    case 'F':
        if (len == 1)
            return RT_SLCAN_LINE_IGNORED;  /* a host asking for the flags */
        if (len == 3 && parse_hex(line + 1, 2, &v)) {
            *status = v;
            return RT_SLCAN_LINE_STATUS;
        }
        return RT_SLCAN_LINE_MALFORMED;
    case 'z': case 'Z':                    /* transmit acks (Z.. also: time stamps on/off) */
    case 'S': case 's': case 'O': case 'L': case 'C':   /* a host's set-up */
    case 'V': case 'v': case 'N':          /* version / serial number (request or reply) */
    case 'M': case 'm': case 'W': case 'Q': case 'A': case 'Y':
        return printable(line, len) ? RT_SLCAN_LINE_IGNORED : RT_SLCAN_LINE_MALFORMED;
    default:
        return RT_SLCAN_LINE_MALFORMED;    /* includes CAN FD d, D, b, B */
    }
}

size_t rt_slcan_format_frame(const rt_can_frame_t *f, char *buf, size_t size)
{
    static const char hex[] = "0123456789ABCDEF";
    const int ext = (f->id & RT_CAN_EFF_FLAG) != 0;
    const int rtr = (f->id & RT_CAN_RTR_FLAG) != 0;
    const uint32_t id = f->id & ~(RT_CAN_EFF_FLAG | RT_CAN_RTR_FLAG);
    const size_t id_len = ext ? 8 : 3;

    if (id > (ext ? RT_CAN_EFF_MASK : RT_CAN_SFF_MASK) || f->dlc > RT_CAN_MAX_DLEN)
        return 0;
    const size_t need = 1 + id_len + 1 + (rtr ? 0 : 2u * f->dlc) + 1;
    if (size < need)
        return 0;
    size_t k = 0;
    buf[k++] = rtr ? (ext ? 'R' : 'r') : (ext ? 'T' : 't');
    for (size_t i = 0; i < id_len; i++)
        buf[k++] = hex[(id >> (4 * (id_len - 1 - i))) & 0xfu];
    buf[k++] = (char)('0' + f->dlc);
    if (!rtr) {
        for (unsigned i = 0; i < f->dlc; i++) {
            buf[k++] = hex[f->data[i] >> 4];
            buf[k++] = hex[f->data[i] & 0xfu];
        }
    }
    buf[k++] = '\r';
    return k;
}

int rt_slcan_bitrate_command(int bitrate_bps, char cmd[3])
{
    static const struct { int bps; char code; } table[] = {
        {10000, '0'}, {20000, '1'}, {50000, '2'}, {100000, '3'}, {125000, '4'},
        {250000, '5'}, {500000, '6'}, {800000, '7'}, {1000000, '8'},
    };
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++) {
        if (table[i].bps == bitrate_bps) {
            cmd[0] = 'S';
            cmd[1] = table[i].code;
            cmd[2] = '\0';
            return 0;
        }
    }
    return -1;
}

/* ---- line assembly ------------------------------------------------------ */

void rt_slcan_rx_init(rt_slcan_rx_t *rx)
{
    memset(rx, 0, sizeof *rx);
}

static void handle_line(rt_slcan_rx_t *rx, rt_slcan_frame_fn fn, void *user, rt_io_counters_t *c)
{
    rt_can_frame_t f;
    unsigned status = 0;

    switch (rt_slcan_parse_line(rx->line, rx->len, &f, &status)) {
    case RT_SLCAN_LINE_FRAME:
        c->rx_frames++;
        if (fn)
            fn(user, &f);
        break;
    case RT_SLCAN_LINE_STATUS:
        rx->status_lines++;
        rx->last_status = status;
        if (status & 0x09u)                /* receive FIFO full, data overrun */
            c->overflow++;
        if (status & 0x02u)                /* transmit FIFO full */
            c->tx_errors++;
        break;
    case RT_SLCAN_LINE_IGNORED:
        break;
    case RT_SLCAN_LINE_MALFORMED:
    default:
        c->malformed++;
        break;
    }
}

void rt_slcan_rx_feed(rt_slcan_rx_t *rx, const char *data, size_t n, rt_slcan_frame_fn fn, void *user,
                      rt_io_counters_t *c)
{
    for (size_t i = 0; i < n; i++) {
        const char b = data[i];
        if (b == '\r' || b == '\n') {
            if (!rx->discarding)
                handle_line(rx, fn, user, c);
            rx->discarding = 0;
            rx->len = 0;
        } else if (b == '\a') {
            if (rx->len > 0 && !rx->discarding)
                c->malformed++;            /* a line cut short by the error reply */
            rx->discarding = 0;
            rx->len = 0;
            rx->bel++;
            c->tx_errors++;
        } else if (rx->discarding) {
            continue;
        } else if (rx->len == sizeof rx->line) {
            c->overflow++;
            rx->discarding = 1;
            rx->len = 0;
        } else {
            rx->line[rx->len++] = b;
        }
    }
}

/* ---- transport ------------------------------------------------------------ */

static int64_t mono_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static speed_t termios_speed(long baud)
{
    switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 2000000: return B2000000;
    case 3000000: return B3000000;
    case 4000000: return B4000000;
    default: return (speed_t)0;
    }
}

/* Write all of buf (open/close only: may wait up to timeout_ms). */
static int write_all(int fd, const char *buf, size_t n, int timeout_ms)
{
    const int64_t deadline = mono_ms() + timeout_ms;
    while (n > 0) {
        ssize_t w = write(fd, buf, n);
        if (w > 0) {
            buf += w;
            n -= (size_t)w;
            continue;
        }
        if (w < 0 && errno == EINTR)
            continue;
        if (w < 0 && errno != EAGAIN && errno != EWOULDBLOCK)
            return -1;
        int left = (int)(deadline - mono_ms());
        if (left <= 0) {
            errno = ETIMEDOUT;
            return -1;
        }
        struct pollfd p = {.fd = fd, .events = POLLOUT};
        (void)poll(&p, 1, left);
    }
    return 0;
}

/* Send cmd + '\r' and wait for its reply: 1 OK ('\r'), 2 BEL, 0 none
 * within timeout_ms, -1 write error. Bytes before the reply (frames of an
 * already open channel, a host peer's own set-up) are consumed. */
static int command(rt_slcan_t *s, const char *cmd, int timeout_ms)
{
    char line[8];
    size_t n = strlen(cmd);
    memcpy(line, cmd, n);
    line[n++] = '\r';
    if (write_all(s->fd, line, n, 200) != 0)
        return -1;
    const int64_t deadline = mono_ms() + timeout_ms;
    for (;;) {
        char b;
        ssize_t r = read(s->fd, &b, 1);
        if (r == 1) {
            if (b == '\r')
                return 1;
            if (b == '\a')
                return 2;
            continue;
        }
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0 && errno != EAGAIN && errno != EWOULDBLOCK)
            return 0;
        int left = (int)(deadline - mono_ms());
        if (left <= 0)
            return 0;
        struct pollfd p = {.fd = s->fd, .events = POLLIN};
        (void)poll(&p, 1, left);
    }
}

int rt_slcan_open(rt_slcan_t *s, const char *device, int bitrate_bps, char *err, size_t err_size)
{
    char path[RT_PATH_MAX];
    char bitrate_cmd[3];
    long baud = 115200;

    memset(s, 0, sizeof *s);
    s->fd = -1;
    rt_slcan_rx_init(&s->rx);
    if (rt_slcan_bitrate_command(bitrate_bps, bitrate_cmd) != 0) {
        snprintf(err, err_size,
                 "slcan: CAN bitrate %d bit/s not supported (S0..S8: 10000, 20000, 50000, 100000, "
                 "125000, 250000, 500000, 800000, 1000000)",
                 bitrate_bps);
        return -1;
    }
    if (device == NULL || device[0] == '\0') {
        snprintf(err, err_size, "slcan: no serial device given (--io slcan:/dev/ttyACM0[@BAUD])");
        return -1;
    }
    if (strlen(device) >= sizeof path) {
        snprintf(err, err_size, "slcan: device name too long");
        return -1;
    }
    strcpy(path, device);
    char *at = strrchr(path, '@');
    if (at != NULL) {
        char *end;
        errno = 0;
        baud = strtol(at + 1, &end, 10);
        if (errno != 0 || end == at + 1 || *end != '\0' || termios_speed(baud) == 0) {
            snprintf(err, err_size, "slcan: %s: serial speed '%s' not supported "
                     "(9600 .. 4000000, a termios speed)", device, at + 1);
            return -1;
        }
        *at = '\0';
    }

    int fd = open(path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        snprintf(err, err_size, "slcan: cannot open %s: %s", path, strerror(errno));
        return -1;
    }
    struct termios t;
    if (tcgetattr(fd, &t) != 0) {
        snprintf(err, err_size, "slcan: %s is not a serial device (tcgetattr: %s)", path, strerror(errno));
        close(fd);
        return -1;
    }
    cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cflag &= ~(tcflag_t)CRTSCTS;
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    cfsetispeed(&t, termios_speed(baud));
    cfsetospeed(&t, termios_speed(baud));
    if (tcsetattr(fd, TCSANOW, &t) != 0) {
        snprintf(err, err_size, "slcan: cannot set raw mode on %s: %s", path, strerror(errno));
        close(fd);
        return -1;
    }
    (void)tcflush(fd, TCIOFLUSH);
    s->fd = fd;

    /* C may be refused (channel already closed): its reply does not matter. */
    const char *steps[3] = {"C", bitrate_cmd, "O"};
    for (int i = 0; i < 3; i++) {
        int r = command(s, steps[i], 50);
        if (r < 0) {
            snprintf(err, err_size, "slcan: cannot write '%s' to %s: %s", steps[i], path, strerror(errno));
            close(fd);
            s->fd = -1;
            return -1;
        }
        if (r == 2 && i > 0) {
            snprintf(err, err_size, "slcan: %s refused '%s' (BEL reply)%s", path, steps[i],
                     i == 1 ? ": bitrate not supported by the adapter?" : "");
            close(fd);
            s->fd = -1;
            return -1;
        }
    }
    return 0;
}

void rt_slcan_close(rt_slcan_t *s)
{
    if (s->fd < 0)
        return;
    ssize_t w = write(s->fd, "C\r", 2);
    (void)w;
    const int64_t deadline = mono_ms() + 50;
    int queued = 0;
    while (ioctl(s->fd, TIOCOUTQ, &queued) == 0 && queued > 0 && mono_ms() < deadline) {
        struct timespec ms = {0, 1000000};
        nanosleep(&ms, NULL);
    }
    if (queued > 0)
        (void)tcflush(s->fd, TCOFLUSH);  /* a close() with output still queued may wait for long */
    close(s->fd);
    s->fd = -1;
}

void rt_slcan_poll(rt_slcan_t *s, size_t max_bytes, rt_slcan_frame_fn fn, void *user, rt_io_counters_t *c)
{
    char buf[4096];
    size_t total = 0;

    if (s->fd < 0)
        return;
    while (total < max_bytes) {
        size_t want = max_bytes - total < sizeof buf ? max_bytes - total : sizeof buf;
        ssize_t r = read(s->fd, buf, want);
        if (r > 0) {
            rt_slcan_rx_feed(&s->rx, buf, (size_t)r, fn, user, c);
            total += (size_t)r;
            continue;                      /* until EAGAIN: a tty hands out its buffer in pieces */
        }
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
            s->rx_errors++;
            s->rx_error_errno = errno;
        }
        break;                             /* EAGAIN, EOF or an error */
    }
}

static ssize_t write_nb(int fd, const char *buf, size_t n)
{
    for (int tries = 0; tries < 3; tries++) {
        ssize_t w = write(fd, buf, n);
        if (w >= 0 || errno != EINTR)
            return w;
    }
    return -1;
}

size_t rt_slcan_send(rt_slcan_t *s, const rt_can_frame_t *frames, size_t n, rt_io_counters_t *c)
{
    enum { MAX_FRAMES = 8 };
    char buf[MAX_FRAMES * RT_SLCAN_FRAME_LINE_MAX];
    size_t start[MAX_FRAMES], end[MAX_FRAMES];
    size_t total = 0, count = 0, sent = 0;

    if (s->fd < 0) {
        c->tx_errors += n;
        return 0;
    }
    if (s->pending_len > 0) {
        ssize_t w = write_nb(s->fd, s->pending, s->pending_len);
        if (w > 0) {
            memmove(s->pending, s->pending + w, s->pending_len - (size_t)w);
            s->pending_len -= (size_t)w;
        }
        if (s->pending_len > 0) {
            c->tx_errors += n;
            return 0;
        }
    }
    for (size_t i = 0; i < n; i++) {
        size_t k = i < MAX_FRAMES ? rt_slcan_format_frame(&frames[i], buf + total, sizeof buf - total) : 0;
        if (k == 0) {
            c->tx_errors++;                /* invalid, or more than MAX_FRAMES */
            continue;
        }
        start[count] = total;
        end[count] = total + k;
        total += k;
        count++;
    }
    if (count == 0)
        return 0;
    ssize_t w = write_nb(s->fd, buf, total);
    size_t done = w > 0 ? (size_t)w : 0;
    for (size_t i = 0; i < count; i++) {
        if (end[i] <= done) {
            c->tx_frames++;
            sent++;
        } else {
            c->tx_errors++;
            if (start[i] < done) {         /* finish this line next time */
                s->pending_len = end[i] - done;
                memcpy(s->pending, buf + done, s->pending_len);
            }
        }
    }
    return sent;
}
