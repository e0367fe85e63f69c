/* PI controller: law, anti-windup, dynamic limits, tracking, bad input. */
#include <float.h>

#include "check.h"
#include "svsdp/pi.h"

#ifdef SVSDP_REAL_FLOAT
#define BIG FLT_MAX
#define TOL 1e-5
#else
#define BIG DBL_MAX
#define TOL 1e-12
#endif

/* kp = 2, ti = 0.5 s: ki = 4 per s; output in [0, 100]. */
static const svsdp_pi_params_t P = {SVSDP_R(2.0), SVSDP_R(0.5), SVSDP_R(0.0), SVSDP_R(100.0)};

static svsdp_pi_inputs_t auto_in(svsdp_real error) {
    svsdp_pi_inputs_t in = {error, SVSDP_R(0.01), SVSDP_R(0.0), SVSDP_R(100.0), 0, SVSDP_R(0.0)};
    return in;
}

static void init_validates(void **unused) {
    (void)unused;
    svsdp_pi_state_t s;
    const svsdp_pi_params_t neg_kp = {SVSDP_R(-1.0), SVSDP_R(1.0), SVSDP_R(0.0), SVSDP_R(1.0)};
    const svsdp_pi_params_t zero_ti = {SVSDP_R(1.0), SVSDP_R(0.0), SVSDP_R(0.0), SVSDP_R(1.0)};
    const svsdp_pi_params_t inf_ti = {SVSDP_R(1.0), (svsdp_real)INFINITY, SVSDP_R(0.0), SVSDP_R(1.0)};
    const svsdp_pi_params_t nan_kp = {(svsdp_real)NAN, SVSDP_R(1.0), SVSDP_R(0.0), SVSDP_R(1.0)};
    const svsdp_pi_params_t equal = {SVSDP_R(1.0), SVSDP_R(1.0), SVSDP_R(1.0), SVSDP_R(1.0)};
    const svsdp_pi_params_t p_only = {SVSDP_R(0.0), SVSDP_R(1.0), SVSDP_R(0.0), SVSDP_R(1.0)};
    assert_int_equal(svsdp_pi_init(NULL, &s, SVSDP_R(0.0)), SVSDP_E_NULL);
    assert_int_equal(svsdp_pi_init(&P, NULL, SVSDP_R(0.0)), SVSDP_E_NULL);
    assert_int_equal(svsdp_pi_init(&neg_kp, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_pi_init(&zero_ti, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_pi_init(&inf_ti, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_pi_init(&nan_kp, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_pi_init(&equal, &s, SVSDP_R(1.0)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_pi_init(&P, &s, (svsdp_real)NAN), SVSDP_E_PARAM);
    assert_int_equal(svsdp_pi_init(&p_only, &s, SVSDP_R(0.5)), SVSDP_OK);
    /* initial_out is clamped into the static limits */
    assert_int_equal(svsdp_pi_init(&P, &s, SVSDP_R(150.0)), SVSDP_OK);
    assert_close(s.out, 100.0, 0.0);
    assert_close(s.integral, 100.0, 0.0);
}

static void constant_error_integrates_forward_euler(void **unused) {
    (void)unused;
    svsdp_pi_state_t s;
    svsdp_pi_outputs_t o;
    assert_int_equal(svsdp_pi_init(&P, &s, SVSDP_R(10.0)), SVSDP_OK);
    const svsdp_pi_inputs_t in = auto_in(SVSDP_R(1.5));
    for (int k = 0; k < 50; ++k) {
        svsdp_pi_step(&P, &s, &in, &o);
        /* out_k = kp e + I0 + ki e k dt: step k uses the k earlier increments */
        assert_close(o.out, 2.0 * 1.5 + 10.0 + 4.0 * 1.5 * 0.01 * k, TOL * 100.0);
        assert_close(o.p_part + o.i_part, o.out, TOL * 100.0);
        assert_int_equal(o.flags, 0u);
    }
}

static void leaves_the_limit_when_the_error_changes_sign(void **unused) {
    (void)unused;
    svsdp_pi_state_t s;
    svsdp_pi_outputs_t o;
    assert_int_equal(svsdp_pi_init(&P, &s, SVSDP_R(50.0)), SVSDP_OK);
    svsdp_pi_inputs_t in = auto_in(SVSDP_R(10.0));
    for (int k = 0; k < 500; ++k) { /* saturated after about 75 steps */
        svsdp_pi_step(&P, &s, &in, &o);
    }
    const svsdp_real frozen = s.integral;
    for (int k = 0; k < 10000; ++k) { /* 100 s saturated: a naive I would be 4000 */
        svsdp_pi_step(&P, &s, &in, &o);
        assert_close(s.integral, frozen, 0.0); /* conditional integration */
    }
    assert_close(o.out, 100.0, 0.0);
    assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
    assert_true(frozen <= SVSDP_R(100.0));
    in.error = SVSDP_R(-1.0);
    svsdp_pi_step(&P, &s, &in, &o);
    assert_true(o.out < SVSDP_R(100.0));
    assert_int_equal(o.flags, 0u);
    /* same at the low limit */
    in.error = SVSDP_R(-10.0);
    for (int k = 0; k < 10000; ++k) {
        svsdp_pi_step(&P, &s, &in, &o);
    }
    assert_close(o.out, 0.0, 0.0);
    assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
    in.error = SVSDP_R(1.0);
    svsdp_pi_step(&P, &s, &in, &o);
    assert_true(o.out > SVSDP_R(0.0));
}

static void shrinking_limit_leaves_no_wound_up_integral(void **unused) {
    (void)unused;
    svsdp_pi_state_t s;
    svsdp_pi_outputs_t o;
    assert_int_equal(svsdp_pi_init(&P, &s, SVSDP_R(80.0)), SVSDP_OK);
    svsdp_pi_inputs_t in = auto_in(SVSDP_R(0.5));
    in.hi = SVSDP_R(20.0); /* the feasibility bound drops below the integral */
    svsdp_pi_step(&P, &s, &in, &o);
    assert_close(o.out, 20.0, 0.0);
    assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
    assert_close(s.integral, 20.0, 0.0);
    in.error = SVSDP_R(-0.5);
    svsdp_pi_step(&P, &s, &in, &o);
    assert_close(o.out, 20.0 - 1.0, TOL * 100.0);
}

static void dynamic_limits_intersect_the_static_ones(void **unused) {
    (void)unused;
    svsdp_pi_state_t s;
    svsdp_pi_outputs_t o;
    assert_int_equal(svsdp_pi_init(&P, &s, SVSDP_R(50.0)), SVSDP_OK);
    svsdp_pi_inputs_t in = auto_in(SVSDP_R(0.0));
    in.lo = SVSDP_R(60.0);
    in.hi = SVSDP_R(70.0);
    svsdp_pi_step(&P, &s, &in, &o);
    assert_close(o.out, 60.0, 0.0);
    assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
    in.lo = SVSDP_R(-50.0); /* wider than static: static wins */
    in.hi = SVSDP_R(500.0);
    in.error = SVSDP_R(1000.0);
    svsdp_pi_step(&P, &s, &in, &o);
    assert_close(o.out, 100.0, 0.0);
    in.lo = SVSDP_R(40.0); /* crossed: midpoint */
    in.hi = SVSDP_R(30.0);
    svsdp_pi_step(&P, &s, &in, &o);
    assert_close(o.out, 35.0, 0.0);
    assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
    in.lo = SVSDP_R(150.0); /* entirely above the static range */
    in.hi = SVSDP_R(160.0);
    in.error = SVSDP_R(-1000.0);
    svsdp_pi_step(&P, &s, &in, &o);
    assert_close(o.out, 100.0, 0.0);
}

static void tracking_then_bumpless_return(void **unused) {
    (void)unused;
    svsdp_pi_state_t s;
    svsdp_pi_outputs_t o;
    assert_int_equal(svsdp_pi_init(&P, &s, SVSDP_R(0.0)), SVSDP_OK);
    svsdp_pi_inputs_t in = auto_in(SVSDP_R(7.0)); /* kp e = 14 */
    in.track = 1;
    in.track_value = SVSDP_R(42.0);
    for (int k = 0; k < 20; ++k) {
        svsdp_pi_step(&P, &s, &in, &o);
        assert_close(o.out, 42.0, 0.0);
        assert_int_equal(o.flags, 0u);
    }
    assert_close(o.i_part, 42.0 - 14.0, TOL * 100.0);
    in.track = 0;
    in.track_value = (svsdp_real)NAN; /* ignored in automatic */
    svsdp_pi_step(&P, &s, &in, &o);
    assert_close(o.out, 42.0, TOL * 100.0);
    assert_int_equal(o.flags, 0u);
    svsdp_pi_step(&P, &s, &in, &o); /* then integrates on: + ki e dt */
    assert_close(o.out, 42.0 + 4.0 * 7.0 * 0.01, TOL * 100.0);
}

static void tracking_value_is_clamped(void **unused) {
    (void)unused;
    svsdp_pi_state_t s;
    svsdp_pi_outputs_t o;
    assert_int_equal(svsdp_pi_init(&P, &s, SVSDP_R(0.0)), SVSDP_OK);
    svsdp_pi_inputs_t in = auto_in(SVSDP_R(0.0));
    in.track = 1;
    in.track_value = SVSDP_R(130.0);
    in.hi = SVSDP_R(90.0);
    svsdp_pi_step(&P, &s, &in, &o);
    assert_close(o.out, 90.0, 0.0);
    assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
    in.track = 0;
    svsdp_pi_step(&P, &s, &in, &o);
    assert_close(o.out, 90.0, 0.0);
}

static void invalid_input_holds(void **unused) {
    (void)unused;
    svsdp_pi_state_t s;
    svsdp_pi_outputs_t o;
    assert_int_equal(svsdp_pi_init(&P, &s, SVSDP_R(33.0)), SVSDP_OK);
    svsdp_pi_inputs_t bad[7];
    for (int k = 0; k < 7; ++k) {
        bad[k] = auto_in(SVSDP_R(1.0));
    }
    bad[0].error = (svsdp_real)NAN;
    bad[1].error = (svsdp_real)INFINITY;
    bad[2].dt_s = SVSDP_R(0.0);
    bad[3].dt_s = (svsdp_real)NAN;
    bad[4].lo = -(svsdp_real)INFINITY;
    bad[5].track = 1;
    bad[5].track_value = (svsdp_real)NAN;
    bad[6].error = BIG; /* finite, but kp * error overflows */
    for (int k = 0; k < 7; ++k) {
        svsdp_pi_step(&P, &s, &bad[k], &o);
        assert_close(o.out, 33.0, 0.0);
        assert_int_equal(o.flags, SVSDP_FLAG_INPUT_INVALID);
        assert_close(s.integral, 33.0, 0.0);
    }
}

static void set_integral_presets(void **unused) {
    (void)unused;
    svsdp_pi_state_t s;
    svsdp_pi_outputs_t o;
    assert_int_equal(svsdp_pi_init(&P, &s, SVSDP_R(0.0)), SVSDP_OK);
    assert_int_equal(svsdp_pi_set_integral(NULL, SVSDP_R(1.0)), SVSDP_E_NULL);
    assert_int_equal(svsdp_pi_set_integral(&s, (svsdp_real)NAN), SVSDP_E_PARAM);
    assert_int_equal(svsdp_pi_set_integral(&s, SVSDP_R(25.0)), SVSDP_OK);
    const svsdp_pi_inputs_t in = auto_in(SVSDP_R(2.0));
    svsdp_pi_step(&P, &s, &in, &o);
    assert_close(o.out, 29.0, 0.0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(init_validates),
        cmocka_unit_test(constant_error_integrates_forward_euler),
        cmocka_unit_test(leaves_the_limit_when_the_error_changes_sign),
        cmocka_unit_test(shrinking_limit_leaves_no_wound_up_integral),
        cmocka_unit_test(dynamic_limits_intersect_the_static_ones),
        cmocka_unit_test(tracking_then_bumpless_return),
        cmocka_unit_test(tracking_value_is_clamped),
        cmocka_unit_test(invalid_input_holds),
        cmocka_unit_test(set_integral_presets),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
