/* test_co_pdo.c - PDO mapping: packing LSB first, sub-byte and signed
 * entries, the 64-bit limit (mapping overflow), short frames. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "co/co.h"

typedef struct {
    uint16_t statusword;
    int32_t position_inc;
    int16_t torque_permille;
    uint8_t flag;
    uint8_t nibble;
    uint64_t wide;
} values_t;

static void test_pack_unpack(void **st)
{
    (void)st;
    const co_pdo_entry_t e[] = {
        {0x6041, 0, 16, 0, offsetof(values_t, statusword)},
        {0x6064, 0, 32, 1, offsetof(values_t, position_inc)},
        {0x6077, 0, 16, 1, offsetof(values_t, torque_permille)},
    };
    const co_pdo_map_t m = {e, 3};
    values_t v = {.statusword = 0x1637, .position_inc = -2, .torque_permille = -300};
    co_frame_t f = {.id = 0x185};
    assert_int_equal(co_pdo_check(&m), 8);
    assert_int_equal(co_pdo_pack(&m, &v, &f), 8);
    const uint8_t want[8] = {0x37, 0x16, 0xFE, 0xFF, 0xFF, 0xFF, 0xD4, 0xFE};
    assert_memory_equal(f.data, want, 8);
    assert_int_equal(f.id, 0x185);
    values_t back;
    memset(&back, 0x55, sizeof back);
    assert_int_equal(co_pdo_unpack(&m, &f, &back), 8);
    assert_int_equal(back.statusword, 0x1637);
    assert_int_equal(back.position_inc, -2);
    assert_int_equal(back.torque_permille, -300);
}

static void test_bits(void **st)
{
    (void)st;
    const co_pdo_entry_t e[] = {
        {0x2000, 1, 1, 0, offsetof(values_t, flag)},
        {0x2000, 2, 4, 1, offsetof(values_t, nibble)},
        {0x2000, 3, 16, 0, offsetof(values_t, statusword)},
    };
    const co_pdo_map_t m = {e, 3};
    values_t v = {.flag = 1, .nibble = 0x0E /* -2 in 4 bits */, .statusword = 0xABCD};
    co_frame_t f;
    assert_int_equal(co_pdo_check(&m), 3);  /* 21 bits */
    assert_int_equal(co_pdo_pack(&m, &v, &f), 3);
    /* bit 0: 1; bits 1-4: 0xE; bits 5-20: 0xABCD */
    uint32_t w = 1u | (0xEu << 1) | (0xABCDu << 5);
    assert_int_equal(f.data[0], w & 0xFF);
    assert_int_equal(f.data[1], (w >> 8) & 0xFF);
    assert_int_equal(f.data[2], (w >> 16) & 0xFF);
    assert_int_equal(f.data[3], 0);
    values_t b = {0};
    assert_int_equal(co_pdo_unpack(&m, &f, &b), 3);
    assert_int_equal(b.flag, 1);
    assert_int_equal((int8_t)b.nibble, -2);  /* sign-extended */
    assert_int_equal(b.statusword, 0xABCD);
    /* a value wider than its bits is cut to them */
    v.flag = 0xFF;
    v.nibble = 0;
    v.statusword = 0;
    co_pdo_pack(&m, &v, &f);
    assert_int_equal(f.data[0], 1);
}

static void test_64_bits_and_overflow(void **st)
{
    (void)st;
    const co_pdo_entry_t one[] = {{0x2001, 0, 64, 0, offsetof(values_t, wide)}};
    const co_pdo_map_t m64 = {one, 1};
    values_t v = {.wide = 0x0123456789ABCDEFull};
    co_frame_t f;
    assert_int_equal(co_pdo_pack(&m64, &v, &f), 8);
    assert_int_equal(f.data[0], 0xEF);
    assert_int_equal(f.data[7], 0x01);
    values_t b = {0};
    assert_int_equal(co_pdo_unpack(&m64, &f, &b), 8);
    assert_true(b.wide == 0x0123456789ABCDEFull);

    const co_pdo_entry_t over[] = {
        {0x6041, 0, 16, 0, offsetof(values_t, statusword)},
        {0x6064, 0, 32, 1, offsetof(values_t, position_inc)},
        {0x6077, 0, 16, 1, offsetof(values_t, torque_permille)},
        {0x2000, 1, 1, 0, offsetof(values_t, flag)},
    };
    const co_pdo_map_t mo = {over, 4};  /* 65 bits */
    assert_int_equal(co_pdo_check(&mo), CO_ERR_PDO_OVERFLOW);
    assert_int_equal(co_pdo_pack(&mo, &v, &f), CO_ERR_PDO_OVERFLOW);
    assert_int_equal(co_pdo_unpack(&mo, &f, &b), CO_ERR_PDO_OVERFLOW);
    const co_pdo_entry_t zero[] = {{0x2000, 1, 0, 0, 0}};
    assert_int_equal(co_pdo_check(&(co_pdo_map_t){zero, 1}), CO_ERR_PDO_OVERFLOW);
    const co_pdo_entry_t big[] = {{0x2000, 1, 65, 0, 0}};
    assert_int_equal(co_pdo_check(&(co_pdo_map_t){big, 1}), CO_ERR_PDO_OVERFLOW);
    assert_int_equal(co_pdo_check(&(co_pdo_map_t){NULL, 0}), 0);
    assert_int_equal(co_pdo_check(&(co_pdo_map_t){NULL, 1}), CO_ERR_ARG);
    assert_int_equal(co_pdo_check(NULL), CO_ERR_ARG);
}

static void test_short_frame(void **st)
{
    (void)st;
    const co_pdo_entry_t e[] = {{0x6041, 0, 16, 0, offsetof(values_t, statusword)},
                                {0x6064, 0, 32, 1, offsetof(values_t, position_inc)}};
    const co_pdo_map_t m = {e, 2};
    co_frame_t f = {.id = 0x185, .len = 5, .data = {1, 2, 3, 4, 5}};
    values_t b = {.statusword = 7};
    assert_int_equal(co_pdo_unpack(&m, &f, &b), CO_ERR_PDO_LENGTH);
    assert_int_equal(b.statusword, 7);  /* nothing written */
    f.len = 8;  /* longer than the mapping: the rest ignored */
    assert_int_equal(co_pdo_unpack(&m, &f, &b), 6);
    assert_int_equal(b.statusword, 0x0201);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pack_unpack),
        cmocka_unit_test(test_bits),
        cmocka_unit_test(test_64_bits_and_overflow),
        cmocka_unit_test(test_short_frame),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
