/* test_co_sdo.c - the SDO client against a small scripted server: expedited
 * and segmented download and upload (0, 1, 4, 5, 7, 8, 20 bytes), toggle
 * errors both ways, server aborts, timeouts, wrong frames. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "co/co.h"

#define NODE 5u
#define T_US 100000u

/* A minimal SDO server of one object (segmented and expedited, CiA 301),
 * with knobs to misbehave. */
typedef struct {
    uint8_t obj[64];
    size_t obj_len;
    uint8_t buf[64];
    size_t buf_len, pos;
    uint8_t toggle;
    int flip_toggle;       /* answer the next segment with the wrong toggle */
    int segments;          /* segments seen */
} server_t;

static co_frame_t resp(void)
{
    return (co_frame_t){.id = 0x580u + NODE, .len = 8u};
}

/* The server's answer to a request; returns 0 when it does not answer. */
static int serve(server_t *s, const co_frame_t *rq, co_frame_t *out)
{
    assert_int_equal(rq->id, 0x600u + NODE);
    assert_int_equal(rq->len, 8);
    uint8_t cmd = rq->data[0];
    *out = resp();
    memcpy(&out->data[1], &rq->data[1], 3);
    switch (cmd & 0xE0u) {
    case 0x20u: /* initiate download */
        if (cmd & 0x02u) {
            size_t n = (cmd & 1u) ? 4u - ((cmd >> 2) & 3u) : 4u;
            memcpy(s->obj, &rq->data[4], n);
            s->obj_len = n;
        } else {
            s->buf_len = 0;
            s->toggle = 0;
        }
        out->data[0] = 0x60u;
        return 1;
    case 0x00u: { /* download segment */
        assert_int_equal(cmd & 0x10u, s->toggle);
        size_t n = 7u - ((cmd >> 1) & 7u);
        memcpy(s->buf + s->buf_len, &rq->data[1], n);
        s->buf_len += n;
        s->segments++;
        if (cmd & 1u) {
            memcpy(s->obj, s->buf, s->buf_len);
            s->obj_len = s->buf_len;
        }
        memset(&out->data[1], 0, 7);
        out->data[0] = (uint8_t)(0x20u | (s->flip_toggle ? s->toggle ^ 0x10u : s->toggle));
        s->toggle ^= 0x10u;
        return 1;
    }
    case 0x40u: /* initiate upload */
        if (s->obj_len <= 4u && s->obj_len > 0u) {
            out->data[0] = (uint8_t)(0x43u | ((4u - s->obj_len) << 2));
            memcpy(&out->data[4], s->obj, s->obj_len);
        } else {
            out->data[0] = 0x41u;
            out->data[4] = (uint8_t)s->obj_len;
            s->pos = 0;
            s->toggle = 0;
        }
        return 1;
    case 0x60u: { /* upload segment */
        assert_int_equal(cmd & 0x10u, s->toggle);
        size_t n = s->obj_len - s->pos;
        if (n > 7u)
            n = 7u;
        memset(&out->data[1], 0, 7);
        memcpy(&out->data[1], s->obj + s->pos, n);
        s->pos += n;
        s->segments++;
        out->data[0] = (uint8_t)((s->flip_toggle ? s->toggle ^ 0x10u : s->toggle) | ((7u - n) << 1) |
                                 (s->pos == s->obj_len ? 1u : 0u));
        s->toggle ^= 0x10u;
        return 1;
    }
    default:
        return 0;
    }
}

/* Relay until the transfer ends; returns the result. */
static co_sdo_result_t run(co_sdo_client_t *c, server_t *s, uint64_t *now)
{
    for (int i = 0; i < 100; i++) {
        co_frame_t f, r;
        co_sdo_result_t res = co_sdo_poll(c, *now, &f);
        if (res == CO_SDO_DONE || res == CO_SDO_ERROR)
            return res;
        assert_int_equal(res, CO_SDO_SEND);
        *now += 1000u;
        if (serve(s, &f, &r))
            assert_int_equal(co_sdo_feed(c, &r, *now), 1);
    }
    fail_msg("no end");
    return CO_SDO_ERROR;
}

static void fill(uint8_t *b, size_t n)
{
    for (size_t i = 0; i < n; i++)
        b[i] = (uint8_t)(0xA0u + i);
}

static void roundtrip(size_t n, int expect_segments)
{
    co_sdo_client_t c;
    server_t s = {0};
    uint64_t now = 1000u;
    uint8_t data[32], back[32];
    fill(data, n);
    assert_int_equal(co_sdo_client_init(&c, NODE, T_US), CO_OK);
    assert_int_equal(co_sdo_poll(&c, now, &(co_frame_t){0}), CO_SDO_IDLE);
    assert_int_equal(co_sdo_start_download(&c, 0x2000, 1, data, n, now), CO_OK);
    assert_int_equal(run(&c, &s, &now), CO_SDO_DONE);
    assert_int_equal(s.obj_len, n);
    if (n)
        assert_memory_equal(s.obj, data, n);
    assert_int_equal(s.segments, expect_segments);
    if (n == 0)
        return;  /* an empty object: python-canopen aborts the upload; nothing to read back */
    s.segments = 0;
    memset(back, 0, sizeof back);
    assert_int_equal(co_sdo_start_upload(&c, 0x2000, 1, back, sizeof back, now), CO_OK);
    assert_int_equal(run(&c, &s, &now), CO_SDO_DONE);
    assert_int_equal(c.size, n);
    assert_memory_equal(back, data, n);
    assert_int_equal(s.segments, expect_segments);
}

static void test_expedited(void **st)
{
    (void)st;
    roundtrip(1, 0);
    roundtrip(4, 0);
}

static void test_segmented_sizes(void **st)
{
    (void)st;
    roundtrip(0, 1);  /* one empty last segment (n = 7, c = 1) */
    roundtrip(5, 1);
    roundtrip(7, 1);
    roundtrip(8, 2);
    roundtrip(20, 3);
}

static void test_frames_on_the_wire(void **st)
{
    (void)st;
    co_sdo_client_t c;
    co_frame_t f;
    const uint8_t v[2] = {0x34, 0x12};
    co_sdo_client_init(&c, NODE, T_US);
    co_sdo_start_download(&c, 0x1017, 0, v, 2, 0);
    assert_int_equal(co_sdo_poll(&c, 0, &f), CO_SDO_SEND);
    const uint8_t want[8] = {0x2B, 0x17, 0x10, 0x00, 0x34, 0x12, 0, 0};
    assert_int_equal(f.id, 0x605);
    assert_memory_equal(f.data, want, 8);
    assert_int_equal(co_sdo_poll(&c, 10, &f), CO_SDO_WAIT);
    assert_int_equal(co_sdo_start_upload(&c, 0x1000, 0, (uint8_t[4]){0}, 4, 0), CO_ERR_BUSY);
}

static void test_server_abort(void **st)
{
    (void)st;
    co_sdo_client_t c;
    co_frame_t f;
    uint8_t buf[8];
    co_sdo_client_init(&c, NODE, T_US);
    co_sdo_start_upload(&c, 0x3000, 7, buf, sizeof buf, 0);
    co_sdo_poll(&c, 0, &f);
    co_frame_t a = resp();
    const uint8_t ab[8] = {0x80, 0x00, 0x30, 0x07, 0x00, 0x00, 0x02, 0x06};
    memcpy(a.data, ab, 8);
    assert_int_equal(co_sdo_feed(&c, &a, 5), 1);
    assert_int_equal(co_sdo_poll(&c, 5, &f), CO_SDO_ERROR);  /* no frame: nothing to answer */
    assert_int_equal(c.abort_code, CO_SDO_ABORT_NOT_IN_OD);
    assert_int_equal(c.abort_by_server, 1);
    /* a new transfer may start after the error */
    assert_int_equal(co_sdo_start_upload(&c, 0x1000, 0, buf, sizeof buf, 6), CO_OK);
}

static void expect_local_abort(co_sdo_client_t *c, uint32_t code, uint64_t now)
{
    co_frame_t f;
    assert_int_equal(co_sdo_poll(c, now, &f), CO_SDO_SEND);
    assert_int_equal(f.id, 0x600u + NODE);
    assert_int_equal(f.data[0], 0x80);
    uint32_t got = (uint32_t)f.data[4] | (uint32_t)f.data[5] << 8 | (uint32_t)f.data[6] << 16 |
                   (uint32_t)f.data[7] << 24;
    assert_int_equal(got, code);
    assert_int_equal(co_sdo_poll(c, now, &f), CO_SDO_ERROR);
    assert_int_equal(c->abort_code, code);
    assert_int_equal(c->abort_by_server, 0);
}

static void test_wrong_toggle_upload(void **st)
{
    (void)st;
    co_sdo_client_t c;
    server_t s = {0};
    fill(s.obj, 20);
    s.obj_len = 20;
    s.flip_toggle = 1;
    uint8_t buf[32];
    co_frame_t f, r;
    co_sdo_client_init(&c, NODE, T_US);
    co_sdo_start_upload(&c, 0x2000, 1, buf, sizeof buf, 0);
    co_sdo_poll(&c, 0, &f);
    serve(&s, &f, &r);
    co_sdo_feed(&c, &r, 1);
    co_sdo_poll(&c, 1, &f);
    serve(&s, &f, &r); /* first segment with toggle 1 */
    assert_int_equal(co_sdo_feed(&c, &r, 2), 1);
    expect_local_abort(&c, CO_SDO_ABORT_TOGGLE, 2);
}

static void test_wrong_toggle_download(void **st)
{
    (void)st;
    co_sdo_client_t c;
    server_t s = {0};
    s.flip_toggle = 1;
    uint8_t d[10];
    fill(d, 10);
    co_frame_t f, r;
    co_sdo_client_init(&c, NODE, T_US);
    co_sdo_start_download(&c, 0x2000, 1, d, 10, 0);
    co_sdo_poll(&c, 0, &f);
    serve(&s, &f, &r);
    co_sdo_feed(&c, &r, 1);
    co_sdo_poll(&c, 1, &f);
    serve(&s, &f, &r);
    co_sdo_feed(&c, &r, 2);
    expect_local_abort(&c, CO_SDO_ABORT_TOGGLE, 2);
}

static void test_timeout(void **st)
{
    (void)st;
    co_sdo_client_t c;
    co_frame_t f;
    uint8_t buf[4];
    co_sdo_client_init(&c, NODE, T_US);
    co_sdo_start_upload(&c, 0x1000, 0, buf, 4, 1000);
    assert_int_equal(co_sdo_poll(&c, 2000, &f), CO_SDO_SEND);  /* sent at 2000: due by 102000 */
    assert_int_equal(co_sdo_poll(&c, 2000 + T_US - 1, &f), CO_SDO_WAIT);
    expect_local_abort(&c, CO_SDO_ABORT_TIMEOUT, 2000 + T_US);
    /* a late response is not taken */
    co_frame_t r = resp();
    r.data[0] = 0x4F;
    assert_int_equal(co_sdo_feed(&c, &r, 2000 + T_US + 1), 0);
}

static void test_protocol_errors(void **st)
{
    (void)st;
    co_sdo_client_t c;
    co_frame_t f;
    uint8_t buf[4];
    /* unknown command specifier */
    co_sdo_client_init(&c, NODE, T_US);
    co_sdo_start_upload(&c, 0x1000, 0, buf, 4, 0);
    co_sdo_poll(&c, 0, &f);
    co_frame_t r = resp();
    r.data[0] = 0xE0;
    assert_int_equal(co_sdo_feed(&c, &r, 1), 1);
    expect_local_abort(&c, CO_SDO_ABORT_COMMAND, 1);
    /* response for another object */
    co_sdo_start_upload(&c, 0x1000, 0, buf, 4, 0);
    co_sdo_poll(&c, 0, &f);
    r = resp();
    r.data[0] = 0x4F;
    r.data[1] = 0x01;
    r.data[2] = 0x10;
    r.data[3] = 0x01;
    co_sdo_feed(&c, &r, 1);
    expect_local_abort(&c, CO_SDO_ABORT_COMMAND, 1);
    /* an upload larger than the buffer */
    co_sdo_start_upload(&c, 0x1008, 0, buf, 4, 0);
    co_sdo_poll(&c, 0, &f);
    r = resp();
    r.data[0] = 0x41;
    r.data[2] = 0x10;
    r.data[1] = 0x08;
    r.data[4] = 20;
    co_sdo_feed(&c, &r, 1);
    expect_local_abort(&c, CO_SDO_ABORT_OUT_OF_MEMORY, 1);
    /* short frame, other node, no transfer */
    co_sdo_start_upload(&c, 0x1000, 0, buf, 4, 0);
    co_sdo_poll(&c, 0, &f);
    r = resp();
    r.len = 4;
    assert_int_equal(co_sdo_feed(&c, &r, 1), CO_ERR_FRAME);
    r = resp();
    r.id = 0x586;
    assert_int_equal(co_sdo_feed(&c, &r, 1), 0);
    assert_int_equal(co_sdo_abort(&c, 0x08000000u), CO_OK);
    expect_local_abort(&c, 0x08000000u, 2);
    assert_int_equal(co_sdo_abort(&c, 1), CO_ERR_ARG);
    assert_int_equal(co_sdo_client_init(&c, 0, T_US), CO_ERR_ARG);
    assert_int_equal(co_sdo_client_init(&c, 128, T_US), CO_ERR_ARG);
}

/* Found by fuzz_canopen: a response fed before poll sent the request (a
 * late answer to an earlier transfer) used to be taken as this transfer's
 * answer; an expedited one finished it, and poll then still sent the stale
 * upload request of a DONE transfer. It is ignored now. */
static void test_response_before_request_sent(void **st)
{
    (void)st;
    co_sdo_client_t c;
    co_frame_t f;
    uint8_t buf[4] = {0};
    co_sdo_client_init(&c, NODE, T_US);
    co_sdo_start_upload(&c, 0x1018, 1, buf, sizeof buf, 0);
    co_frame_t r = resp();
    const uint8_t exp[8] = {0x43, 0x18, 0x10, 0x01, 1, 2, 3, 4};
    memcpy(r.data, exp, 8);
    assert_int_equal(co_sdo_feed(&c, &r, 1), 0);  /* not yet asked */
    assert_int_equal(co_sdo_poll(&c, 2, &f), CO_SDO_SEND);
    assert_int_equal(f.data[0], 0x40);
    assert_int_equal(co_sdo_poll(&c, 2, &f), CO_SDO_WAIT);
    assert_int_equal(buf[0], 0);
    assert_int_equal(co_sdo_feed(&c, &r, 3), 1);  /* now it answers the request */
    assert_int_equal(co_sdo_poll(&c, 3, &f), CO_SDO_DONE);
    assert_int_equal(c.size, 4);
    assert_memory_equal(buf, &exp[4], 4);
    /* a server abort is also an answer only once the request went out */
    co_sdo_start_upload(&c, 0x1018, 1, buf, sizeof buf, 4);
    const uint8_t ab[8] = {0x80, 0x18, 0x10, 0x01, 0x00, 0x00, 0x02, 0x06};
    memcpy(r.data, ab, 8);
    assert_int_equal(co_sdo_feed(&c, &r, 4), 0);
    assert_int_equal(co_sdo_poll(&c, 5, &f), CO_SDO_SEND);
    assert_int_equal(co_sdo_poll(&c, 5, &f), CO_SDO_WAIT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_expedited),          cmocka_unit_test(test_segmented_sizes),
        cmocka_unit_test(test_frames_on_the_wire), cmocka_unit_test(test_server_abort),
        cmocka_unit_test(test_wrong_toggle_upload), cmocka_unit_test(test_wrong_toggle_download),
        cmocka_unit_test(test_timeout),            cmocka_unit_test(test_protocol_errors),
        cmocka_unit_test(test_response_before_request_sent),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
