/*
 * rt_slcan.h - CAN over a serial line with the ASCII protocol of Lawicel /
 * CANable USB-CAN adapters (SLCAN).
 *
 * Lines end with '\r' ('\n' is accepted as well). The runtime sends
 *   C          close the channel (at open and at close)
 *   Sn         bitrate: S0 10k, S1 20k, S2 50k, S3 100k, S4 125k, S5 250k,
 *              S6 500k, S7 800k, S8 1M (Lawicel's table; the original CANable
 *              firmware runs S7 at 750k, CANable's S9 83.3k is not offered)
 *   O          open the channel
 *   tiiildd..  a standard data frame: 3 hex digits ID, DLC digit 0..8, data hex
 * and understands from the adapter
 *   tiiildd.., Tiiiiiiiildd..   standard and extended data frames
 *   riiil, Riiiiiiiil           remote frames
 *   (an optional 4-hex-digit time stamp after a frame, Lawicel 'Z1')
 *   '\r' alone                  OK reply: ignored
 *   '\a' (BEL)                  error reply: the adapter refused a command;
 *                               in the cycle we only send frames, so it is
 *                               counted as a tx_error
 *   z, Z                        transmit acknowledgements: ignored
 *   Fxx                         status flags: bit 0 (receive FIFO full) and
 *                               bit 3 (data overrun) count overflow, bit 1
 *                               (transmit FIFO full) counts tx_errors
 *   S.., s.., O, L, C, V.., v.., N.., F, M.., m.., W.., Q.., A.., Y..
 *                               set-up lines of a peer that is itself a host
 *                               (python-can's slcan on a pty) or version
 *                               replies: ignored, not errors
 * Anything else, a bad hex digit, an ID above the range, a DLC above 8, a
 * length that does not match the DLC, CAN FD lines (d, D, b, B) are
 * malformed lines: counted, dropped. A line longer than RT_SLCAN_LINE_MAX is
 * counted once as overflow and dropped up to its terminator.
 */
#ifndef SVSDP_RT_SLCAN_H
#define SVSDP_RT_SLCAN_H

#include <stddef.h>
#include <stdint.h>

#include "rt_can_frames.h"
#include "rt_io.h"

/* Longest accepted line without its terminator: 'T' + 8 + 1 + 16 + 4 time stamp. */
#define RT_SLCAN_LINE_MAX 30
/* Longest line the formatter writes, terminator included: 'T' + 8 + 1 + 16 + '\r'. */
#define RT_SLCAN_FRAME_LINE_MAX 27

typedef enum {
    RT_SLCAN_LINE_FRAME = 0,      /* *frame filled */
    RT_SLCAN_LINE_IGNORED = 1,    /* OK reply, ack, set-up or version line */
    RT_SLCAN_LINE_STATUS = 2,     /* 'F' + 2 hex digits, *status filled */
    RT_SLCAN_LINE_MALFORMED = 3
} rt_slcan_line_t;

/* Parse one line (without its terminator, len bytes, not NUL-terminated). */
rt_slcan_line_t rt_slcan_parse_line(const char *line, size_t len, rt_can_frame_t *frame, unsigned *status);

/* Format a frame as an SLCAN line with its '\r' into buf (no NUL). Returns
 * the length, or 0 when the frame is invalid or buf is too small. */
size_t rt_slcan_format_frame(const rt_can_frame_t *f, char *buf, size_t size);

/* The 'Sn' command for a bitrate: 0 and cmd = "Sn" (NUL-terminated), or -1. */
int rt_slcan_bitrate_command(int bitrate_bps, char cmd[3]);

/* Line assembly from a byte stream. */
typedef struct {
    char line[RT_SLCAN_LINE_MAX];
    size_t len;
    int discarding;               /* an over-long line: drop to its terminator */
    uint64_t bel;                 /* BEL replies seen (also counted in tx_errors) */
    uint64_t status_lines;        /* 'F' replies seen */
    unsigned last_status;         /* flags of the last 'F' reply */
} rt_slcan_rx_t;

typedef void (*rt_slcan_frame_fn)(void *user, const rt_can_frame_t *frame);

void rt_slcan_rx_init(rt_slcan_rx_t *rx);

/* Feed n bytes; each complete frame line goes to fn(user, frame) and counts
 * rx_frames; malformed lines, overflow, BEL and 'F' flags are counted in c.
 * A partial line stays buffered for the next call. */
void rt_slcan_rx_feed(rt_slcan_rx_t *rx, const char *data, size_t n, rt_slcan_frame_fn fn, void *user,
                      rt_io_counters_t *c);

/* The transport: a serial device (or pty) in raw, non-blocking mode. */
#define RT_SLCAN_TX_PENDING_MAX RT_SLCAN_FRAME_LINE_MAX

typedef struct {
    int fd;
    rt_slcan_rx_t rx;
    char pending[RT_SLCAN_TX_PENDING_MAX]; /* rest of a partly written line */
    size_t pending_len;
    uint64_t rx_errors;           /* read() failures other than EAGAIN */
    int rx_error_errno;           /* errno of the last one */
} rt_slcan_t;

/* Open device ("PATH" or "PATH@BAUD", BAUD a termios speed, default 115200;
 * irrelevant for USB CDC adapters and ptys), raw mode, O_NONBLOCK; send C,
 * Sn, O and wait up to 50 ms for each reply: a BEL reply to Sn or O fails
 * the open, no reply is accepted (a peer that is a host never answers).
 * Blocks up to ~0.2 s. 0, or -1 with a message in err. */
int rt_slcan_open(rt_slcan_t *s, const char *device, int bitrate_bps, char *err, size_t err_size);

/* Send C (non-blocking, best effort), wait up to 50 ms for the output to
 * drain (discarded after that: close() could wait long), close. */
void rt_slcan_close(rt_slcan_t *s);

/* Non-blocking: read what arrived (at most max_bytes this call) and feed it. */
void rt_slcan_poll(rt_slcan_t *s, size_t max_bytes, rt_slcan_frame_fn fn, void *user, rt_io_counters_t *c);

/* Non-blocking: write the frames as one write(). First the rest of a line
 * left over from the previous call; while that cannot be finished every
 * frame is dropped. A frame written whole counts tx_frames; one not written
 * or only partly written counts tx_errors (a partly written line is
 * finished by the next call so that the stream stays in step). Returns the
 * number of frames written whole. */
size_t rt_slcan_send(rt_slcan_t *s, const rt_can_frame_t *frames, size_t n, rt_io_counters_t *c);

#endif
