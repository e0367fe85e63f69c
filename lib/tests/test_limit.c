/* Saturation and rate limiter. */
#include "check.h"
#include "svsdp/limit.h"

static void saturation_clamps_and_flags(void **unused) {
    (void)unused;
    unsigned flags = 0u;
    assert_close(svsdp_saturate(SVSDP_R(2.0), SVSDP_R(-1.0), SVSDP_R(1.0), SVSDP_R(0.0), &flags), 1.0, 0.0);
    assert_int_equal(flags, SVSDP_FLAG_SATURATED);
    flags = 0u;
    assert_close(svsdp_saturate(SVSDP_R(-3.0), SVSDP_R(-1.0), SVSDP_R(1.0), SVSDP_R(0.0), &flags), -1.0, 0.0);
    assert_int_equal(flags, SVSDP_FLAG_SATURATED);
    flags = 0u;
    assert_close(svsdp_saturate(SVSDP_R(0.25), SVSDP_R(-1.0), SVSDP_R(1.0), SVSDP_R(0.0), &flags), 0.25, 0.0);
    assert_int_equal(flags, 0u);
}

static void saturation_rejects_nan_with_fallback(void **unused) {
    (void)unused;
    unsigned flags = 0u;
    assert_close(svsdp_saturate((svsdp_real)NAN, SVSDP_R(-1.0), SVSDP_R(1.0), SVSDP_R(0.5), &flags), 0.5, 0.0);
    assert_int_equal(flags, SVSDP_FLAG_INPUT_INVALID);
    flags = 0u;
    assert_close(svsdp_saturate(SVSDP_R(0.0), SVSDP_R(-1.0), (svsdp_real)INFINITY, SVSDP_R(0.5), &flags), 0.5, 0.0);
    assert_int_equal(flags, SVSDP_FLAG_INPUT_INVALID);
}

static void saturation_with_crossed_bounds_uses_the_midpoint(void **unused) {
    (void)unused;
    unsigned flags = 0u;
    assert_close(svsdp_saturate(SVSDP_R(5.0), SVSDP_R(2.0), SVSDP_R(1.0), SVSDP_R(0.0), &flags), 1.5, 0.0);
    assert_int_equal(flags, SVSDP_FLAG_SATURATED);
}

static void rate_limiter_limits_both_directions(void **unused) {
    (void)unused;
    const svsdp_rate_limiter_params_t p = {SVSDP_R(10.0), SVSDP_R(5.0)};
    svsdp_rate_limiter_state_t s;
    svsdp_rate_limiter_outputs_t o;
    assert_int_equal(svsdp_rate_limiter_init(&p, &s, SVSDP_R(0.0)), SVSDP_OK);
    svsdp_rate_limiter_inputs_t in = {SVSDP_R(100.0), SVSDP_R(0.01)};
    for (int k = 0; k < 10; ++k) {
        svsdp_rate_limiter_step(&p, &s, &in, &o);
        assert_int_equal(o.flags, SVSDP_FLAG_RATE_LIMITED);
    }
    assert_close(o.out, 1.0, 1e-5);
    in.u = SVSDP_R(-100.0);
    svsdp_rate_limiter_step(&p, &s, &in, &o);
    assert_close(o.out, 0.95, 1e-5);
    in.u = SVSDP_R(0.9);
    svsdp_rate_limiter_step(&p, &s, &in, &o);
    assert_close(o.out, 0.9, 1e-6);
    assert_int_equal(o.flags, 0u);
}

static void rate_limiter_holds_on_bad_input(void **unused) {
    (void)unused;
    const svsdp_rate_limiter_params_t p = {SVSDP_R(10.0), SVSDP_R(5.0)};
    svsdp_rate_limiter_state_t s;
    svsdp_rate_limiter_outputs_t o;
    assert_int_equal(svsdp_rate_limiter_init(&p, &s, SVSDP_R(2.0)), SVSDP_OK);
    const svsdp_rate_limiter_inputs_t bad_u = {(svsdp_real)NAN, SVSDP_R(0.01)};
    svsdp_rate_limiter_step(&p, &s, &bad_u, &o);
    assert_close(o.out, 2.0, 0.0);
    assert_int_equal(o.flags, SVSDP_FLAG_INPUT_INVALID);
    const svsdp_rate_limiter_inputs_t bad_dt = {SVSDP_R(3.0), SVSDP_R(0.0)};
    svsdp_rate_limiter_step(&p, &s, &bad_dt, &o);
    assert_close(o.out, 2.0, 0.0);
    assert_int_equal(o.flags, SVSDP_FLAG_INPUT_INVALID);
}

static void rate_limiter_init_rejects_bad_rates(void **unused) {
    (void)unused;
    svsdp_rate_limiter_state_t s;
    const svsdp_rate_limiter_params_t zero = {SVSDP_R(0.0), SVSDP_R(1.0)};
    const svsdp_rate_limiter_params_t nan = {SVSDP_R(1.0), (svsdp_real)NAN};
    assert_int_equal(svsdp_rate_limiter_init(&zero, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_rate_limiter_init(&nan, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_rate_limiter_init(NULL, &s, SVSDP_R(0.0)), SVSDP_E_NULL);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(saturation_clamps_and_flags),
        cmocka_unit_test(saturation_rejects_nan_with_fallback),
        cmocka_unit_test(saturation_with_crossed_bounds_uses_the_midpoint),
        cmocka_unit_test(rate_limiter_limits_both_directions),
        cmocka_unit_test(rate_limiter_holds_on_bad_input),
        cmocka_unit_test(rate_limiter_init_rejects_bad_rates),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
