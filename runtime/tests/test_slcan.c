/*
 * test_slcan.c - the SLCAN line parser, formatter and line assembly
 * (rt_slcan), the DBC frame mapping (rt_can_frames, round trips through the
 * code cantools generates), the SLCAN transport and the slcan driver over a
 * pseudo-terminal, and the socketcan driver's clean failure without AF_CAN.
 */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "rt_can_frames.h"
#include "rt_io.h"
#include "rt_slcan.h"
#include "svsdp_dbc.h"

#define MS 1000000LL

static void assert_close_(double a, double b, double tol, const char *ea, const char *file, int line)
{
    if (!(fabs(a - b) <= tol)) {
        print_error("%s = %.10g, expected %.10g (tol %.3g)\n", ea, a, b, tol);
        _fail(file, line);
    }
}
#define assert_close(a, b, tol) assert_close_((double)(a), (double)(b), (double)(tol), #a, __FILE__, __LINE__)

/* ---- helpers -------------------------------------------------------------- */

typedef struct {
    rt_can_frame_t frames[64];
    int n;
} sink_t;

static void collect(void *user, const rt_can_frame_t *f)
{
    sink_t *s = user;
    if (s->n < 64)
        s->frames[s->n] = *f;
    s->n++;
}

static void feed_str(rt_slcan_rx_t *rx, const char *s, sink_t *sink, rt_io_counters_t *c)
{
    rt_slcan_rx_feed(rx, s, strlen(s), collect, sink, c);
}

static rt_can_frame_t frame(uint32_t id, uint8_t dlc, const uint8_t *data)
{
    rt_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.dlc = dlc;
    if (data)
        memcpy(f.data, data, dlc);
    return f;
}

static rt_can_map_t map_1ms(void)
{
    rt_can_map_t m;
    char err[128];
    assert_int_equal(rt_can_map_init_params(&m, 1e-3, 3, err, sizeof err), 0);
    return m;
}

static rt_can_frame_t drive_feedback(double speed, double torque, unsigned status)
{
    struct svsdp_dbc_drive_feedback_t msg;
    rt_can_frame_t f = frame(SVSDP_DBC_DRIVE_FEEDBACK_FRAME_ID, 0, NULL);
    msg.speed = svsdp_dbc_drive_feedback_speed_encode(speed);
    msg.torque = svsdp_dbc_drive_feedback_torque_encode(torque);
    msg.status = svsdp_dbc_drive_feedback_status_encode((double)status);
    f.dlc = (uint8_t)svsdp_dbc_drive_feedback_pack(f.data, &msg, sizeof f.data);
    return f;
}

static rt_can_frame_t pressures(double pA, double pB)
{
    struct svsdp_dbc_chamber_pressures_t msg;
    rt_can_frame_t f = frame(SVSDP_DBC_CHAMBER_PRESSURES_FRAME_ID, 0, NULL);
    msg.pressure_a = svsdp_dbc_chamber_pressures_pressure_a_encode(pA);
    msg.pressure_b = svsdp_dbc_chamber_pressures_pressure_b_encode(pB);
    f.dlc = (uint8_t)svsdp_dbc_chamber_pressures_pack(f.data, &msg, sizeof f.data);
    return f;
}

static rt_can_frame_t position_raw(uint32_t raw)
{
    struct svsdp_dbc_position_t msg;
    rt_can_frame_t f = frame(SVSDP_DBC_POSITION_FRAME_ID, 0, NULL);
    msg.position = raw;
    f.dlc = (uint8_t)svsdp_dbc_position_pack(f.data, &msg, sizeof f.data);
    return f;
}

static rt_can_frame_t position(double x)
{
    return position_raw(svsdp_dbc_position_position_encode(x + 0.5e-6));
}

/* ---- parser / formatter ----------------------------------------------------- */

static void test_parse_valid_lines(void **state)
{
    (void)state;
    rt_can_frame_t f;
    unsigned st = 0;
    const char *l;

    l = "t1803A1B2C3";
    assert_int_equal(rt_slcan_parse_line(l, strlen(l), &f, &st), RT_SLCAN_LINE_FRAME);
    assert_int_equal(f.id, 0x180);
    assert_int_equal(f.dlc, 3);
    assert_int_equal(f.data[0], 0xA1);
    assert_int_equal(f.data[1], 0xB2);
    assert_int_equal(f.data[2], 0xC3);
    assert_int_equal(f.data[3], 0);

    l = "t7ff0";
    assert_int_equal(rt_slcan_parse_line(l, strlen(l), &f, &st), RT_SLCAN_LINE_FRAME);
    assert_int_equal(f.id, 0x7FF);
    assert_int_equal(f.dlc, 0);

    l = "t18208deadbeefcafe0102"; /* lower case hex + time stamp */
    assert_int_equal(rt_slcan_parse_line(l, strlen(l), &f, &st), RT_SLCAN_LINE_MALFORMED);
    l = "t1828deadbeefcafe0102";
    assert_int_equal(rt_slcan_parse_line(l, strlen(l), &f, &st), RT_SLCAN_LINE_FRAME);
    assert_int_equal(f.dlc, 8);
    assert_int_equal(f.data[0], 0xDE);
    assert_int_equal(f.data[7], 0x02);
    l = "t1828deadbeefcafe01021A2B"; /* + time stamp */
    assert_int_equal(rt_slcan_parse_line(l, strlen(l), &f, &st), RT_SLCAN_LINE_FRAME);
    assert_int_equal(f.data[7], 0x02);

    l = "T1FFFFFFF211FF";
    assert_int_equal(rt_slcan_parse_line(l, strlen(l), &f, &st), RT_SLCAN_LINE_FRAME);
    assert_int_equal(f.id, RT_CAN_EFF_FLAG | 0x1FFFFFFFu);
    assert_int_equal(f.dlc, 2);
    assert_int_equal(f.data[1], 0xFF);

    l = "r1238";
    assert_int_equal(rt_slcan_parse_line(l, strlen(l), &f, &st), RT_SLCAN_LINE_FRAME);
    assert_int_equal(f.id, RT_CAN_RTR_FLAG | 0x123u);
    assert_int_equal(f.dlc, 8);
    l = "R000001230";
    assert_int_equal(rt_slcan_parse_line(l, strlen(l), &f, &st), RT_SLCAN_LINE_FRAME);
    assert_int_equal(f.id, RT_CAN_RTR_FLAG | RT_CAN_EFF_FLAG | 0x123u);

    l = "F0A";
    assert_int_equal(rt_slcan_parse_line(l, strlen(l), &f, &st), RT_SLCAN_LINE_STATUS);
    assert_int_equal(st, 0x0A);

    const char *ignored[] = {"", "z", "Z", "S8", "s031C", "O", "L", "C", "V", "V1013", "v", "N", "NA123",
                             "F", "Z1", "M00000000", "mFFFFFFFF", "Q0", "A1", "Y2", "W2"};
    for (size_t i = 0; i < sizeof ignored / sizeof ignored[0]; i++)
        assert_int_equal(rt_slcan_parse_line(ignored[i], strlen(ignored[i]), &f, &st), RT_SLCAN_LINE_IGNORED);
}

static void test_format_round_trip(void **state)
{
    (void)state;
    char buf[RT_SLCAN_FRAME_LINE_MAX];
    unsigned seed = 12345;
    for (int k = 0; k < 2000; k++) {
        seed = seed * 1103515245u + 12345u;
        int kind = (int)((seed >> 8) % 4u);   /* t, T, r, R */
        rt_can_frame_t f;
        memset(&f, 0, sizeof f);
        f.dlc = (uint8_t)((seed >> 16) % 9u);
        seed = seed * 1103515245u + 12345u;
        if (kind & 1)
            f.id = RT_CAN_EFF_FLAG | (seed & RT_CAN_EFF_MASK);
        else
            f.id = seed & RT_CAN_SFF_MASK;
        if (kind & 2)
            f.id |= RT_CAN_RTR_FLAG;
        else
            for (int i = 0; i < f.dlc; i++)
                f.data[i] = (uint8_t)(seed >> (i % 4 * 8)) ^ (uint8_t)(k + i);
        size_t n = rt_slcan_format_frame(&f, buf, sizeof buf);
        assert_true(n > 0 && n <= RT_SLCAN_FRAME_LINE_MAX);
        assert_int_equal(buf[n - 1], '\r');
        rt_can_frame_t g;
        unsigned st;
        assert_int_equal(rt_slcan_parse_line(buf, n - 1, &g, &st), RT_SLCAN_LINE_FRAME);
        assert_int_equal(g.id, f.id);
        assert_int_equal(g.dlc, f.dlc);
        assert_memory_equal(g.data, f.data, sizeof f.data);
    }

    /* exact text */
    uint8_t d[3] = {0x01, 0xAB, 0xF0};
    rt_can_frame_t f = frame(0x100, 3, d);
    size_t n = rt_slcan_format_frame(&f, buf, sizeof buf);
    assert_int_equal(n, 12);
    assert_memory_equal(buf, "t100301ABF0\r", 12);
    uint8_t d8[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    f = frame(RT_CAN_EFF_FLAG | 0x1ABCDEFu, 8, d8);
    n = rt_slcan_format_frame(&f, buf, sizeof buf);
    assert_int_equal(n, RT_SLCAN_FRAME_LINE_MAX);
    assert_memory_equal(buf, "T01ABCDEF80102030405060708\r", n);

    /* invalid frames and short buffers */
    f = frame(0x800, 0, NULL);
    assert_int_equal(rt_slcan_format_frame(&f, buf, sizeof buf), 0);
    f = frame(0x100, 9, NULL);
    assert_int_equal(rt_slcan_format_frame(&f, buf, sizeof buf), 0);
    f = frame(RT_CAN_EFF_FLAG | 0x20000000u, 0, NULL);
    assert_int_equal(rt_slcan_format_frame(&f, buf, sizeof buf), 0);
    f = frame(0x100, 3, d);
    assert_int_equal(rt_slcan_format_frame(&f, buf, 11), 0);
}

/* Every line of this list is malformed and must be counted, not crash and
 * not produce a frame; the valid line after each proves the parser is in
 * step again. */
static void test_malformed_torture(void **state)
{
    (void)state;
    static const char *bad[] = {
        "t", "t1", "t10", "t100", "t100X", "t1009", "t100900", "t1003", "t1003AABB", "t1003AABBCCD",
        "t1003AABBCCDD", "t1003AABBCCDDE", "t1003AABBCCDDEEF", "t1003AABBCCXYZW", "tG003AABBCC",
        "t8003AABBCC", "tFFF0", "t 1003AABBCC", " t1003AABBCC", "t1003AA BBCC", "t-1003AABBCC",
        "t1003+ABBCC", "T", "T1234567", "T12345678", "T123456789", "T20000000" "0", "TFFFFFFFF0",
        "T1234567X0", "T12345678200", "r", "r100", "r1009", "r1003AA", "r100312345", "R12345678",
        "R123456789AB", "d1008" "0011223344556677", "D123456780", "b1000", "B123456780", "x", "?",
        "1", "E", "e", "FG", "F0", "F123", "FGG", "\x01", "\x7f", "O\x01", "S\x02", "t1003\x01\x02\x03",
        "\xff\xfe", "t10030A0B0C\xff", "Hello, world",
    };
    const size_t n_bad = sizeof bad / sizeof bad[0];
    rt_slcan_rx_t rx;
    rt_io_counters_t c;
    sink_t sink;
    memset(&c, 0, sizeof c);
    memset(&sink, 0, sizeof sink);
    rt_slcan_rx_init(&rx);
    for (size_t i = 0; i < n_bad; i++) {
        rt_can_frame_t f;
        unsigned st;
        if (rt_slcan_parse_line(bad[i], strlen(bad[i]), &f, &st) != RT_SLCAN_LINE_MALFORMED)
            fail_msg("not rejected: '%s'", bad[i]);
        feed_str(&rx, bad[i], &sink, &c);
        feed_str(&rx, "\r", &sink, &c);
        feed_str(&rx, "t1012AABB\r", &sink, &c);
    }
    assert_int_equal(c.malformed, n_bad);
    assert_int_equal(sink.n, (int)n_bad);
    assert_int_equal(c.rx_frames, n_bad);
    for (int i = 0; i < sink.n && i < 64; i++) {
        assert_int_equal(sink.frames[i].id, 0x101);
        assert_int_equal(sink.frames[i].dlc, 2);
    }
    assert_int_equal(c.overflow, 0);
    assert_int_equal(c.tx_errors, 0);

    /* random bytes never crash; every produced frame is well formed */
    unsigned seed = 7;
    char junk[4096];
    for (size_t i = 0; i < sizeof junk; i++) {
        seed = seed * 1103515245u + 12345u;
        junk[i] = (char)(seed >> 16);
    }
    rt_slcan_rx_feed(&rx, junk, sizeof junk, collect, &sink, &c);
    assert_true(c.malformed > n_bad);
}

static void test_overlong_line_and_split_feed(void **state)
{
    (void)state;
    rt_slcan_rx_t rx;
    rt_io_counters_t c;
    sink_t sink;
    memset(&c, 0, sizeof c);
    memset(&sink, 0, sizeof sink);
    rt_slcan_rx_init(&rx);

    char longline[200];
    memset(longline, 'A', sizeof longline);
    longline[0] = 't';
    rt_slcan_rx_feed(&rx, longline, sizeof longline, collect, &sink, &c);
    assert_int_equal(c.overflow, 1);
    rt_slcan_rx_feed(&rx, longline, sizeof longline, collect, &sink, &c); /* still the same line */
    assert_int_equal(c.overflow, 1);
    feed_str(&rx, "\rt1803010203\r", &sink, &c);
    assert_int_equal(c.overflow, 1);
    assert_int_equal(c.malformed, 0);
    assert_int_equal(sink.n, 1);
    assert_int_equal(sink.frames[0].id, 0x180);

    /* exactly RT_SLCAN_LINE_MAX characters is still a line (a frame with time stamp) */
    const char *max = "T1FFFFFFF80102030405060708ABCD";
    assert_int_equal(strlen(max), RT_SLCAN_LINE_MAX);
    feed_str(&rx, max, &sink, &c);
    feed_str(&rx, "\r", &sink, &c);
    assert_int_equal(sink.n, 2);
    assert_int_equal(c.overflow, 0 + 1);
    /* one more character overflows */
    feed_str(&rx, "T1FFFFFFF80102030405060708ABCDE\r", &sink, &c);
    assert_int_equal(c.overflow, 2);
    assert_int_equal(sink.n, 2);

    /* byte by byte, with "\r\n" terminators */
    const char *s = "t1813001122\r\nt18230A0B0C\r\n";
    for (size_t i = 0; i < strlen(s); i++)
        rt_slcan_rx_feed(&rx, s + i, 1, collect, &sink, &c);
    assert_int_equal(sink.n, 4);
    assert_int_equal(sink.frames[3].id, 0x182);
    assert_int_equal(sink.frames[3].data[2], 0x0C);
    assert_int_equal(c.malformed, 0);
    assert_int_equal(c.rx_frames, 4);
}

static void test_bel_status_and_host_lines(void **state)
{
    (void)state;
    rt_slcan_rx_t rx;
    rt_io_counters_t c;
    sink_t sink;
    memset(&c, 0, sizeof c);
    memset(&sink, 0, sizeof sink);
    rt_slcan_rx_init(&rx);

    /* what python-can's slcan writes when it opens and closes */
    feed_str(&rx, "C\rS8\r\rO\rO\rC\r", &sink, &c);
    /* acks, version and serial number replies, OK replies */
    feed_str(&rx, "z\rZ\rV1013\rN1234\r\r\r", &sink, &c);
    rt_io_counters_t zero;
    memset(&zero, 0, sizeof zero);
    assert_memory_equal(&c, &zero, sizeof c);
    assert_int_equal(sink.n, 0);

    feed_str(&rx, "\a", &sink, &c);
    assert_int_equal(c.tx_errors, 1);
    assert_int_equal(rx.bel, 1);
    assert_int_equal(c.malformed, 0);
    feed_str(&rx, "t18\a", &sink, &c);          /* a line cut short by BEL */
    assert_int_equal(c.tx_errors, 2);
    assert_int_equal(c.malformed, 1);
    feed_str(&rx, "t1810\r", &sink, &c);
    assert_int_equal(sink.n, 1);

    feed_str(&rx, "F00\r", &sink, &c);
    assert_int_equal(c.overflow, 0);
    feed_str(&rx, "F08\r", &sink, &c);          /* data overrun */
    assert_int_equal(c.overflow, 1);
    feed_str(&rx, "F01\r", &sink, &c);          /* receive FIFO full */
    assert_int_equal(c.overflow, 2);
    feed_str(&rx, "F02\r", &sink, &c);          /* transmit FIFO full */
    assert_int_equal(c.tx_errors, 3);
    assert_int_equal(rx.status_lines, 4);
    assert_int_equal(rx.last_status, 2);
}

static void test_bitrate_commands(void **state)
{
    (void)state;
    char cmd[3];
    static const struct { int bps; const char *cmd; } ok[] = {
        {10000, "S0"}, {20000, "S1"}, {50000, "S2"}, {100000, "S3"}, {125000, "S4"},
        {250000, "S5"}, {500000, "S6"}, {800000, "S7"}, {1000000, "S8"},
    };
    for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++) {
        assert_int_equal(rt_slcan_bitrate_command(ok[i].bps, cmd), 0);
        assert_string_equal(cmd, ok[i].cmd);
    }
    assert_int_equal(rt_slcan_bitrate_command(750000, cmd), -1);
    assert_int_equal(rt_slcan_bitrate_command(83300, cmd), -1);
    assert_int_equal(rt_slcan_bitrate_command(0, cmd), -1);
    assert_int_equal(rt_slcan_bitrate_command(-1, cmd), -1);
}

/* ---- frame mapping ---------------------------------------------------------- */

static void test_map_init_errors(void **state)
{
    (void)state;
    rt_can_map_t m;
    char err[160];
    assert_int_equal(rt_can_map_init_params(&m, 0.0, 3, err, sizeof err), -1);
    assert_non_null(strstr(err, "period"));
    assert_int_equal(rt_can_map_init_params(&m, NAN, 3, err, sizeof err), -1);
    assert_int_equal(rt_can_map_init_params(&m, 1e-3, 0, err, sizeof err), -1);
    assert_non_null(strstr(err, "timeout"));
    assert_int_equal(rt_can_map_init_params(&m, 1e-3, 3, err, sizeof err), 0);
    assert_int_equal(m.timeout_ns, 3 * MS);
    assert_int_equal(m.status_every, 10);
    assert_int_equal(m.hold_every, 10);         /* HoldValveCommand: 10 ms as well ... */
    assert_int_equal(m.hold_phase, 5);          /* ... half-way between two RuntimeStatus */
    assert_int_equal(rt_can_map_init_params(&m, 2e-3, 3, err, sizeof err), 0);
    assert_int_equal(m.status_every, 5);
    assert_int_equal(m.hold_every, 5);
    assert_int_equal(m.hold_phase, 2);
    assert_int_equal(rt_can_map_init_params(&m, 0.25e-3, 3, err, sizeof err), 0);
    assert_int_equal(m.status_every, 40);
    assert_int_equal(m.hold_every, 40);
    assert_int_equal(m.hold_phase, 20);
    assert_int_equal(rt_can_map_init_params(&m, 20e-3, 3, err, sizeof err), 0);
    assert_int_equal(m.status_every, 1);
    assert_int_equal(m.hold_every, 1);
    assert_int_equal(m.hold_phase, 0);
}

static void test_encode_outputs_round_trip(void **state)
{
    (void)state;
    rt_can_map_t m = map_1ms();
    rt_io_counters_t c;
    memset(&c, 0, sizeof c);
    rt_can_frame_t fr[RT_CAN_TX_MAX];
    static const double speeds[] = {0.0, 1.23, -1.23, 0.005, -0.005, 0.3, 123.456, -314.2, 320.0, -320.0};
    static const double valves[] = {0.0, 1.0, 0.3, 0.5, 0.12345, 0.99995, 1e-5, 0.7};
    int status_frames = 0, hold_frames = 0;
    for (uint32_t cycle = 0; cycle < 100; cycle++) {
        rt_outputs_t out = {
            .enable = (int)(cycle % 2),
            .wm_ref_radps = speeds[cycle % 10],
            .valve_a_cmd = valves[cycle % 8],
            .valve_b_cmd = valves[(cycle + 3) % 8],
            .hold_valve_a_cmd = valves[(cycle / 10 + 1) % 8],
            .hold_valve_b_cmd = valves[(cycle / 10 + 6) % 8],
            .state = (int)(cycle % 6),
            .faults = cycle * 7u,
            .cycle = cycle,
        };
        size_t n = rt_can_encode_outputs(&m, &out, fr, &c);
        /* RuntimeStatus in cycles 0 mod 10, HoldValveCommand in 5 mod 10 */
        assert_int_equal(n, cycle % 5 == 0 ? 3 : 2);

        assert_int_equal(fr[0].id, SVSDP_DBC_DRIVE_COMMAND_FRAME_ID);
        assert_int_equal(fr[0].dlc, SVSDP_DBC_DRIVE_COMMAND_LENGTH);
        struct svsdp_dbc_drive_command_t dc;
        assert_int_equal(svsdp_dbc_drive_command_unpack(&dc, fr[0].data, fr[0].dlc), 0);
        assert_int_equal(dc.enable, out.enable);
        assert_int_equal(dc.counter, cycle % 16);
        assert_close(svsdp_dbc_drive_command_speed_ref_decode(dc.speed_ref), out.wm_ref_radps, 0.005 + 1e-9);
        assert_true(svsdp_dbc_drive_command_speed_ref_is_in_range(dc.speed_ref));

        assert_int_equal(fr[1].id, SVSDP_DBC_VALVE_COMMAND_FRAME_ID);
        assert_int_equal(fr[1].dlc, SVSDP_DBC_VALVE_COMMAND_LENGTH);
        struct svsdp_dbc_valve_command_t vc;
        assert_int_equal(svsdp_dbc_valve_command_unpack(&vc, fr[1].data, fr[1].dlc), 0);
        assert_close(svsdp_dbc_valve_command_valve_a_decode(vc.valve_a), out.valve_a_cmd, 0.5e-4 + 1e-12);
        assert_close(svsdp_dbc_valve_command_valve_b_decode(vc.valve_b), out.valve_b_cmd, 0.5e-4 + 1e-12);

        if (n == 3 && cycle % 10 == 5) {
            assert_int_equal(fr[2].id, SVSDP_DBC_HOLD_VALVE_COMMAND_FRAME_ID);
            assert_int_equal(fr[2].id, 0x200);
            assert_int_equal(fr[2].dlc, SVSDP_DBC_HOLD_VALVE_COMMAND_LENGTH);
            assert_int_equal(fr[2].dlc, 4);
            struct svsdp_dbc_hold_valve_command_t hv;
            assert_int_equal(svsdp_dbc_hold_valve_command_unpack(&hv, fr[2].data, fr[2].dlc), 0);
            assert_close(svsdp_dbc_hold_valve_command_hold_valve_a_decode(hv.hold_valve_a), out.hold_valve_a_cmd,
                         0.5e-4 + 1e-12);
            assert_close(svsdp_dbc_hold_valve_command_hold_valve_b_decode(hv.hold_valve_b), out.hold_valve_b_cmd,
                         0.5e-4 + 1e-12);
            assert_true(svsdp_dbc_hold_valve_command_hold_valve_a_is_in_range(hv.hold_valve_a));
            assert_true(svsdp_dbc_hold_valve_command_hold_valve_b_is_in_range(hv.hold_valve_b));
            hold_frames++;
        } else if (n == 3) {
            assert_int_equal(fr[2].id, SVSDP_DBC_RUNTIME_STATUS_FRAME_ID);
            assert_int_equal(fr[2].dlc, SVSDP_DBC_RUNTIME_STATUS_LENGTH);
            struct svsdp_dbc_runtime_status_t rs;
            assert_int_equal(svsdp_dbc_runtime_status_unpack(&rs, fr[2].data, fr[2].dlc), 0);
            assert_int_equal(rs.state, out.state);
            assert_int_equal(rs.faults, out.faults);
            assert_int_equal(rs.cycle, cycle);
            assert_int_equal(rs.counter, status_frames % 16);
            status_frames++;
        }
    }
    assert_int_equal(status_frames, 10);
    assert_int_equal(hold_frames, 10);
    assert_int_equal(c.out_of_range, 0);

    /* rounding to nearest, not truncation: 0.3 -> 3000, 1.23 rad/s -> 123 */
    rt_outputs_t out = {.enable = 1, .wm_ref_radps = 1.23, .valve_a_cmd = 0.3, .valve_b_cmd = 1.0, .cycle = 1};
    rt_can_encode_outputs(&m, &out, fr, &c);
    struct svsdp_dbc_drive_command_t dc;
    struct svsdp_dbc_valve_command_t vc;
    svsdp_dbc_drive_command_unpack(&dc, fr[0].data, fr[0].dlc);
    svsdp_dbc_valve_command_unpack(&vc, fr[1].data, fr[1].dlc);
    assert_int_equal(dc.speed_ref, 123);
    assert_int_equal(vc.valve_a, 3000);
    assert_int_equal(vc.valve_b, 10000);
    out.wm_ref_radps = -0.3;
    rt_can_encode_outputs(&m, &out, fr, &c);
    svsdp_dbc_drive_command_unpack(&dc, fr[0].data, fr[0].dlc);
    assert_int_equal(dc.speed_ref, -30);
    /* the exact bytes: Enable bit 0, Counter bits 4..7, SpeedRef LE int16 */
    m.drive_counter = 5;
    out.wm_ref_radps = 1.0;                      /* raw 100 = 0x0064 */
    rt_can_encode_outputs(&m, &out, fr, &c);
    assert_int_equal(fr[0].data[0], 0x51);
    assert_int_equal(fr[0].data[1], 0x64);
    assert_int_equal(fr[0].data[2], 0x00);

    /* HoldValveCommand: rounded to nearest, exact bytes (LE uint16 each) */
    out.cycle = 15;
    out.hold_valve_a_cmd = 0.3;                  /* 3000 = 0x0BB8 */
    out.hold_valve_b_cmd = 0.99995;              /* 9999.5 -> 10000 = 0x2710 */
    assert_int_equal(rt_can_encode_outputs(&m, &out, fr, &c), 3);
    struct svsdp_dbc_hold_valve_command_t hv;
    svsdp_dbc_hold_valve_command_unpack(&hv, fr[2].data, fr[2].dlc);
    assert_int_equal(hv.hold_valve_a, 3000);
    assert_int_equal(hv.hold_valve_b, 10000);
    static const uint8_t want_hold[4] = {0xB8, 0x0B, 0x10, 0x27};
    assert_memory_equal(fr[2].data, want_hold, 4);
    assert_int_equal(c.out_of_range, 0);

    /* a 20 ms period reaches both 10 ms cycles: all four frames every cycle */
    char err[128];
    assert_int_equal(rt_can_map_init_params(&m, 20e-3, 3, err, sizeof err), 0);
    for (uint32_t cycle = 0; cycle < 3; cycle++) {
        out.cycle = cycle;
        assert_int_equal(rt_can_encode_outputs(&m, &out, fr, &c), RT_CAN_TX_MAX);
        assert_int_equal(fr[0].id, SVSDP_DBC_DRIVE_COMMAND_FRAME_ID);
        assert_int_equal(fr[1].id, SVSDP_DBC_VALVE_COMMAND_FRAME_ID);
        assert_int_equal(fr[2].id, SVSDP_DBC_RUNTIME_STATUS_FRAME_ID);
        assert_int_equal(fr[3].id, SVSDP_DBC_HOLD_VALVE_COMMAND_FRAME_ID);
        assert_memory_equal(fr[3].data, want_hold, 4);
    }
    assert_int_equal(RT_CAN_TX_MAX, 4);
    assert_int_equal(c.out_of_range, 0);
}

static void test_encode_out_of_range_is_safe(void **state)
{
    (void)state;
    rt_can_map_t m = map_1ms();
    rt_io_counters_t c;
    memset(&c, 0, sizeof c);
    rt_can_frame_t fr[RT_CAN_TX_MAX];
    struct svsdp_dbc_drive_command_t dc;
    struct svsdp_dbc_valve_command_t vc;
    struct svsdp_dbc_runtime_status_t rs;

    static const double bad_speeds[] = {NAN, INFINITY, -INFINITY, 320.01, -1e9, 1e300};
    for (size_t i = 0; i < sizeof bad_speeds / sizeof bad_speeds[0]; i++) {
        rt_outputs_t out = {.enable = 1, .wm_ref_radps = bad_speeds[i], .valve_a_cmd = 0.5,
                            .valve_b_cmd = 0.5, .cycle = 1};
        rt_can_encode_outputs(&m, &out, fr, &c);
        svsdp_dbc_drive_command_unpack(&dc, fr[0].data, fr[0].dlc);
        assert_int_equal(dc.enable, 0);
        assert_int_equal(dc.speed_ref, 0);
    }
    assert_int_equal(c.out_of_range, 6);

    static const double bad_valves[] = {NAN, -0.001, 1.001, INFINITY};
    for (size_t i = 0; i < sizeof bad_valves / sizeof bad_valves[0]; i++) {
        rt_outputs_t out = {.enable = 1, .wm_ref_radps = 10.0, .valve_a_cmd = bad_valves[i],
                            .valve_b_cmd = bad_valves[i], .cycle = 1};
        rt_can_encode_outputs(&m, &out, fr, &c);
        svsdp_dbc_drive_command_unpack(&dc, fr[0].data, fr[0].dlc);
        svsdp_dbc_valve_command_unpack(&vc, fr[1].data, fr[1].dlc);
        assert_int_equal(dc.enable, 1);
        assert_int_equal(vc.valve_a, 0);
        assert_int_equal(vc.valve_b, 0);
    }
    assert_int_equal(c.out_of_range, 6 + 8);

    rt_outputs_t out = {.state = 17, .faults = 0x10000u, .cycle = 0xFFFFFFFFu - 5u}; /* divisible by 10 */
    assert_int_equal(rt_can_encode_outputs(&m, &out, fr, &c), 3);
    svsdp_dbc_runtime_status_unpack(&rs, fr[2].data, fr[2].dlc);
    assert_int_equal(rs.state, SVSDP_DBC_RUNTIME_STATUS_STATE_FAULT_CHOICE);
    assert_int_equal(rs.faults, 0xFFFF);
    assert_int_equal(rs.cycle, 0xFFFFFFFFu - 5u);
    assert_int_equal(c.out_of_range, 6 + 8 + 2);

    /* load-hold valve commands: counted and sent as 0 (closed: the load
     * stays clamped), each valve on its own; the other frames unaffected */
    struct svsdp_dbc_hold_valve_command_t hv;
    static const double bad_holds[] = {NAN, -NAN, -0.001, 1.001, INFINITY, -INFINITY, -1e300};
    const size_t n_bad = sizeof bad_holds / sizeof bad_holds[0];
    for (size_t i = 0; i < n_bad; i++) {
        rt_outputs_t o = {.enable = 1, .wm_ref_radps = 10.0, .valve_a_cmd = 0.5, .valve_b_cmd = 0.5,
                          .hold_valve_a_cmd = bad_holds[i], .hold_valve_b_cmd = bad_holds[i], .cycle = 5};
        assert_int_equal(rt_can_encode_outputs(&m, &o, fr, &c), 3);
        svsdp_dbc_drive_command_unpack(&dc, fr[0].data, fr[0].dlc);
        svsdp_dbc_valve_command_unpack(&vc, fr[1].data, fr[1].dlc);
        assert_int_equal(dc.enable, 1);
        assert_int_equal(dc.speed_ref, 1000);
        assert_int_equal(vc.valve_a, 5000);
        assert_int_equal(vc.valve_b, 5000);
        assert_int_equal(fr[2].id, SVSDP_DBC_HOLD_VALVE_COMMAND_FRAME_ID);
        assert_int_equal(fr[2].dlc, SVSDP_DBC_HOLD_VALVE_COMMAND_LENGTH);
        assert_int_equal(svsdp_dbc_hold_valve_command_unpack(&hv, fr[2].data, fr[2].dlc), 0);
        assert_int_equal(hv.hold_valve_a, 0);
        assert_int_equal(hv.hold_valve_b, 0);
        static const uint8_t zero4[4] = {0, 0, 0, 0};
        assert_memory_equal(fr[2].data, zero4, 4);
    }
    assert_int_equal(c.out_of_range, 6 + 8 + 2 + 2 * n_bad);
    rt_outputs_t o = {.enable = 1, .hold_valve_a_cmd = 1.0, .hold_valve_b_cmd = NAN, .cycle = 15};
    assert_int_equal(rt_can_encode_outputs(&m, &o, fr, &c), 3);
    svsdp_dbc_hold_valve_command_unpack(&hv, fr[2].data, fr[2].dlc);
    assert_int_equal(hv.hold_valve_a, 10000);   /* A open as commanded, B closed */
    assert_int_equal(hv.hold_valve_b, 0);
    assert_int_equal(c.out_of_range, 6 + 8 + 2 + 2 * n_bad + 1);
    /* the range ends themselves are fine */
    o.hold_valve_a_cmd = 0.0;
    o.hold_valve_b_cmd = 1.0;
    rt_can_encode_outputs(&m, &o, fr, &c);
    svsdp_dbc_hold_valve_command_unpack(&hv, fr[2].data, fr[2].dlc);
    assert_int_equal(hv.hold_valve_a, 0);
    assert_int_equal(hv.hold_valve_b, 10000);
    assert_int_equal(c.out_of_range, 6 + 8 + 2 + 2 * n_bad + 1);
    /* a cycle without the frame does not look at the hold commands */
    o.hold_valve_a_cmd = NAN;
    o.cycle = 16;
    assert_int_equal(rt_can_encode_outputs(&m, &o, fr, &c), 2);
    assert_int_equal(c.out_of_range, 6 + 8 + 2 + 2 * n_bad + 1);
}

static void test_decode_inputs_round_trip(void **state)
{
    (void)state;
    rt_can_map_t m = map_1ms();
    rt_io_counters_t c;
    memset(&c, 0, sizeof c);
    rt_inputs_t in;
    memset(&in, 0, sizeof in);

    rt_can_frame_t f = drive_feedback(-123.45, 42.0, 0x05);
    assert_int_equal(f.dlc, SVSDP_DBC_DRIVE_FEEDBACK_LENGTH);
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_ACCEPTED);
    assert_close(in.wm_radps, -123.45, 0.01);
    assert_close(in.torque_Nm, 42.0, 0.01);
    assert_int_equal(in.drive_status, 5);

    f = pressures(30e5, 250e5);
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_ACCEPTED);
    assert_close(in.pA_Pa, 30e5, 1000);
    assert_close(in.pB_Pa, 250e5, 1000);
    f = pressures(-1e5, 400e5);                  /* the range ends */
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_ACCEPTED);
    assert_close(in.pA_Pa, -1e5, 1e-6);
    assert_close(in.pB_Pa, 400e5, 1e-6);

    f = position(0.3502);
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_ACCEPTED);
    assert_close(in.x_m, 0.3502, 1e-6);
    f = position_raw(1000000);                  /* 1 m, the end of the range */
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_ACCEPTED);
    assert_close(in.x_m, 1.0, 1e-12);

    /* exact bytes of a hand-made frame: Speed 0x0102 = 2.58 rad/s, Torque -1 = -0.01 Nm */
    uint8_t d[5] = {0x02, 0x01, 0xFF, 0xFF, 0x80};
    f = frame(0x180, 5, d);
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_ACCEPTED);
    assert_close(in.wm_radps, 2.58, 1e-12);
    assert_close(in.torque_Nm, -0.01, 1e-12);
    assert_int_equal(in.drive_status, 0x80);

    rt_can_update_stale(&m, 1 * MS, &in, &c);
    assert_int_equal(in.stale, 0);
    rt_io_counters_t zero;
    memset(&zero, 0, sizeof zero);
    assert_memory_equal(&c, &zero, sizeof c);
}

static void test_rejected_frames_never_change_inputs(void **state)
{
    (void)state;
    rt_can_map_t m = map_1ms();
    rt_io_counters_t c;
    memset(&c, 0, sizeof c);
    rt_inputs_t in;
    memset(&in, 0, sizeof in);
    in.x_m = 0.1;
    in.pA_Pa = 2e6;
    in.pB_Pa = 3e6;
    in.wm_radps = 5.0;
    in.torque_Nm = 1.0;
    in.drive_status = 1;
    const rt_inputs_t before = in;
    const rt_can_map_t map_before = m;

    uint8_t d8[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    rt_can_frame_t f;

    /* unknown IDs, extended and remote frames of known IDs */
    static const uint32_t unknown[] = {0x000, 0x183, 0x17F, 0x7FF, 0x201, 0x301,
                                       RT_CAN_EFF_FLAG | 0x180, RT_CAN_EFF_FLAG | 0x181,
                                       RT_CAN_RTR_FLAG | 0x180, RT_CAN_RTR_FLAG | 0x182};
    for (size_t i = 0; i < sizeof unknown / sizeof unknown[0]; i++) {
        f = frame(unknown[i], 5, d8);
        assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_UNKNOWN_ID);
    }
    assert_int_equal(c.unknown_id, 10);

    /* wrong DLC: shorter and longer than the DBC's */
    static const struct { uint32_t id; uint8_t dlc; } wrong[] = {
        {0x180, 0}, {0x180, 4}, {0x180, 6}, {0x180, 8}, {0x181, 3}, {0x181, 5},
        {0x181, 8}, {0x182, 2}, {0x182, 4}, {0x182, 8}, {0x182, 0},
    };
    for (size_t i = 0; i < sizeof wrong / sizeof wrong[0]; i++) {
        f = frame(wrong[i].id, wrong[i].dlc, d8);
        assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_WRONG_DLC);
    }
    assert_int_equal(c.wrong_dlc, 11);
    f = frame(0x180, 5, d8);
    f.dlc = 9;                                  /* not from our transports, but never read beyond 8 */
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_WRONG_DLC);
    assert_int_equal(c.wrong_dlc, 12);

    /* out of range: raw values just outside the DBC's min/max */
    f = position_raw(1000001);
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_OUT_OF_RANGE);
    f = position_raw(0xFFFFFF);
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_OUT_OF_RANGE);
    uint8_t p[4] = {0xA5, 0x9C, 0x00, 0x00};   /* PressureA raw 40101 > 40100 */
    f = frame(0x181, 4, p);
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_OUT_OF_RANGE);
    uint8_t pb[4] = {0x00, 0x00, 0xFF, 0xFF};  /* PressureB raw 65535 */
    f = frame(0x181, 4, pb);
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_OUT_OF_RANGE);
    uint8_t s1[5] = {0x01, 0x7D, 0x00, 0x00, 0x00};  /* Speed raw 32001 */
    f = frame(0x180, 5, s1);
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_OUT_OF_RANGE);
    uint8_t s2[5] = {0x00, 0x80, 0x00, 0x00, 0x00};  /* Speed raw -32768 */
    f = frame(0x180, 5, s2);
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_OUT_OF_RANGE);
    uint8_t t1[5] = {0x00, 0x00, 0x11, 0x27, 0x00};  /* Torque raw 10001 */
    f = frame(0x180, 5, t1);
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_OUT_OF_RANGE);
    assert_int_equal(c.out_of_range, 7);

    assert_memory_equal(&in, &before, sizeof in);
    assert_memory_equal(m.last_ns, map_before.last_ns, sizeof m.last_ns);
    assert_int_equal(m.received, 0);
    rt_can_update_stale(&m, 1 * MS, &in, &c);
    assert_int_equal(in.stale, RT_STALE_DRIVE | RT_STALE_PRESSURES | RT_STALE_POSITION);

    /* the runtime's own frames from the bus: ignored, not an error */
    f = frame(0x100, 3, d8);
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_NOT_INPUT);
    f = frame(0x300, 8, d8);
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_NOT_INPUT);
    f = frame(0x200, 4, d8);                    /* HoldValveCommand */
    assert_int_equal(rt_can_decode_frame(&m, &f, 1 * MS, &in, &c), RT_CAN_RX_NOT_INPUT);
    assert_int_equal(m.not_input, 3);
    assert_int_equal(c.unknown_id + c.wrong_dlc + c.out_of_range, 10 + 12 + 7);
    in.stale = before.stale;
    assert_memory_equal(&in, &before, sizeof in);
}

static void test_stale_detection(void **state)
{
    (void)state;
    rt_can_map_t m = map_1ms();                 /* timeout 3 periods = 3 ms */
    rt_io_counters_t c;
    memset(&c, 0, sizeof c);
    rt_inputs_t in;
    memset(&in, 0, sizeof in);
    const unsigned all = RT_STALE_DRIVE | RT_STALE_PRESSURES | RT_STALE_POSITION;
    const int64_t t0 = 1000 * MS;

    /* nothing received yet: stale, but the timeout is counted only when it expired */
    rt_can_update_stale(&m, t0, &in, &c);
    assert_int_equal(in.stale, all);
    assert_int_equal(c.timeouts, 0);
    rt_can_update_stale(&m, t0 + 1 * MS, &in, &c);
    rt_can_update_stale(&m, t0 + 2 * MS, &in, &c);
    rt_can_update_stale(&m, t0 + 3 * MS, &in, &c);
    assert_int_equal(c.timeouts, 0);
    rt_can_update_stale(&m, t0 + 3 * MS + 1, &in, &c);
    assert_int_equal(in.stale, all);
    assert_int_equal(c.timeouts, 3);
    rt_can_update_stale(&m, t0 + 10 * MS, &in, &c);
    assert_int_equal(c.timeouts, 3);            /* counted once per appearance */

    /* frames arrive: fresh */
    rt_can_frame_t fd = drive_feedback(1.0, 0.0, 0), fp = pressures(1e6, 1e6), fx = position(0.2);
    int64_t t = t0 + 11 * MS;
    rt_can_decode_frame(&m, &fd, t, &in, &c);
    rt_can_decode_frame(&m, &fp, t, &in, &c);
    rt_can_update_stale(&m, t, &in, &c);
    assert_int_equal(in.stale, RT_STALE_POSITION);
    rt_can_decode_frame(&m, &fx, t, &in, &c);
    rt_can_update_stale(&m, t, &in, &c);
    assert_int_equal(in.stale, 0);

    /* 1 kHz traffic with the position missing from t + 5 ms on */
    for (int k = 1; k <= 20; k++) {
        int64_t now = t + k * MS;
        rt_can_decode_frame(&m, &fd, now, &in, &c);
        rt_can_decode_frame(&m, &fp, now, &in, &c);
        if (k <= 5)
            rt_can_decode_frame(&m, &fx, now, &in, &c);
        rt_can_update_stale(&m, now, &in, &c);
        if (k <= 8)
            assert_int_equal(in.stale, 0);      /* age 3 ms at k = 8 is not yet a timeout */
        else
            assert_int_equal(in.stale, RT_STALE_POSITION);
    }
    assert_int_equal(c.timeouts, 4);

    /* the position comes back, then stops again: one more timeout */
    int64_t now = t + 21 * MS;
    rt_can_decode_frame(&m, &fx, now, &in, &c);
    rt_can_update_stale(&m, now, &in, &c);
    assert_int_equal(in.stale, 0);
    assert_int_equal(c.timeouts, 4);
    rt_can_update_stale(&m, t + 22 * MS, &in, &c);
    rt_can_update_stale(&m, t + 23 * MS + 1, &in, &c); /* drive and pressures stopped at t + 20 ms */
    assert_int_equal(in.stale, RT_STALE_DRIVE | RT_STALE_PRESSURES);
    assert_int_equal(c.timeouts, 4 + 2);
    rt_can_update_stale(&m, t + 24 * MS + 1, &in, &c);
    assert_int_equal(in.stale, all);
    assert_int_equal(c.timeouts, 4 + 3);

    /* a rejected frame does not refresh */
    rt_can_frame_t bad = position_raw(2000000);
    rt_can_decode_frame(&m, &bad, t + 25 * MS, &in, &c);
    rt_can_update_stale(&m, t + 25 * MS, &in, &c);
    assert_int_equal(in.stale, all);

    /* a late cycle (the machine stalled the runtime) is no timeout by itself:
     * a peer that answers the runtime's frames cannot be fresher than its
     * last cycle; the timeout needs input_timeout_periods cycles too */
    int64_t late = t + 40 * MS;
    rt_can_decode_frame(&m, &fd, late, &in, &c);
    rt_can_decode_frame(&m, &fp, late, &in, &c);
    rt_can_decode_frame(&m, &fx, late, &in, &c);
    rt_can_update_stale(&m, late, &in, &c);
    assert_int_equal(in.stale, 0);
    const uint64_t timeouts = c.timeouts;
    rt_can_update_stale(&m, late + 10 * MS, &in, &c); /* 10 ms late, nothing new */
    assert_int_equal(in.stale, 0);
    rt_can_update_stale(&m, late + 11 * MS, &in, &c);
    assert_int_equal(in.stale, 0);
    rt_can_update_stale(&m, late + 12 * MS, &in, &c); /* the third cycle without a frame */
    assert_int_equal(in.stale, all);
    assert_int_equal(c.timeouts, timeouts + 3);
}

/* ---- transport and driver over a pseudo-terminal ----------------------------- */

typedef struct {
    int master;
    char slave[128];
} pty_t;

static pty_t open_pty(void)
{
    pty_t p;
    p.master = posix_openpt(O_RDWR | O_NOCTTY);
    assert_true(p.master >= 0);
    assert_int_equal(grantpt(p.master), 0);
    assert_int_equal(unlockpt(p.master), 0);
    assert_int_equal(ptsname_r(p.master, p.slave, sizeof p.slave), 0);
    return p;
}

/* Read what is available on the master within timeout_ms (appends). */
static size_t read_master(int fd, char *buf, size_t size, int timeout_ms)
{
    size_t n = 0;
    struct pollfd pf = {.fd = fd, .events = POLLIN};
    while (n < size && poll(&pf, 1, timeout_ms) > 0) {
        ssize_t r = read(fd, buf + n, size - n);
        if (r <= 0)
            break;
        n += (size_t)r;
        timeout_ms = 20;
    }
    return n;
}

static void write_master(int fd, const char *s)
{
    size_t n = strlen(s);
    assert_int_equal(write(fd, s, n), (ssize_t)n);
}

static int64_t now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static void test_transport_open_errors(void **state)
{
    (void)state;
    rt_slcan_t s;
    char err[256];
    assert_int_equal(rt_slcan_open(&s, "/dev/null", 750000, err, sizeof err), -1);
    assert_non_null(strstr(err, "bitrate 750000"));
    assert_int_equal(rt_slcan_open(&s, "", 1000000, err, sizeof err), -1);
    assert_non_null(strstr(err, "no serial device"));
    assert_int_equal(rt_slcan_open(&s, "/nonexistent/tty", 1000000, err, sizeof err), -1);
    assert_non_null(strstr(err, "cannot open /nonexistent/tty"));
    assert_int_equal(rt_slcan_open(&s, "/dev/null", 1000000, err, sizeof err), -1);
    assert_non_null(strstr(err, "not a serial device"));
    assert_int_equal(rt_slcan_open(&s, "/dev/null@12345", 1000000, err, sizeof err), -1);
    assert_non_null(strstr(err, "serial speed '12345'"));
}

static void test_transport_over_pty(void **state)
{
    (void)state;
    pty_t p = open_pty();
    rt_slcan_t s;
    char err[256];
    char dev[160];
    snprintf(dev, sizeof dev, "%s@115200", p.slave);
    int64_t t = now_ms();
    assert_int_equal(rt_slcan_open(&s, dev, 1000000, err, sizeof err), 0);
    assert_true(now_ms() - t < 1000);

    char buf[4096];
    size_t n = read_master(p.master, buf, sizeof buf, 100);
    assert_int_equal(n, 7);
    assert_memory_equal(buf, "C\rS8\rO\r", 7);

    /* receive: frames split across reads, a host's set-up lines, garbage */
    rt_io_counters_t c;
    memset(&c, 0, sizeof c);
    sink_t sink;
    memset(&sink, 0, sizeof sink);
    write_master(p.master, "C\rS8\r\rO\rt18050102030405\rt1814000102");
    usleep(20000);
    rt_slcan_poll(&s, 4096, collect, &sink, &c);
    assert_int_equal(sink.n, 1);
    write_master(p.master, "03\rgarbage\rt1823000001\r");
    usleep(20000);
    rt_slcan_poll(&s, 4096, collect, &sink, &c);
    assert_int_equal(sink.n, 3);
    assert_int_equal(c.rx_frames, 3);
    assert_int_equal(c.malformed, 1);
    assert_int_equal(sink.frames[1].id, 0x181);
    assert_int_equal(sink.frames[2].data[2], 0x01);
    rt_slcan_poll(&s, 4096, collect, &sink, &c);   /* nothing: returns at once */
    assert_int_equal(sink.n, 3);
    assert_int_equal(s.rx_errors, 0);

    /* transmit */
    uint8_t d[3] = {0x01, 0x02, 0x03};
    rt_can_frame_t fr[2] = {frame(0x100, 3, d), frame(0x101, 0, NULL)};
    assert_int_equal(rt_slcan_send(&s, fr, 2, &c), 2);
    n = read_master(p.master, buf, sizeof buf, 100);
    assert_int_equal(n, 18);
    assert_memory_equal(buf, "t1003010203\rt1010\r", 18);
    assert_int_equal(c.tx_frames, 2);

    /* nobody reads: the pty fills up; send never blocks, counts tx_errors,
     * and the stream stays in step (only whole lines reach the reader) */
    uint8_t d8[8] = {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88};
    rt_can_frame_t big[3] = {frame(0x100, 8, d8), frame(0x101, 8, d8), frame(0x300, 8, d8)};
    uint64_t sent = 0;
    int64_t t_start = now_ms();
    for (int i = 0; i < 20000 && c.tx_errors < 300; i++)
        sent += rt_slcan_send(&s, big, 3, &c);
    assert_true(now_ms() - t_start < 2000);
    assert_true(c.tx_errors >= 300);
    assert_true(sent > 0);
    /* drain the master and parse it as a reader would */
    rt_slcan_rx_t rx;
    rt_slcan_rx_init(&rx);
    rt_io_counters_t rc;
    memset(&rc, 0, sizeof rc);
    sink_t got;
    memset(&got, 0, sizeof got);
    for (int round = 0; round < 50; round++) {
        n = read_master(p.master, buf, sizeof buf, 20);
        rt_slcan_rx_feed(&rx, buf, n, collect, &got, &rc);
        rt_can_frame_t none[1];
        rt_slcan_send(&s, none, 0, &c);        /* lets a pending line finish */
        if (n == 0 && s.pending_len == 0)
            break;
    }
    assert_int_equal(s.pending_len, 0);
    assert_int_equal(rc.malformed, 0);
    assert_int_equal(rc.overflow, 0);
    assert_int_equal(rx.len, 0);               /* no half line left */
    /* whole frames + the partly written ones (finished later) */
    assert_true(rc.rx_frames >= sent);
    assert_true(rc.rx_frames <= sent + (c.tx_errors - 0));

    /* after the jam, frames flow again */
    memset(&c, 0, sizeof c);
    assert_int_equal(rt_slcan_send(&s, fr, 2, &c), 2);
    n = read_master(p.master, buf, sizeof buf, 100);
    assert_int_equal(n, 18);

    rt_slcan_close(&s);
    n = read_master(p.master, buf, sizeof buf, 100);
    assert_int_equal(n, 2);
    assert_memory_equal(buf, "C\r", 2);
    close(p.master);
}

/* An adapter that answers: OK to everything, BEL to "S8" when refuse_s8. */
typedef struct {
    int master;
    int refuse_s8;
    char seen[64];
    size_t n;
} adapter_t;

static void *adapter_thread(void *arg)
{
    adapter_t *a = arg;
    char line[16];
    size_t len = 0;
    int64_t end = now_ms() + 2000;
    int replies = 0;
    while (now_ms() < end && replies < 3) {
        char b;
        struct pollfd pf = {.fd = a->master, .events = POLLIN};
        if (poll(&pf, 1, 50) <= 0 || read(a->master, &b, 1) != 1)
            continue;
        if (a->n < sizeof a->seen)
            a->seen[a->n++] = b;
        if (b != '\r') {
            if (len < sizeof line)
                line[len++] = b;
            continue;
        }
        const char *reply = a->refuse_s8 && len == 2 && line[0] == 'S' && line[1] == '8' ? "\a" : "\r";
        if (write(a->master, reply, 1) != 1 || reply[0] == '\a')
            break;
        replies++;
        len = 0;
    }
    return NULL;
}

static void test_transport_adapter_replies(void **state)
{
    (void)state;
    for (int refuse = 0; refuse <= 1; refuse++) {
        pty_t p = open_pty();
        adapter_t a = {.master = p.master, .refuse_s8 = refuse};
        pthread_t th;
        /* the slave must exist in raw mode before the adapter reads; the
         * thread only reads what the runtime writes after tcflush */
        assert_int_equal(pthread_create(&th, NULL, adapter_thread, &a), 0);
        rt_slcan_t s;
        char err[256] = "";
        int64_t t = now_ms();
        int rc = rt_slcan_open(&s, p.slave, 1000000, err, sizeof err);
        int64_t dt = now_ms() - t;
        if (refuse) {
            assert_int_equal(rc, -1);
            assert_non_null(strstr(err, "refused 'S8'"));
        } else {
            assert_int_equal(rc, 0);
            assert_true(dt < 100);                 /* answered: no 50 ms waits */
            rt_slcan_close(&s);
        }
        pthread_join(th, NULL);
        assert_true(a.n >= 5);
        assert_memory_equal(a.seen, "C\rS8\r", 5);
        close(p.master);
    }
}

static rt_config_t cfg_1ms(void)
{
    static rt_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.period_s = 1e-3;
    cfg.input_timeout_periods = 3;
    cfg.can_bitrate_bps = 1000000;
    return cfg;
}

static void test_driver_over_pty(void **state)
{
    (void)state;
    rt_config_t cfg = cfg_1ms();
    pty_t p = open_pty();
    void *ctx = NULL;
    char err[256];
    assert_string_equal(rt_io_slcan.name, "slcan");
    cfg.can_bitrate_bps = 750000;
    assert_int_equal(rt_io_slcan.open(&ctx, &cfg, p.slave, err, sizeof err), -1);
    assert_non_null(strstr(err, "750000"));
    assert_null(ctx);
    cfg.period_s = 0.0;
    cfg.can_bitrate_bps = 1000000;
    assert_int_equal(rt_io_slcan.open(&ctx, &cfg, p.slave, err, sizeof err), -1);
    assert_non_null(strstr(err, "period"));
    cfg = cfg_1ms();
    assert_int_equal(rt_io_slcan.open(&ctx, &cfg, p.slave, err, sizeof err), 0);
    char buf[4096];
    read_master(p.master, buf, sizeof buf, 100);   /* C S8 O */

    rt_inputs_t in;
    memset(&in, 0, sizeof in);
    int64_t t = 5000 * MS;
    rt_io_slcan.read_inputs(ctx, t, &in);
    assert_int_equal(in.stale, RT_STALE_DRIVE | RT_STALE_PRESSURES | RT_STALE_POSITION);

    /* the sensors and the drive: speed 10 rad/s, torque -2 Nm, status 1,
     * pA 30 bar, pB 20 bar, x 0.25 m; plus garbage, a wrong DLC, an
     * unknown ID and an out-of-range position */
    rt_can_frame_t fr[4] = {drive_feedback(10.0, -2.0, 1), pressures(30e5, 20e5), position(0.25),
                            position_raw(1500000)};
    char lines[256];
    size_t k = 0;
    for (int i = 0; i < 4; i++)
        k += rt_slcan_format_frame(&fr[i], lines + k, sizeof lines - k);
    lines[k] = '\0';
    write_master(p.master, lines);
    write_master(p.master, "t18020102\rt7FF0\r#junk\r");
    usleep(20000);
    rt_io_slcan.read_inputs(ctx, t + 1 * MS, &in);
    assert_int_equal(in.stale, 0);
    assert_close(in.wm_radps, 10.0, 0.01);
    assert_close(in.torque_Nm, -2.0, 0.01);
    assert_int_equal(in.drive_status, 1);
    assert_close(in.pA_Pa, 30e5, 1000);
    assert_close(in.pB_Pa, 20e5, 1000);
    assert_close(in.x_m, 0.25, 1e-6);

    rt_outputs_t out = {.enable = 1, .wm_ref_radps = -50.0, .valve_a_cmd = 0.25, .valve_b_cmd = 0.75,
                        .state = 3, .faults = 0, .cycle = 20};
    rt_io_slcan.write_outputs(ctx, t + 1 * MS, &out);
    size_t n = read_master(p.master, buf, sizeof buf, 100);
    /* DriveCommand: Enable 1, Counter 0, -5000 = 0xEC78; ValveCommand 2500, 7500;
     * RuntimeStatus (cycle 20): State 3, Faults 0, Cycle 20, Counter 0 */
    const char *want = "t10030178EC\rt1014C4094C1D\rt30080300001400000000\r";
    assert_int_equal(n, strlen(want));
    assert_memory_equal(buf, want, n);
    /* cycle 25: HoldValveCommand 0.5 = 5000 = 0x1388, 1.0 = 10000 = 0x2710;
     * cycle 26: neither 10 ms frame */
    out.cycle = 25;
    out.hold_valve_a_cmd = 0.5;
    out.hold_valve_b_cmd = 1.0;
    rt_io_slcan.write_outputs(ctx, t + 1 * MS, &out);
    out.cycle = 26;
    rt_io_slcan.write_outputs(ctx, t + 1 * MS, &out);
    n = read_master(p.master, buf, sizeof buf, 100);
    want = "t10031178EC\rt1014C4094C1D\rt200488131027\rt10032178EC\rt1014C4094C1D\r";
    assert_int_equal(n, strlen(want));
    assert_memory_equal(buf, want, n);

    /* no more frames: stale after 3 periods (and cycles), one timeout per input */
    rt_io_slcan.read_inputs(ctx, t + 2 * MS, &in);
    rt_io_slcan.read_inputs(ctx, t + 3 * MS, &in);
    rt_io_slcan.read_inputs(ctx, t + 4 * MS, &in);
    assert_int_equal(in.stale, 0);
    rt_io_slcan.read_inputs(ctx, t + 4 * MS + 1, &in);
    assert_int_equal(in.stale, RT_STALE_DRIVE | RT_STALE_PRESSURES | RT_STALE_POSITION);
    assert_close(in.x_m, 0.25, 1e-6);             /* last good values kept */

    rt_io_counters_t c;
    rt_io_slcan.counters(ctx, &c);
    assert_int_equal(c.rx_frames, 6);
    assert_int_equal(c.unknown_id, 1);
    assert_int_equal(c.wrong_dlc, 1);
    assert_int_equal(c.out_of_range, 1);
    assert_int_equal(c.malformed, 1);
    assert_int_equal(c.overflow, 0);
    assert_int_equal(c.tx_frames, 3 + 5);
    assert_int_equal(c.tx_errors, 0);
    assert_int_equal(c.timeouts, 3);
    rt_io_slcan.close(ctx);
    close(p.master);
}

static void test_socketcan_without_af_can(void **state)
{
    (void)state;
    int fd = socket(PF_CAN, SOCK_RAW, 1 /* CAN_RAW */);
    if (fd >= 0) {
        close(fd);
        skip();  /* this kernel has AF_CAN: the clean failure is not observable */
    }
    rt_config_t cfg = cfg_1ms();
    void *ctx = (void *)&cfg;
    char err[256] = "";
    assert_string_equal(rt_io_socketcan.name, "socketcan");
    assert_int_equal(rt_io_socketcan.open(&ctx, &cfg, "can0", err, sizeof err), -1);
    assert_null(ctx);
    assert_non_null(strstr(err, "socketcan: socket(AF_CAN) failed: "));
    assert_int_equal(rt_io_socketcan.open(&ctx, &cfg, "", err, sizeof err), -1);
    assert_non_null(strstr(err, "no interface"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse_valid_lines),
        cmocka_unit_test(test_format_round_trip),
        cmocka_unit_test(test_malformed_torture),
        cmocka_unit_test(test_overlong_line_and_split_feed),
        cmocka_unit_test(test_bel_status_and_host_lines),
        cmocka_unit_test(test_bitrate_commands),
        cmocka_unit_test(test_map_init_errors),
        cmocka_unit_test(test_encode_outputs_round_trip),
        cmocka_unit_test(test_encode_out_of_range_is_safe),
        cmocka_unit_test(test_decode_inputs_round_trip),
        cmocka_unit_test(test_rejected_frames_never_change_inputs),
        cmocka_unit_test(test_stale_detection),
        cmocka_unit_test(test_transport_open_errors),
        cmocka_unit_test(test_transport_over_pty),
        cmocka_unit_test(test_transport_adapter_replies),
        cmocka_unit_test(test_driver_over_pty),
        cmocka_unit_test(test_socketcan_without_af_can),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
