/* Proportional valve flow-to-command inversion (svsdp/valve.h), with the
 * bench table of configs/plant.yaml. */
#include "check.h"
#include "svsdp/valve.h"

#define KV_D 1.44e-7
#define PT_D 1.0e5
#define DPMIN_D 1.0e5

static const double table_d[SVSDP_VALVE_TABLE_POINTS] = {0.0, 0.02, 0.07, 0.14, 0.23, 0.33,
                                                         0.45, 0.58, 0.71, 0.85, 1.0};

static svsdp_valve_params_t bench(void) {
    svsdp_valve_params_t p;
    p.flow_coefficient = (svsdp_real)KV_D;
    for (int i = 0; i < SVSDP_VALVE_TABLE_POINTS; ++i) {
        p.opening_at_command[i] = (svsdp_real)table_d[i];
    }
    p.tank_pressure_Pa = (svsdp_real)PT_D;
    p.dp_min_Pa = (svsdp_real)DPMIN_D;
    return p;
}

/* The characteristic from valve.h, in double: Kv a(u) sqrt(max(p - pT, dp_min)). */
static double flow_ref(double u, double p) {
    const double c = fmin(fmax(u, 0.0), 1.0) * 10.0;
    int i = (int)c;
    if (i > 9) {
        i = 9;
    }
    const double a = table_d[i] + (c - (double)i) * (table_d[i + 1] - table_d[i]);
    return KV_D * a * sqrt(fmax(p - PT_D, DPMIN_D));
}

static const double pressures[] = {-0.9e5, 0.0, 1.0e5, 1.5e5, 2.0e5, 5.0e5, 30.0e5, 35.0e5, 100.0e5, 250.0e5};
#define N_P ((int)(sizeof pressures / sizeof pressures[0]))

static void flow_matches_the_table(void **unused) {
    (void)unused;
    const svsdp_valve_params_t p = bench();
    for (int k = 0; k < N_P; ++k) {
        for (int i = 0; i < SVSDP_VALVE_TABLE_POINTS; ++i) {
            const double u = 0.1 * (double)i;
            const double want = KV_D * table_d[i] * sqrt(fmax(pressures[k] - PT_D, DPMIN_D));
            assert_close(svsdp_valve_flow(&p, (svsdp_real)u, (svsdp_real)pressures[k]), want,
                         50.0 * CHECK_EPS * KV_D * sqrt(250.0e5));
        }
        for (int m = 0; m <= 1000; ++m) {
            const double u = 0.001 * (double)m;
            const double want = flow_ref(u, pressures[k]);
            assert_close(svsdp_valve_flow(&p, (svsdp_real)u, (svsdp_real)pressures[k]), want,
                         50.0 * CHECK_EPS * KV_D * sqrt(250.0e5));
        }
    }
    /* a hand value: u = 0.65 is half way between 0.45 and 0.58; dp = 34 bar */
    assert_close(svsdp_valve_flow(&p, SVSDP_R(0.65), SVSDP_R(35.0e5)), 1.44e-7 * 0.515 * sqrt(34.0e5),
                 1e-5 * 1.44e-7 * 0.515 * sqrt(34.0e5));
    /* the command is clamped into [0, 1] */
    assert_close(svsdp_valve_flow(&p, SVSDP_R(-0.5), SVSDP_R(35.0e5)), 0.0, 0.0);
    assert_close(svsdp_valve_flow(&p, SVSDP_R(1.7), SVSDP_R(35.0e5)), svsdp_valve_flow(&p, SVSDP_R(1.0), SVSDP_R(35.0e5)),
                 0.0);
}

static void command_inverts_flow_over_the_table(void **unused) {
    (void)unused;
    const svsdp_valve_params_t p = bench();
    for (int k = 0; k < N_P; ++k) {
        const svsdp_real pk = (svsdp_real)pressures[k];
        /* commands -> flow -> command, many points inside every segment */
        for (int m = 0; m < 1000; ++m) {
            const svsdp_real u = (svsdp_real)(0.001 * (double)m);
            const svsdp_real q = svsdp_valve_flow(&p, u, pk);
            unsigned flags = 0u;
            const svsdp_real back = svsdp_valve_command(&p, q, pk, &flags);
            assert_int_equal(flags, 0u);
            if (!(fabs((double)back - (double)u) <= 1000.0 * CHECK_EPS)) {
                print_error("p = %g Pa, u = %.6f: command(flow(u)) = %.9f\n", (double)pk, (double)u, (double)back);
                fail();
            }
        }
        /* flows -> command -> flow, up to fully open */
        const double q_full = KV_D * sqrt(fmax(pressures[k] - PT_D, DPMIN_D));
        for (int m = 0; m < 1000; ++m) {
            const double q = q_full * 0.001 * (double)m;
            unsigned flags = 0u;
            const svsdp_real u = svsdp_valve_command(&p, (svsdp_real)q, pk, &flags);
            assert_int_equal(flags, 0u);
            assert_true(u >= SVSDP_R(0.0) && u <= SVSDP_R(1.0));
            assert_close(svsdp_valve_flow(&p, u, pk), q, 1000.0 * CHECK_EPS * q_full);
        }
    }
    /* hand value: a = 0.5 lies between 0.45 (u 0.6) and 0.58 (u 0.7) */
    unsigned flags = 0u;
    const svsdp_real u = svsdp_valve_command(&p, (svsdp_real)(KV_D * 0.5 * sqrt(34.0e5)), SVSDP_R(35.0e5), &flags);
    assert_close(u, 0.6 + 0.05 / 0.13 * 0.1, 100.0 * CHECK_EPS);
    assert_int_equal(flags, 0u);
}

static void command_is_monotonic_in_flow(void **unused) {
    (void)unused;
    const svsdp_valve_params_t p = bench();
    const double q_full = KV_D * sqrt(34.0e5);
    svsdp_real last = SVSDP_R(-1.0);
    for (int m = 0; m <= 2000; ++m) {
        unsigned flags = 0u;
        const svsdp_real u = svsdp_valve_command(&p, (svsdp_real)(q_full * 0.0005 * (double)m), SVSDP_R(35.0e5), &flags);
        assert_true(u >= last);
        last = u;
    }
    assert_close(last, 1.0, 0.0);
}

static void command_saturates_above_full_opening(void **unused) {
    (void)unused;
    const svsdp_valve_params_t p = bench();
    for (int k = 0; k < N_P; ++k) {
        const svsdp_real pk = (svsdp_real)pressures[k];
        const double q_full = KV_D * sqrt(fmax(pressures[k] - PT_D, DPMIN_D));
        const double factors[] = {1.001, 1.5, 10.0, 1.0e6};
        for (int m = 0; m < 4; ++m) {
            unsigned flags = 0u;
            assert_close(svsdp_valve_command(&p, (svsdp_real)(factors[m] * q_full), pk, &flags), 1.0, 0.0);
            assert_int_equal(flags, SVSDP_FLAG_SATURATED);
        }
        /* exactly the full-open flow is reachable: command 1, not saturated */
        {
            unsigned flags = 0u;
            const svsdp_real q_open = svsdp_valve_flow(&p, SVSDP_R(1.0), pk);
            assert_close(svsdp_valve_command(&p, q_open, pk, &flags), 1.0, 0.0);
            assert_int_equal(flags, 0u);
        }
        /* just below full opening: not saturated */
        const double below[] = {0.999, 0.9999};
        for (int m = 0; m < 2; ++m) {
            unsigned flags = 0u;
            const svsdp_real u = svsdp_valve_command(&p, (svsdp_real)(below[m] * q_full), pk, &flags);
            assert_int_equal(flags, 0u);
            assert_true(u < SVSDP_R(1.0) && u > SVSDP_R(0.99));
        }
    }
}

static void negative_flow_is_infeasible_and_closes(void **unused) {
    (void)unused;
    const svsdp_valve_params_t p = bench();
    const double q[] = {-1.0e-12, -1.0e-6, -1.0e-3};
    for (int m = 0; m < 3; ++m) {
        unsigned flags = 0u;
        assert_close(svsdp_valve_command(&p, (svsdp_real)q[m], SVSDP_R(35.0e5), &flags), 0.0, 0.0);
        assert_int_equal(flags, SVSDP_FLAG_INFEASIBLE);
    }
    /* zero flow: closed, and no flag */
    unsigned flags = 0u;
    assert_close(svsdp_valve_command(&p, SVSDP_R(0.0), SVSDP_R(35.0e5), &flags), 0.0, 0.0);
    assert_int_equal(flags, 0u);
}

static void non_finite_input_closes_with_input_invalid(void **unused) {
    (void)unused;
    const svsdp_valve_params_t p = bench();
    const svsdp_real bad[] = {(svsdp_real)NAN, (svsdp_real)INFINITY, -(svsdp_real)INFINITY};
    for (int m = 0; m < 3; ++m) {
        unsigned flags = 0u;
        svsdp_real u = svsdp_valve_command(&p, bad[m], SVSDP_R(35.0e5), &flags);
        assert_close(u, 0.0, 0.0);
        assert_int_equal(flags, SVSDP_FLAG_INPUT_INVALID);
        flags = 0u;
        u = svsdp_valve_command(&p, SVSDP_R(1.0e-4), bad[m], &flags);
        assert_close(u, 0.0, 0.0);
        assert_int_equal(flags, SVSDP_FLAG_INPUT_INVALID);
    }
}

static void flags_are_ored_into_the_callers_word(void **unused) {
    (void)unused;
    const svsdp_valve_params_t p = bench();
    unsigned flags = SVSDP_FLAG_RATE_LIMITED;
    (void)svsdp_valve_command(&p, SVSDP_R(-1.0e-6), SVSDP_R(35.0e5), &flags);
    assert_int_equal(flags, SVSDP_FLAG_RATE_LIMITED | SVSDP_FLAG_INFEASIBLE);
    (void)svsdp_valve_command(&p, SVSDP_R(1.0), SVSDP_R(35.0e5), &flags);
    assert_int_equal(flags, SVSDP_FLAG_RATE_LIMITED | SVSDP_FLAG_INFEASIBLE | SVSDP_FLAG_SATURATED);
}

static void small_pressure_drop_is_floored_at_dp_min(void **unused) {
    (void)unused;
    const svsdp_valve_params_t p = bench();
    /* p - pT = 1 bar = dp_min: the reference of the floor */
    const svsdp_real p_floor = (svsdp_real)(PT_D + DPMIN_D);
    const double below[] = {PT_D + 0.5 * DPMIN_D, PT_D, 0.0, -1.0e5, -1.0e7};
    for (int k = 0; k < 5; ++k) {
        const svsdp_real pk = (svsdp_real)below[k];
        for (int m = 0; m <= 10; ++m) {
            const svsdp_real u = (svsdp_real)(0.1 * (double)m);
            assert_close(svsdp_valve_flow(&p, u, pk), svsdp_valve_flow(&p, u, p_floor), 0.0);
            assert_close(svsdp_valve_flow(&p, u, pk), KV_D * table_d[m] * sqrt(DPMIN_D),
                         100.0 * CHECK_EPS * KV_D * sqrt(DPMIN_D));
        }
        /* the command for a flow stays finite and equals the one at the floor */
        const svsdp_real q = (svsdp_real)(0.3 * KV_D * sqrt(DPMIN_D));
        unsigned f1 = 0u, f2 = 0u;
        const svsdp_real u1 = svsdp_valve_command(&p, q, pk, &f1);
        const svsdp_real u2 = svsdp_valve_command(&p, q, p_floor, &f2);
        assert_true(svsdp_finite(u1));
        assert_close(u1, u2, 0.0);
        assert_int_equal(f1, 0u);
        assert_int_equal(f2, 0u);
        assert_close(u1, 0.4 + 0.07 / 0.10 * 0.1, 100.0 * CHECK_EPS); /* a = 0.3: between 0.23 (u 0.4) and 0.33 (u 0.5) */
    }
    /* just above the floor the real drop is used */
    const svsdp_real q = (svsdp_real)(0.3 * KV_D * sqrt(4.0e5));
    unsigned flags = 0u;
    const svsdp_real u = svsdp_valve_command(&p, q, SVSDP_R(5.0e5), &flags);
    assert_close(svsdp_valve_flow(&p, u, SVSDP_R(5.0e5)), 0.3 * KV_D * sqrt(4.0e5), 100.0 * CHECK_EPS * KV_D * 1e3);
    assert_close(u, 0.4 + 0.07 / 0.10 * 0.1, 100.0 * CHECK_EPS);
}

static void check_accepts_the_bench_table(void **unused) {
    (void)unused;
    const svsdp_valve_params_t p = bench();
    assert_int_equal(svsdp_valve_check(&p), SVSDP_OK);
    assert_int_equal(svsdp_valve_check(NULL), SVSDP_E_NULL);
}

static void check_rejects_a_table_that_does_not_increase(void **unused) {
    (void)unused;
    for (int i = 1; i < SVSDP_VALVE_TABLE_POINTS - 1; ++i) {
        svsdp_valve_params_t p = bench();
        p.opening_at_command[i] = p.opening_at_command[i - 1]; /* flat */
        assert_int_equal(svsdp_valve_check(&p), SVSDP_E_PARAM);
        p = bench();
        p.opening_at_command[i] = p.opening_at_command[i + 1]; /* flat on the other side */
        assert_int_equal(svsdp_valve_check(&p), SVSDP_E_PARAM);
        p = bench();
        p.opening_at_command[i] = p.opening_at_command[i - 1] - SVSDP_R(0.01); /* falls */
        assert_int_equal(svsdp_valve_check(&p), SVSDP_E_PARAM);
        p = bench();
        p.opening_at_command[i] = (svsdp_real)NAN;
        assert_int_equal(svsdp_valve_check(&p), SVSDP_E_PARAM);
    }
    svsdp_valve_params_t p = bench();
    p.opening_at_command[9] = SVSDP_R(1.0); /* reaches 1 one point early */
    assert_int_equal(svsdp_valve_check(&p), SVSDP_E_PARAM);
    /* reversed table */
    for (int i = 0; i < SVSDP_VALVE_TABLE_POINTS; ++i) {
        p.opening_at_command[i] = (svsdp_real)table_d[SVSDP_VALVE_TABLE_POINTS - 1 - i];
    }
    assert_int_equal(svsdp_valve_check(&p), SVSDP_E_PARAM);
}

static void check_rejects_bad_ends_and_constants(void **unused) {
    (void)unused;
    svsdp_valve_params_t p = bench();
    p.opening_at_command[0] = SVSDP_R(0.01);
    assert_int_equal(svsdp_valve_check(&p), SVSDP_E_PARAM);
    p = bench();
    p.opening_at_command[SVSDP_VALVE_TABLE_POINTS - 1] = SVSDP_R(0.99);
    assert_int_equal(svsdp_valve_check(&p), SVSDP_E_PARAM);
    p = bench();
    p.opening_at_command[SVSDP_VALVE_TABLE_POINTS - 1] = SVSDP_R(1.1);
    assert_int_equal(svsdp_valve_check(&p), SVSDP_E_PARAM);
    const svsdp_real bad_positive[] = {SVSDP_R(0.0), SVSDP_R(-1.0e-7), (svsdp_real)NAN, (svsdp_real)INFINITY};
    for (int k = 0; k < 4; ++k) {
        p = bench();
        p.flow_coefficient = bad_positive[k];
        assert_int_equal(svsdp_valve_check(&p), SVSDP_E_PARAM);
        p = bench();
        p.dp_min_Pa = bad_positive[k];
        assert_int_equal(svsdp_valve_check(&p), SVSDP_E_PARAM);
    }
    p = bench();
    p.tank_pressure_Pa = (svsdp_real)NAN;
    assert_int_equal(svsdp_valve_check(&p), SVSDP_E_PARAM);
    p = bench();
    p.tank_pressure_Pa = (svsdp_real)INFINITY;
    assert_int_equal(svsdp_valve_check(&p), SVSDP_E_PARAM);
    p = bench();
    p.tank_pressure_Pa = SVSDP_R(0.0); /* any finite tank pressure */
    assert_int_equal(svsdp_valve_check(&p), SVSDP_OK);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(flow_matches_the_table),
        cmocka_unit_test(command_inverts_flow_over_the_table),
        cmocka_unit_test(command_is_monotonic_in_flow),
        cmocka_unit_test(command_saturates_above_full_opening),
        cmocka_unit_test(negative_flow_is_infeasible_and_closes),
        cmocka_unit_test(non_finite_input_closes_with_input_invalid),
        cmocka_unit_test(flags_are_ored_into_the_callers_word),
        cmocka_unit_test(small_pressure_drop_is_floored_at_dp_min),
        cmocka_unit_test(check_accepts_the_bench_table),
        cmocka_unit_test(check_rejects_a_table_that_does_not_increase),
        cmocka_unit_test(check_rejects_bad_ends_and_constants),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
