/* test_co_nmt.c - NMT commands, the heartbeat consumer (missing, ok,
 * timeout, boot-up), the SYNC producer, EMCY decoding. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "co/co.h"

static void test_nmt_commands(void **st)
{
    (void)st;
    co_frame_t f;
    const struct { co_nmt_cmd_t c; uint8_t b; } t[] = {
        {CO_NMT_START, 0x01}, {CO_NMT_STOP, 0x02}, {CO_NMT_PRE_OPERATIONAL, 0x80},
        {CO_NMT_RESET_NODE, 0x81}, {CO_NMT_RESET_COMMUNICATION, 0x82}};
    for (size_t i = 0; i < 5; i++) {
        assert_int_equal(co_nmt_command(t[i].c, 0x21, &f), CO_OK);
        assert_int_equal(f.id, 0);
        assert_int_equal(f.len, 2);
        assert_int_equal(f.data[0], t[i].b);
        assert_int_equal(f.data[1], 0x21);
    }
    assert_int_equal(co_nmt_command(CO_NMT_START, 0, &f), CO_OK);  /* all nodes */
    assert_int_equal(f.data[1], 0);
    assert_int_equal(co_nmt_command(CO_NMT_START, 128, &f), CO_ERR_ARG);
    assert_int_equal(co_nmt_command((co_nmt_cmd_t)0x03, 1, &f), CO_ERR_ARG);
    assert_int_equal(co_nmt_command(CO_NMT_START, 1, NULL), CO_ERR_ARG);
}

static void test_heartbeat(void **st)
{
    (void)st;
    co_hb_t hb;
    assert_int_equal(co_hb_init(&hb, 0, 1000), CO_ERR_ARG);
    assert_int_equal(co_hb_init(&hb, 10, 150000), CO_OK);
    assert_int_equal(co_hb_status(&hb, 0), CO_HB_MISSING);
    assert_int_equal(co_nmt_node_ok(&hb, 0, 0), 0);
    co_frame_t boot = {.id = 0x70A, .len = 1, .data = {0x00}};
    co_frame_t pre = {.id = 0x70A, .len = 1, .data = {0x7F}};
    co_frame_t op = {.id = 0x70A, .len = 1, .data = {0x85}};  /* toggle bit masked */
    co_frame_t other = {.id = 0x70B, .len = 1, .data = {0x05}};
    co_frame_t bad = {.id = 0x70A, .len = 2};
    assert_int_equal(co_hb_feed(&hb, &other, 10), 0);
    assert_int_equal(co_hb_feed(&hb, &bad, 10), CO_ERR_FRAME);
    assert_int_equal(co_hb_feed(&hb, &boot, 1000000), 1);
    assert_int_equal(hb.bootups, 1);
    assert_int_equal(co_hb_status(&hb, 1000000), CO_HB_OK);
    assert_int_equal(co_nmt_node_ok(&hb, 1000000, 0), 0);  /* boot-up: not yet */
    co_hb_feed(&hb, &pre, 1100000);
    assert_int_equal(co_nmt_node_ok(&hb, 1100000, 0), 1);
    assert_int_equal(co_nmt_node_ok(&hb, 1100000, 1), 0);
    co_hb_feed(&hb, &op, 1200000);
    assert_int_equal(hb.state, CO_NMT_STATE_OPERATIONAL);
    assert_int_equal(co_nmt_node_ok(&hb, 1350000, 1), 1);  /* exactly the consumer time */
    assert_int_equal(co_hb_status(&hb, 1350001), CO_HB_TIMEOUT);
    assert_int_equal(co_nmt_node_ok(&hb, 1350001, 1), 0);
    co_hb_feed(&hb, &op, 1400000);  /* back */
    assert_int_equal(co_hb_status(&hb, 1400000), CO_HB_OK);
    assert_int_equal(hb.heartbeats, 4);
    co_hb_init(&hb, 10, 0);  /* no consumer time: never times out */
    co_hb_feed(&hb, &op, 0);
    assert_int_equal(co_hb_status(&hb, UINT64_MAX), CO_HB_OK);
}

static void test_sync(void **st)
{
    (void)st;
    co_sync_t s;
    co_frame_t f;
    assert_int_equal(co_sync_init(&s, 1000, 1), CO_ERR_ARG);
    assert_int_equal(co_sync_init(&s, 1000, 241), CO_ERR_ARG);
    assert_int_equal(co_sync_init(&s, 1000, 0), CO_OK);
    assert_int_equal(co_sync_poll(&s, 5000, &f), 1);
    assert_int_equal(f.id, 0x80);
    assert_int_equal(f.len, 0);
    assert_int_equal(co_sync_poll(&s, 5999, &f), 0);
    assert_int_equal(co_sync_poll(&s, 6000, &f), 1);
    assert_int_equal(co_sync_poll(&s, 9500, &f), 1);  /* 2 periods missed (7000, 8000), then 9000 */
    assert_int_equal(s.late, 2);
    assert_int_equal(co_sync_poll(&s, 9999, &f), 0);
    assert_int_equal(co_sync_poll(&s, 10000, &f), 1);
    co_sync_init(&s, 0, 3);  /* counter 1, 2, 3, 1, ... */
    assert_int_equal(co_sync_poll(&s, 0, &f), CO_ERR_ARG);
    const uint8_t want[] = {1, 2, 3, 1, 2};
    for (int i = 0; i < 5; i++) {
        co_sync_frame(&s, &f);
        assert_int_equal(f.len, 1);
        assert_int_equal(f.data[0], want[i]);
    }
}

static void test_emcy(void **st)
{
    (void)st;
    co_emcy_t e;
    co_frame_t f = {.id = 0x08A, .len = 8, .data = {0x10, 0x23, 0x05, 1, 2, 3, 4, 5}};
    assert_int_equal(co_emcy_decode(&f, &e), 1);
    assert_int_equal(e.node_id, 10);
    assert_int_equal(e.error_code, 0x2310);
    assert_int_equal(e.error_register, 0x05);
    assert_int_equal(e.vendor[0], 1);
    assert_int_equal(e.vendor[4], 5);
    f.id = 0x080;
    assert_int_equal(co_emcy_decode(&f, &e), 0);  /* SYNC */
    f.id = 0x100;
    assert_int_equal(co_emcy_decode(&f, &e), 0);
    f.id = 0x0FF;
    f.len = 4;
    assert_int_equal(co_emcy_decode(&f, &e), CO_ERR_FRAME);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_nmt_commands),
        cmocka_unit_test(test_heartbeat),
        cmocka_unit_test(test_sync),
        cmocka_unit_test(test_emcy),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
