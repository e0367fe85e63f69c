/*
 * fuzz_slcan.c - libFuzzer target: the SLCAN line parser and the stream
 * assembly (rt_slcan.h), and the CAN frame decoding behind them
 * (rt_can_frames.h), on arbitrary bytes. The input is fed in pieces whose
 * sizes come from the input itself, as a serial line hands them out; every
 * frame goes through the DBC decoding into rt_inputs_t. Checks: the line
 * buffer never overflows, the counters only grow, a formatted frame parses
 * back to itself, decoded measurements are finite and inside the DBC ranges.
 */
#include <assert.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "rt_can_frames.h"
#include "rt_slcan.h"

typedef struct {
    rt_can_map_t map;
    rt_inputs_t in;
    rt_io_counters_t counters;
    uint64_t frames;
} sink_t;

static void on_frame(void *user, const rt_can_frame_t *f) {
    sink_t *s = user;
    s->frames++;
    /* a frame that parsed formats and parses back to itself */
    char line[RT_SLCAN_FRAME_LINE_MAX];
    const size_t n = rt_slcan_format_frame(f, line, sizeof line);
    assert(n > 1 && line[n - 1] == '\r');
    rt_can_frame_t again;
    unsigned status = 0;
    assert(rt_slcan_parse_line(line, n - 1, &again, &status) == RT_SLCAN_LINE_FRAME);
    assert(again.id == f->id && again.dlc == f->dlc);
    assert(memcmp(again.data, f->data, f->dlc) == 0 || (f->id & RT_CAN_RTR_FLAG));
    if (rt_can_decode_frame(&s->map, f, (int64_t)s->frames * 1000000, &s->in, &s->counters) == RT_CAN_RX_ACCEPTED) {
        assert(isfinite(s->in.x_m) && s->in.x_m >= 0.0 && s->in.x_m <= 1.0 + 1e-9);
        assert(isfinite(s->in.pA_Pa) && s->in.pA_Pa >= -1e5 - 1.0 && s->in.pA_Pa <= 4e7 + 1.0);
        assert(isfinite(s->in.pB_Pa) && s->in.pB_Pa >= -1e5 - 1.0 && s->in.pB_Pa <= 4e7 + 1.0);
        assert(isfinite(s->in.wm_radps) && fabs(s->in.wm_radps) <= 320.0 + 1e-9);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static sink_t s;
    memset(&s, 0, sizeof s);
    char err[128];
    if (rt_can_map_init_params(&s.map, 1e-3, 3, err, sizeof err) != 0) {
        return 0;
    }
    /* one line as it is */
    rt_can_frame_t f;
    unsigned status = 0;
    (void)rt_slcan_parse_line((const char *)data, size, &f, &status);
    /* the stream in pieces: the first byte sets the piece size */
    rt_slcan_rx_t rx;
    rt_slcan_rx_init(&rx);
    const size_t piece = size > 0 ? 1u + data[0] % 64u : 1u;
    uint64_t last_total = 0;
    for (size_t at = 0; at < size; at += piece) {
        const size_t n = size - at < piece ? size - at : piece;
        rt_slcan_rx_feed(&rx, (const char *)data + at, n, on_frame, &s, &s.counters);
        assert(rx.len <= sizeof rx.line);
        const uint64_t total = s.counters.rx_frames + s.counters.malformed + s.counters.overflow;
        assert(total >= last_total);
        last_total = total;
    }
    assert(s.frames == s.counters.rx_frames);
    return 0;
}
