/*
 * test_commands.c - cmocka tests of rt_commands (the cycle's command and
 * setpoint checks, the pending ring and the rejection tally).
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "rt_commands.h"

static svsdp_supervisor_params_t limits(void) {
    svsdp_supervisor_params_t p;
    memset(&p, 0, sizeof p);
    p.target_min_m = 0.02;
    p.target_max_m = 0.68;
    return p;
}

static rt_command_t cmd(uint32_t id, int32_t kind, double target, uint32_t stops_before) {
    rt_command_t c = {id, kind, target, stops_before};
    return c;
}

static void test_the_strongest_stop_acts(void **state) {
    (void)state;
    int which;
    assert_int_equal(rt_stop_request(0u, &which), SVSDP_REQUEST_NONE);
    assert_int_equal(which, -1);
    assert_int_equal(rt_stop_request(1u << RT_STOP_HOLD, &which), SVSDP_REQUEST_HOLD);
    assert_int_equal(rt_stop_request((1u << RT_STOP_HOLD) | (1u << RT_STOP_STOP), &which), SVSDP_REQUEST_STOP);
    assert_int_equal(rt_stop_request((1u << RT_STOP_QUICK_STOP) | (1u << RT_STOP_STOP), &which),
                     SVSDP_REQUEST_QUICK_STOP);
    assert_int_equal(rt_stop_request(0xFu, &which), SVSDP_REQUEST_DISABLE);
    assert_int_equal(which, RT_STOP_DISABLE);
}

static void test_a_stop_supersedes_only_what_was_sent_before_it(void **state) {
    (void)state;
    rt_pending_t q;
    rt_tally_t t;
    rt_pending_init(&q);
    memset(&t, 0, sizeof t);
    rt_pending_push(&q, &(rt_command_t){1, RT_COMMAND_ENABLE, NAN, 0}, &t);
    rt_pending_push(&q, &(rt_command_t){2, RT_COMMAND_MOVE_TO, 0.3, 0}, &t);
    rt_pending_push(&q, &(rt_command_t){3, RT_COMMAND_ENABLE, NAN, 1}, &t); /* sent after the first stop */
    rt_pending_supersede(&q, 1, &t);
    assert_int_equal(q.count, 1);
    assert_int_equal(t.rejected, 2);
    assert_int_equal(t.by_reason[RT_REASON_SUPERSEDED_BY_STOP], 2);
    rt_command_t head;
    assert_true(rt_pending_peek(&q, &head));
    assert_int_equal(head.id, 3);
    assert_string_equal(t.last, "2 MOVE_TO: SUPERSEDED_BY_STOP");
}

static void test_a_held_enable_stays_held_when_it_survives_a_supersede(void **state) {
    (void)state;
    rt_pending_t q;
    rt_tally_t t;
    rt_pending_init(&q);
    memset(&t, 0, sizeof t);
    rt_pending_push(&q, &(rt_command_t){7, RT_COMMAND_ENABLE, NAN, 5}, &t);
    q.held = 1;
    rt_pending_supersede(&q, 5, &t); /* no newer stop */
    assert_int_equal(q.held, 1);
    rt_pending_supersede(&q, 6, &t); /* a newer stop: gone */
    assert_int_equal(q.count, 0);
    assert_int_equal(q.held, 0);
}

static void test_a_full_ring_rejects_with_a_reason(void **state) {
    (void)state;
    rt_pending_t q;
    rt_tally_t t;
    rt_pending_init(&q);
    memset(&t, 0, sizeof t);
    for (uint32_t i = 0; i < RT_PENDING_MAX + 3; ++i) {
        rt_pending_push(&q, &(rt_command_t){i, RT_COMMAND_RESUME, NAN, 0}, &t);
    }
    assert_int_equal(q.count, RT_PENDING_MAX);
    assert_int_equal(t.by_reason[RT_REASON_QUEUE_FULL], 3);
    char text[256];
    rt_tally_format(&t, text, sizeof text);
    assert_string_equal(text, "QUEUE_FULL=3");
    rt_pending_reject_all(&q, RT_REASON_SHUTTING_DOWN, &t);
    assert_int_equal(q.count, 0);
    assert_int_equal(t.rejected, RT_PENDING_MAX + 3);
    rt_tally_format(&t, text, sizeof text);
    assert_string_equal(text, "QUEUE_FULL=3 SHUTTING_DOWN=64");
}

static void test_commands_are_checked_before_the_controller(void **state) {
    (void)state;
    const svsdp_supervisor_params_t lim = limits();
    int request, reason;
    double target;
    rt_command_t c = cmd(1, RT_COMMAND_MOVE_TO, 0.3, 0);
    assert_int_equal(rt_command_check(&c, &lim, &request, &target, &reason), RT_ACTION_REQUEST);
    assert_int_equal(request, SVSDP_REQUEST_MOVE);
    c.target_m = NAN;
    assert_int_equal(rt_command_check(&c, &lim, &request, &target, &reason), RT_ACTION_REJECT);
    assert_int_equal(reason, SVSDP_REFUSAL_TARGET_INVALID);
    c.target_m = 0.69;
    assert_int_equal(rt_command_check(&c, &lim, &request, &target, &reason), RT_ACTION_REJECT);
    assert_int_equal(reason, SVSDP_REFUSAL_TARGET_BEYOND_LIMIT);
    c = cmd(2, 99, 0.0, 0);
    assert_int_equal(rt_command_check(&c, &lim, &request, &target, &reason), RT_ACTION_REJECT);
    assert_int_equal(reason, RT_REASON_UNKNOWN_COMMAND);
    c = cmd(3, RT_COMMAND_START_TRAJECTORY, NAN, 0);
    assert_int_equal(rt_command_check(&c, &lim, &request, &target, &reason), RT_ACTION_START);
    assert_string_equal(rt_command_name(99), "?");
    assert_string_equal(rt_reason_name(RT_REASON_RATE_LIMITED), "RATE_LIMITED");
    assert_string_equal(rt_reason_name(SVSDP_REFUSAL_IN_FAULT), "IN_FAULT");
}

static void test_setpoints_are_checked(void **state) {
    (void)state;
    const svsdp_supervisor_params_t lim = limits();
    const rt_setpoint_t ok = {1, 0.3}, nan_sp = {2, NAN}, inf_sp = {3, INFINITY}, far = {4, -0.1};
    assert_int_equal(rt_setpoint_check(&ok, &lim), 0);
    assert_int_equal(rt_setpoint_check(&nan_sp, &lim), SVSDP_REFUSAL_TARGET_INVALID);
    assert_int_equal(rt_setpoint_check(&inf_sp, &lim), SVSDP_REFUSAL_TARGET_INVALID);
    assert_int_equal(rt_setpoint_check(&far, &lim), SVSDP_REFUSAL_TARGET_BEYOND_LIMIT);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_the_strongest_stop_acts),
        cmocka_unit_test(test_a_stop_supersedes_only_what_was_sent_before_it),
        cmocka_unit_test(test_a_held_enable_stays_held_when_it_survives_a_supersede),
        cmocka_unit_test(test_a_full_ring_rejects_with_a_reason),
        cmocka_unit_test(test_commands_are_checked_before_the_controller),
        cmocka_unit_test(test_setpoints_are_checked),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
