/* test_co_cia402.c - the CiA 402 state decoding (every state, with the
 * don't-care bits set both ways) and the stepper: every transition of the
 * standard's table, the fault reset edge, the per-step timeout. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "co/co.h"

/* A statusword per state (bits 0-3, 5, 6) */
static uint16_t sw_of(co_402_state_t s)
{
    switch (s) {
    case CO_402_NOT_READY_TO_SWITCH_ON: return 0x0000;
    case CO_402_SWITCH_ON_DISABLED: return 0x0040;
    case CO_402_READY_TO_SWITCH_ON: return 0x0021;
    case CO_402_SWITCHED_ON: return 0x0023;
    case CO_402_OPERATION_ENABLED: return 0x0027;
    case CO_402_QUICK_STOP_ACTIVE: return 0x0007;
    case CO_402_FAULT_REACTION_ACTIVE: return 0x000F;
    case CO_402_FAULT: return 0x0008;
    default: return 0x00FF;
    }
}

static void test_decode(void **st)
{
    (void)st;
    for (int s = CO_402_NOT_READY_TO_SWITCH_ON; s <= CO_402_FAULT; s++) {
        uint16_t sw = sw_of((co_402_state_t)s);
        assert_int_equal(co_402_state(sw), s);
        /* voltage enabled (4), warning (7), remote (9), target reached (10), ... are don't-care */
        assert_int_equal(co_402_state((uint16_t)(sw | 0xFF90u)), s);
        /* bit 5 (quick stop) is a don't-care where the mask is 0x4F */
        if (s == CO_402_NOT_READY_TO_SWITCH_ON || s == CO_402_SWITCH_ON_DISABLED || s == CO_402_FAULT ||
            s == CO_402_FAULT_REACTION_ACTIVE)
            assert_int_equal(co_402_state((uint16_t)(sw | 0x20u)), s);
    }
    /* real drive values: 0x0250 switch on disabled, 0x0231 ready, 0x0233, 0x0237, 0x0217 quick stop, 0x0218 fault */
    assert_int_equal(co_402_state(0x0250), CO_402_SWITCH_ON_DISABLED);
    assert_int_equal(co_402_state(0x0231), CO_402_READY_TO_SWITCH_ON);
    assert_int_equal(co_402_state(0x0233), CO_402_SWITCHED_ON);
    assert_int_equal(co_402_state(0x1637), CO_402_OPERATION_ENABLED);
    assert_int_equal(co_402_state(0x0217), CO_402_QUICK_STOP_ACTIVE);
    assert_int_equal(co_402_state(0x0218), CO_402_FAULT);
    assert_int_equal(co_402_state(0x0041), CO_402_UNKNOWN);  /* bit 6 with bit 0 */
    assert_int_equal(co_402_state(0x0001), CO_402_UNKNOWN);
    assert_string_equal(co_402_state_name(CO_402_FAULT), "fault");
    assert_string_equal(co_402_state_name(CO_402_UNKNOWN), "unknown");
}

/* The standard's transition table (CiA 402 / IEC 61800-7-201 fig. 6): from,
 * wanted, the controlword, the transition number. */
static const struct {
    co_402_state_t from, wanted;
    uint16_t cw;
    uint8_t t;
} table[] = {
    {CO_402_SWITCH_ON_DISABLED, CO_402_READY_TO_SWITCH_ON, 0x06, 2},
    {CO_402_READY_TO_SWITCH_ON, CO_402_SWITCHED_ON, 0x07, 3},
    {CO_402_SWITCHED_ON, CO_402_OPERATION_ENABLED, 0x0F, 4},
    {CO_402_OPERATION_ENABLED, CO_402_SWITCHED_ON, 0x07, 5},
    {CO_402_SWITCHED_ON, CO_402_READY_TO_SWITCH_ON, 0x06, 6},
    {CO_402_READY_TO_SWITCH_ON, CO_402_SWITCH_ON_DISABLED, 0x00, 7},
    {CO_402_OPERATION_ENABLED, CO_402_READY_TO_SWITCH_ON, 0x06, 8},
    {CO_402_OPERATION_ENABLED, CO_402_SWITCH_ON_DISABLED, 0x00, 9},
    {CO_402_SWITCHED_ON, CO_402_SWITCH_ON_DISABLED, 0x00, 10},
    {CO_402_OPERATION_ENABLED, CO_402_QUICK_STOP_ACTIVE, 0x02, 11},
    {CO_402_QUICK_STOP_ACTIVE, CO_402_SWITCH_ON_DISABLED, 0x00, 12},
    {CO_402_FAULT, CO_402_SWITCH_ON_DISABLED, 0x80, 15},
    {CO_402_QUICK_STOP_ACTIVE, CO_402_OPERATION_ENABLED, 0x0F, 16},
};

static void test_every_transition(void **st)
{
    (void)st;
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++) {
        co_402_t d;
        uint16_t cw = 0xFFFF;
        co_402_init(&d, 1000);
        assert_int_equal(co_402_step(&d, table[i].wanted, sw_of(table[i].from), 0, &cw), CO_402_STEPPING);
        assert_int_equal(cw, table[i].cw);
        assert_int_equal(d.step_transition, table[i].t);
        /* the drive follows: reached, and the controlword holds the state */
        assert_int_equal(co_402_step(&d, table[i].wanted, sw_of(table[i].wanted), 10, &cw), CO_402_REACHED);
        assert_int_equal(d.step_active, 0);
    }
}

/* The drive model: a controlword moves the state as the standard says. */
static co_402_state_t drive(co_402_state_t s, uint16_t cw, uint16_t prev_cw)
{
    int fault_reset = (cw & 0x80u) && !(prev_cw & 0x80u);
    switch (s) {
    case CO_402_SWITCH_ON_DISABLED:
        return ((cw & 0x87u) == 0x06u) ? CO_402_READY_TO_SWITCH_ON : s;
    case CO_402_READY_TO_SWITCH_ON:
        if ((cw & 0x8Fu) == 0x07u) return CO_402_SWITCHED_ON;
        if ((cw & 0x8Fu) == 0x0Fu) return CO_402_OPERATION_ENABLED;
        if (!(cw & 0x02u) || (cw & 0x86u) == 0x02u) return CO_402_SWITCH_ON_DISABLED;
        return s;
    case CO_402_SWITCHED_ON:
        if ((cw & 0x8Fu) == 0x0Fu) return CO_402_OPERATION_ENABLED;
        if ((cw & 0x87u) == 0x06u) return CO_402_READY_TO_SWITCH_ON;
        if (!(cw & 0x02u) || (cw & 0x86u) == 0x02u) return CO_402_SWITCH_ON_DISABLED;
        return s;
    case CO_402_OPERATION_ENABLED:
        if ((cw & 0x8Fu) == 0x07u) return CO_402_SWITCHED_ON;
        if ((cw & 0x87u) == 0x06u) return CO_402_READY_TO_SWITCH_ON;
        if (!(cw & 0x02u)) return CO_402_SWITCH_ON_DISABLED;
        if ((cw & 0x86u) == 0x02u) return CO_402_QUICK_STOP_ACTIVE;
        return s;
    case CO_402_QUICK_STOP_ACTIVE:
        if (!(cw & 0x02u)) return CO_402_SWITCH_ON_DISABLED;
        if ((cw & 0x8Fu) == 0x0Fu) return CO_402_OPERATION_ENABLED;
        return s;
    case CO_402_FAULT:
        return fault_reset ? CO_402_SWITCH_ON_DISABLED : s;
    case CO_402_FAULT_REACTION_ACTIVE:
        return CO_402_FAULT;
    case CO_402_NOT_READY_TO_SWITCH_ON:
        return CO_402_SWITCH_ON_DISABLED;
    default:
        return s;
    }
}

/* From every state to every wanted state, against the drive model, within
 * a few steps, never timing out. */
static void test_reach_all(void **st)
{
    (void)st;
    const co_402_state_t wanted[] = {CO_402_SWITCH_ON_DISABLED, CO_402_READY_TO_SWITCH_ON, CO_402_SWITCHED_ON,
                                     CO_402_OPERATION_ENABLED, CO_402_QUICK_STOP_ACTIVE};
    for (int from = CO_402_NOT_READY_TO_SWITCH_ON; from <= CO_402_FAULT; from++) {
        for (size_t w = 0; w < 5; w++) {
            co_402_t d;
            co_402_init(&d, 1000);
            co_402_state_t s = (co_402_state_t)from;
            uint16_t cw = 0, prev = 0;
            int r = CO_402_STEPPING, n = 0;
            for (; n < 12; n++) {
                r = co_402_step(&d, wanted[w], sw_of(s), (uint64_t)n * 10u, &cw);
                assert_true(r == CO_402_STEPPING || r == CO_402_REACHED);
                if (r == CO_402_REACHED)
                    break;
                s = drive(s, cw, prev);
                prev = cw;
            }
            assert_int_equal(r, CO_402_REACHED);
            assert_int_equal(s, wanted[w]);
        }
    }
}

static void test_fault_reset_edge(void **st)
{
    (void)st;
    co_402_t d;
    uint16_t cw;
    co_402_init(&d, 1000);
    d.controlword = 0x80;  /* bit 7 already high: first low, then high */
    assert_int_equal(co_402_step(&d, CO_402_OPERATION_ENABLED, 0x0008, 0, &cw), CO_402_STEPPING);
    assert_int_equal(cw, 0x00);
    assert_int_equal(co_402_step(&d, CO_402_OPERATION_ENABLED, 0x0008, 1, &cw), CO_402_STEPPING);
    assert_int_equal(cw, 0x80);
    assert_int_equal(co_402_step(&d, CO_402_OPERATION_ENABLED, 0x0008, 2, &cw), CO_402_STEPPING);
    assert_int_equal(cw, 0x00);
    /* fault reaction active and not ready: wait with disable voltage */
    assert_int_equal(co_402_step(&d, CO_402_OPERATION_ENABLED, 0x000F, 3, &cw), CO_402_STEPPING);
    assert_int_equal(cw, 0x00);
    assert_int_equal(d.step_transition, 0);
}

static void test_step_timeout(void **st)
{
    (void)st;
    co_402_t d;
    uint16_t cw;
    co_402_init(&d, 500000);
    assert_int_equal(co_402_step(&d, CO_402_OPERATION_ENABLED, 0x0040, 1000000, &cw), CO_402_STEPPING);
    assert_int_equal(co_402_step(&d, CO_402_OPERATION_ENABLED, 0x0040, 1500000, &cw), CO_402_STEPPING);
    assert_int_equal(co_402_step(&d, CO_402_OPERATION_ENABLED, 0x0040, 1500001, &cw), CO_402_STEP_TIMEOUT);
    assert_int_equal(d.failed_transition, 2);
    assert_int_equal(d.failed_from, CO_402_SWITCH_ON_DISABLED);
    assert_int_equal(cw, 0x06);
    assert_string_equal(co_402_transition_name(d.failed_transition),
                        "2 shutdown (switch on disabled -> ready to switch on)");
    /* progress restarts the step's clock */
    assert_int_equal(co_402_step(&d, CO_402_OPERATION_ENABLED, 0x0021, 1600000, &cw), CO_402_STEPPING);
    assert_int_equal(co_402_step(&d, CO_402_OPERATION_ENABLED, 0x0021, 2100000, &cw), CO_402_STEPPING);
    assert_int_equal(co_402_step(&d, CO_402_OPERATION_ENABLED, 0x0021, 2100001, &cw), CO_402_STEP_TIMEOUT);
    assert_int_equal(d.failed_transition, 3);
    /* bad arguments */
    assert_int_equal(co_402_step(&d, CO_402_FAULT, 0x0021, 0, &cw), CO_ERR_ARG);
    assert_int_equal(co_402_step(NULL, CO_402_SWITCHED_ON, 0x0021, 0, &cw), CO_ERR_ARG);
    assert_int_equal(co_402_init(&d, 0), CO_ERR_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_decode),          cmocka_unit_test(test_every_transition),
        cmocka_unit_test(test_reach_all),       cmocka_unit_test(test_fault_reset_edge),
        cmocka_unit_test(test_step_timeout),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
