/* test_canopen_boot.c - rt_canopen_boot.c, one node's SDO configuration,
 * against a scripted expedited SDO server in this file (a small object
 * dictionary with read-only entries, refusals and silence on request):
 * the writes in CiA 301's order with the values worked out here by hand,
 * the read-back when a mapping write is refused or the mapping is fixed,
 * the faults and their words, the device profile check, the PDOs the
 * file does not list set not valid, the mode
 * fallback, the timeout retries. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "co/co.h"
#include "rt_canopen_boot.h"

#define NODE 3
#define OD_MAX 64
#define LOG_MAX 128

typedef struct {
    uint16_t index;
    uint8_t sub;
    uint32_t value;
    uint32_t refuse; /* abort code a write gets, 0 accepted */
} od_entry_t;

typedef struct {
    od_entry_t od[OD_MAX];
    int n;
    int silent;            /* requests left unanswered */
    int mirror_mode;       /* a write of 0x6060 shows in 0x6061 (a drive taking the mode) */
    int refuse_csv;        /* 0x6060 = 9 refused (0x06090030), other modes taken */
    struct {
        int write;
        uint16_t index;
        uint8_t sub;
        uint32_t value;
    } log[LOG_MAX];        /* every request answered, in order */
    int n_log;
} server_t;

static od_entry_t *find(server_t *s, uint16_t index, uint8_t sub) {
    for (int i = 0; i < s->n; i++)
        if (s->od[i].index == index && s->od[i].sub == sub)
            return &s->od[i];
    return NULL;
}

static void put(server_t *s, uint16_t index, uint8_t sub, uint32_t value, uint32_t refuse) {
    od_entry_t *e = find(s, index, sub);
    if (e == NULL)
        e = &s->od[s->n++];
    *e = (od_entry_t){index, sub, value, refuse};
}

/* The answer of the server to request f (expedited transfers only). */
static int answer(server_t *s, const co_frame_t *f, co_frame_t *r) {
    if (s->silent > 0) {
        s->silent--;
        return 0;
    }
    const uint16_t index = (uint16_t)(f->data[1] | f->data[2] << 8);
    const uint8_t sub = f->data[3];
    const uint32_t value = (uint32_t)f->data[4] | (uint32_t)f->data[5] << 8 | (uint32_t)f->data[6] << 16 |
                           (uint32_t)f->data[7] << 24;
    const int write = (f->data[0] & 0xE0) == 0x20;
    memset(r, 0, sizeof *r);
    r->id = 0x580 + NODE;
    r->len = 8;
    memcpy(&r->data[1], &f->data[1], 3);
    od_entry_t *e = find(s, index, sub);
    uint32_t abort = e == NULL ? 0x06020000u : (write ? e->refuse : 0);
    if (write && index == 0x6060 && s->refuse_csv && (uint8_t)value == 9)
        abort = 0x06090030u;
    if (abort != 0) {
        r->data[0] = 0x80;
        for (int i = 0; i < 4; i++)
            r->data[4 + i] = (uint8_t)(abort >> (8 * i));
        return 1;
    }
    assert_true(s->n_log < LOG_MAX);
    s->log[s->n_log].write = write;
    s->log[s->n_log].index = index;
    s->log[s->n_log].sub = sub;
    s->log[s->n_log].value = write ? value : e->value;
    s->n_log++;
    if (write) {
        const int n = 4 - ((f->data[0] >> 2) & 3);
        e->value = n == 4 ? value : value & ((1u << (8 * n)) - 1u);
        if (s->mirror_mode && index == 0x6060)
            find(s, 0x6061, 0)->value = e->value;
        r->data[0] = 0x60;
    } else {
        r->data[0] = 0x43; /* expedited, size indicated, 4 bytes */
        for (int i = 0; i < 4; i++)
            r->data[4 + i] = (uint8_t)(e->value >> (8 * i));
    }
    return 1;
}

/* Run the plan against the server until done or failed, time advancing
 * 1 ms a call (a silent request times out after 200 ms). */
static rt_co_boot_result_t run(rt_co_boot_t *b, server_t *s) {
    co_sdo_client_t sdo;
    assert_int_equal(co_sdo_client_init(&sdo, NODE, 200000), CO_OK);
    uint64_t now_us = 0;
    for (int i = 0; i < 100000; i++, now_us += 1000) {
        co_frame_t tx[8];
        size_t ntx = 0;
        const rt_co_boot_result_t res = rt_co_boot_advance(b, &sdo, now_us, tx, &ntx, 8);
        for (size_t k = 0; k < ntx; k++) {
            co_frame_t r;
            if (tx[k].id == 0x600 + NODE && (tx[k].data[0] & 0xE0) != 0x80 && answer(s, &tx[k], &r))
                (void)co_sdo_feed(&sdo, &r, now_us);
        }
        if (res != RT_CO_BOOT_BUSY)
            return res;
    }
    fail_msg("the plan did not end");
    return RT_CO_BOOT_BUSY;
}

/* A node with TPDO1 = statusword 16 + velocity actual 32 at 0x183, type 1;
 * RPDO1 = controlword 16 at 0x203, type 255. */
static rt_co_node_t node_of(rt_co_pdo_mapping_t mapping) {
    rt_co_node_t n;
    memset(&n, 0, sizeof n);
    n.name = "io";
    n.profile = 401;
    n.node_id = NODE;
    n.hb_producer_s = 0.1;
    n.pdo_mapping = mapping;
    n.n_rpdo = 1;
    n.rpdo[0].cob_id = 0x203;
    n.rpdo[0].transmission_type = 255;
    n.rpdo[0].count = 1;
    n.rpdo[0].entries[0] = (co_pdo_entry_t){0x6040, 0, 16, 0, 0};
    n.n_tpdo = 1;
    n.tpdo[0].cob_id = 0x183;
    n.tpdo[0].transmission_type = 1;
    n.tpdo[0].count = 2;
    n.tpdo[0].entries[0] = (co_pdo_entry_t){0x6041, 0, 16, 0, 0};
    n.tpdo[0].entries[1] = (co_pdo_entry_t){0x606C, 0, 32, 1, 0};
    return n;
}

/* The server's dictionary: the PDO objects with the given default maps. */
static void dictionary(server_t *s, uint32_t map_refuse, uint32_t rx_entry, uint32_t tx_entry2) {
    memset(s, 0, sizeof *s);
    put(s, 0x1017, 0, 0, 0);
    put(s, 0x1000, 0, 0x000C0191u, 0x06010002u);
    put(s, 0x1400, 1, 0x203, 0);
    put(s, 0x1400, 2, 1, 0);
    put(s, 0x1600, 0, 1, map_refuse);
    put(s, 0x1600, 1, rx_entry, map_refuse);
    put(s, 0x1800, 1, 0x183, 0);
    put(s, 0x1800, 2, 254, 0);
    put(s, 0x1A00, 0, 2, map_refuse);
    put(s, 0x1A00, 1, 0x60410010u, map_refuse);
    put(s, 0x1A00, 2, tx_entry2, map_refuse);
    put(s, 0x6060, 0, 0, 0);
    put(s, 0x6061, 0, 0, 0);
}

static void expect_log(const server_t *s, const int (*want)[4], int n) {
    for (int i = 0; i < n && i < s->n_log; i++) {
        char what[64];
        snprintf(what, sizeof what, "request %d: 0x%04X:%u", i, s->log[i].index, s->log[i].sub);
        if (s->log[i].write != want[i][0] || s->log[i].index != want[i][1] || s->log[i].sub != want[i][2] ||
            s->log[i].value != (uint32_t)want[i][3])
            fail_msg("%s %s 0x%08X, expected %s 0x%04X:%d 0x%08X", what, s->log[i].write ? "write" : "read",
                     s->log[i].value, want[i][0] ? "write" : "read", want[i][1], want[i][2], (uint32_t)want[i][3]);
    }
    assert_int_equal(s->n_log, n);
}

static void test_the_mapping_is_written_in_cia301_order(void **st) {
    (void)st;
    static server_t s;
    static rt_co_boot_t b;
    dictionary(&s, 0, 0, 0);
    const rt_co_node_t n = node_of(RT_CO_PDO_MAPPING_WRITE);
    rt_co_boot_plan(&b, &n, 0, 0);
    assert_int_equal(run(&b, &s), RT_CO_BOOT_DONE);
    static const int want[][4] = {
        {1, 0x1017, 0, 100},                       /* heartbeat producer time, ms */
        {0, 0x1000, 0, 0x000C0191},
        {1, 0x1400, 1, (int)0x80000203u},          /* RPDO1 not valid */
        {1, 0x1600, 0, 0}, {1, 0x1600, 1, 0x60400010}, {1, 0x1600, 0, 1},
        {1, 0x1400, 2, 255}, {1, 0x1400, 1, 0x203},
        {1, 0x1800, 1, (int)0x80000183u},          /* TPDO1 not valid */
        {1, 0x1A00, 0, 0}, {1, 0x1A00, 1, 0x60410010}, {1, 0x1A00, 2, 0x606C0020}, {1, 0x1A00, 0, 2},
        {1, 0x1800, 2, 1}, {1, 0x1800, 1, 0x183}};
    expect_log(&s, want, (int)(sizeof want / sizeof want[0]));
    assert_int_equal(b.pdos_written, 2);
    assert_int_equal(b.pdos_read_back, 0);
    assert_int_equal(b.device_type, 0x000C0191);
}

static void test_a_refused_mapping_is_read_back_and_passes_when_equal(void **st) {
    (void)st;
    static server_t s;
    static rt_co_boot_t b;
    dictionary(&s, 0x06010002u, 0x60400010u, 0x606C0020u);
    const rt_co_node_t n = node_of(RT_CO_PDO_MAPPING_WRITE);
    rt_co_boot_plan(&b, &n, 0, 0);
    assert_int_equal(run(&b, &s), RT_CO_BOOT_DONE);
    static const int want[][4] = {
        {1, 0x1017, 0, 100}, {0, 0x1000, 0, 0x000C0191},
        {1, 0x1400, 1, (int)0x80000203u},
        {0, 0x1600, 0, 1}, {0, 0x1600, 1, 0x60400010},          /* the refused write: read back */
        {1, 0x1400, 2, 255}, {1, 0x1400, 1, 0x203},
        {1, 0x1800, 1, (int)0x80000183u},
        {0, 0x1A00, 0, 2}, {0, 0x1A00, 1, 0x60410010}, {0, 0x1A00, 2, 0x606C0020},
        {1, 0x1800, 2, 1}, {1, 0x1800, 1, 0x183}};
    expect_log(&s, want, (int)(sizeof want / sizeof want[0]));
    assert_int_equal(b.pdos_written, 0);
    assert_int_equal(b.pdos_read_back, 2);
}

static void test_a_fixed_mapping_is_only_read_and_a_difference_fails_naming_it(void **st) {
    (void)st;
    static server_t s;
    static rt_co_boot_t b;
    dictionary(&s, 0, 0x60400010u, 0x60770010u); /* TPDO1 entry 2: torque, not velocity */
    const rt_co_node_t n = node_of(RT_CO_PDO_MAPPING_FIXED);
    rt_co_boot_plan(&b, &n, 0, 0);
    assert_int_equal(run(&b, &s), RT_CO_BOOT_FAILED);
    for (int i = 0; i < s.n_log; i++)
        assert_false(s.log[i].write && (s.log[i].index == 0x1600 || s.log[i].index == 0x1A00));
    assert_int_equal(b.fault, RT_CO_BOOT_MAP_DIFFERS);
    char text[256];
    (void)rt_co_boot_fault_text(&b, &n, text, sizeof text);
    assert_string_equal(text, "PDO mapping of io (node 3) TPDO1 0x1A00:2: found 0x60770010 (0x6077:0 16 bits), "
                              "expected 0x606C0020 (0x606C:0 32 bits)");
    assert_int_equal(s.log[s.n_log - 1].index, 0x1A00); /* the TPDO left not valid, nothing after */
    assert_int_equal(find(&s, 0x1800, 1)->value, 0x80000183u);
}

static void test_a_count_that_differs_names_both_counts(void **st) {
    (void)st;
    static server_t s;
    static rt_co_boot_t b;
    dictionary(&s, 0x06040041u, 0x60400010u, 0x606C0020u);
    put(&s, 0x1600, 0, 2, 0x06040041u); /* two entries where one is configured */
    const rt_co_node_t n = node_of(RT_CO_PDO_MAPPING_WRITE);
    rt_co_boot_plan(&b, &n, 0, 0);
    assert_int_equal(run(&b, &s), RT_CO_BOOT_FAILED);
    char text[256];
    (void)rt_co_boot_fault_text(&b, &n, text, sizeof text);
    assert_string_equal(text, "PDO mapping of io (node 3) RPDO1 0x1600:0: found 2 entries, expected 1");
}

static void test_a_refused_communication_parameter_fails_with_its_abort(void **st) {
    (void)st;
    static server_t s;
    static rt_co_boot_t b;
    dictionary(&s, 0, 0, 0);
    put(&s, 0x1800, 1, 0x183, 0x06090030u);
    const rt_co_node_t n = node_of(RT_CO_PDO_MAPPING_WRITE);
    rt_co_boot_plan(&b, &n, 0, 0);
    assert_int_equal(run(&b, &s), RT_CO_BOOT_FAILED);
    char text[256];
    (void)rt_co_boot_fault_text(&b, &n, text, sizeof text);
    assert_string_equal(text, "SDO TPDO1 0x1800:1 of io (node 3) failed: abort 0x06090030");
}

static void test_the_mode_falls_back_when_refused_or_not_shown(void **st) {
    (void)st;
    static server_t s;
    static rt_co_boot_t b;
    rt_co_node_t n = node_of(RT_CO_PDO_MAPPING_WRITE);
    n.n_rpdo = n.n_tpdo = 0;
    dictionary(&s, 0, 0, 0);
    s.refuse_csv = 1;
    s.mirror_mode = 1;
    rt_co_boot_plan(&b, &n, 9, 3);
    assert_int_equal(run(&b, &s), RT_CO_BOOT_DONE);
    assert_int_equal(b.mode, 3);
    dictionary(&s, 0, 0, 0);                  /* csv taken but 0x6061 stays 0 (no device logic here) */
    rt_co_boot_plan(&b, &n, 9, 3);
    assert_int_equal(run(&b, &s), RT_CO_BOOT_FAILED);
    assert_int_equal(b.fault, RT_CO_BOOT_MODE_NOT_TAKEN);
    char text[256];
    (void)rt_co_boot_fault_text(&b, &n, text, sizeof text);
    assert_string_equal(text, "modes of operation display 0x6061 of io (node 3): found 0, expected 3");
    static const int want[][4] = {{1, 0x1017, 0, 100}, {0, 0x1000, 0, 0x000C0191},
                                  {0, 0x1400, 1, 0x203}, {1, 0x1400, 1, (int)0x80000203u}, /* unlisted */
                                  {0, 0x1800, 1, 0x183}, {1, 0x1800, 1, (int)0x80000183u},
                                  {1, 0x6060, 0, 9}, {0, 0x6061, 0, 0}, {1, 0x6060, 0, 3}, {0, 0x6061, 0, 0}};
    expect_log(&s, want, (int)(sizeof want / sizeof want[0]));
}

static void test_unlisted_pdos_are_set_not_valid(void **st) {
    (void)st;
    static server_t s;
    static rt_co_boot_t b;
    rt_co_node_t n = node_of(RT_CO_PDO_MAPPING_WRITE);
    n.n_rpdo = 0;                              /* RPDO1 valid on the node: disabled */
    dictionary(&s, 0, 0x60400010u, 0x606C0020u);
    put(&s, 0x1801, 1, 0x80000283u, 0);        /* TPDO2 not valid already: left alone */
    put(&s, 0x1802, 1, 0x383, 0x06010002u);    /* TPDO3 valid, its COB-ID read only: left valid */
    rt_co_boot_plan(&b, &n, 0, 0);             /* RPDO2..4, TPDO4: no such objects */
    assert_int_equal(run(&b, &s), RT_CO_BOOT_DONE);
    assert_int_equal(b.pdos_disabled, 1);
    assert_int_equal(b.pdos_left_valid, 1);
    assert_int_equal(b.pdos_written, 1);
    assert_int_equal(find(&s, 0x1400, 1)->value, 0x80000203u);
    assert_int_equal(find(&s, 0x1801, 1)->value, 0x80000283u);
    assert_int_equal(find(&s, 0x1802, 1)->value, 0x383u);
    for (int i = 0; i < s.n_log; i++)
        assert_false(s.log[i].write && s.log[i].index == 0x1801);
}

static void test_a_silent_node_is_asked_three_times(void **st) {
    (void)st;
    static server_t s;
    static rt_co_boot_t b;
    rt_co_node_t n = node_of(RT_CO_PDO_MAPPING_WRITE);
    n.n_rpdo = n.n_tpdo = 0;
    dictionary(&s, 0, 0, 0);
    s.silent = RT_CO_BOOT_RETRIES;            /* two requests lost: the third answered */
    rt_co_boot_plan(&b, &n, 0, 0);
    assert_int_equal(run(&b, &s), RT_CO_BOOT_DONE);
    dictionary(&s, 0, 0, 0);
    s.silent = RT_CO_BOOT_RETRIES + 1;
    rt_co_boot_plan(&b, &n, 0, 0);
    assert_int_equal(run(&b, &s), RT_CO_BOOT_FAILED);
    char text[256];
    (void)rt_co_boot_fault_text(&b, &n, text, sizeof text);
    assert_string_equal(text, "SDO 0x1017:0 of io (node 3) failed: abort 0x05040000");
}

static void test_a_device_of_another_profile_fails_naming_both(void **st) {
    (void)st;
    static server_t s;
    static rt_co_boot_t b;
    dictionary(&s, 0, 0, 0);
    put(&s, 0x1000, 0, 0x00020192u, 0); /* a CiA 402 drive at the I/O module's ID */
    const rt_co_node_t n = node_of(RT_CO_PDO_MAPPING_WRITE);
    rt_co_boot_plan(&b, &n, 0, 0);
    assert_int_equal(run(&b, &s), RT_CO_BOOT_FAILED);
    char text[256];
    (void)rt_co_boot_fault_text(&b, &n, text, sizeof text);
    assert_string_equal(text, "device type 0x1000 of io (node 3): found 0x00020192 (profile 402), expected profile "
                              "CiA 401 in bits 0-15");
    assert_int_equal(s.n_log, 2); /* nothing written after it */
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_the_mapping_is_written_in_cia301_order),
        cmocka_unit_test(test_a_refused_mapping_is_read_back_and_passes_when_equal),
        cmocka_unit_test(test_a_fixed_mapping_is_only_read_and_a_difference_fails_naming_it),
        cmocka_unit_test(test_a_count_that_differs_names_both_counts),
        cmocka_unit_test(test_a_refused_communication_parameter_fails_with_its_abort),
        cmocka_unit_test(test_the_mode_falls_back_when_refused_or_not_shown),
        cmocka_unit_test(test_a_silent_node_is_asked_three_times),
        cmocka_unit_test(test_unlisted_pdos_are_set_not_valid),
        cmocka_unit_test(test_a_device_of_another_profile_fails_naming_both),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
