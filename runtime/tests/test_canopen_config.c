/* test_canopen_config.c - configs/canopen.yaml's PDO maps are what the
 * CANopen core takes: every map passes co_pdo_check with the length the
 * loader computed, and packing the driver's values (rt_co_values_t) then
 * unpacking them gives them back; the frame length formula's known
 * values. Run from the repository's root (make runtime-test). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "co/co.h"
#include "rt_canopen_config.h"

static void test_frame_bits(void **st) {
    (void)st;
    assert_int_equal(rt_co_frame_bits(0), 55);   /* SYNC without counter */
    assert_int_equal(rt_co_frame_bits(1), 65);   /* heartbeat */
    assert_int_equal(rt_co_frame_bits(8), 135);
}

static void test_maps_pack_and_unpack(void **st) {
    (void)st;
    static rt_canopen_config_t c;
    char err[1024];
    assert_int_equal(rt_canopen_config_load("configs/canopen.yaml", 1e-3, &c, err, sizeof err), 0);
    rt_co_values_t in, out;
    memset(&in, 0, sizeof in);
    in.controlword = 0x000F;
    in.target_velocity = -123456;
    in.statusword = 0x0637;
    in.velocity_actual = 654321;
    in.torque_actual = -42;
    in.position = 350000u;
    in.pressure_a = 12345;
    in.pressure_b = -7;
    in.valve_a = 32767;
    in.valve_b = 0;
    for (int n = 0; n < RT_CO_NODES; ++n) {
        for (int rx = 0; rx < 2; ++rx) {
            const rt_co_pdo_t *pdos = rx ? c.node[n].rpdo : c.node[n].tpdo;
            const size_t count = rx ? c.node[n].n_rpdo : c.node[n].n_tpdo;
            for (size_t p = 0; p < count; ++p) {
                const co_pdo_map_t m = {pdos[p].entries, pdos[p].count};
                co_frame_t f;
                memset(&out, 0, sizeof out);
                assert_int_equal(co_pdo_check(&m), (int)(pdos[p].bits + 7u) / 8);
                assert_int_equal(co_pdo_pack(&m, &in, &f), (int)(pdos[p].bits + 7u) / 8);
                assert_true(co_pdo_unpack(&m, &f, &out) > 0);
                for (size_t e = 0; e < m.count; ++e) {
                    const size_t off = m.entries[e].offset, size = (m.entries[e].bits + 7u) / 8u;
                    assert_memory_equal((const char *)&in + off, (const char *)&out + off, size);
                }
            }
        }
    }
    const rt_co_bus_load_t b = rt_canopen_bus_load(&c, 1e-3);
    assert_true(b.load > 0.0 && b.load <= c.bus_load_max);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frame_bits),
        cmocka_unit_test(test_maps_pack_and_unpack),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
