/* Jerk-limited point-to-point trajectory. */
#include "check.h"
#include "svsdp/trajectory.h"

#include <string.h>

/* Relative slack on the limits: a few roundings of the planner. */
#define LIMIT_TOL (64.0 * CHECK_EPS)

/* fig. 9 of the paper: v 0.125 m/s, a 0.5 m/s^2; jerk our choice. */
static const svsdp_trajectory_params_t FIG9 = {SVSDP_R(0.125), SVSDP_R(0.5), SVSDP_R(5.0),
                                               SVSDP_R(0.0), SVSDP_R(0.7)};

typedef struct {
    double v_peak, a_peak, j_peak; /* largest magnitudes seen */
    double x_lo, x_hi;             /* range of positions seen */
    int steps;                     /* steps until moving == 0 */
    svsdp_trajectory_outputs_t last;
} run_t;

/* Step until the plan ends (at most max_steps), checking the limits at every
 * sample. */
static run_t run(const svsdp_trajectory_params_t *p, svsdp_trajectory_state_t *s, double dt,
                 int max_steps) {
    const svsdp_trajectory_inputs_t in = {(svsdp_real)dt};
    run_t r;
    memset(&r, 0, sizeof r);
    r.x_lo = 1e30;
    r.x_hi = -1e30;
    do {
        svsdp_trajectory_step(p, s, &in, &r.last);
        ++r.steps;
        assert_int_equal(r.last.flags, 0u);
        const double v = fabs((double)r.last.v_mps), a = fabs((double)r.last.a_mps2);
        const double j = fabs((double)r.last.j_mps3), x = (double)r.last.x_m;
        assert_true(v <= (double)p->v_max_mps * (1.0 + LIMIT_TOL));
        assert_true(a <= (double)p->a_max_mps2 * (1.0 + LIMIT_TOL));
        assert_true(j <= (double)p->j_max_mps3 * (1.0 + LIMIT_TOL));
        r.v_peak = fmax(r.v_peak, v);
        r.a_peak = fmax(r.a_peak, a);
        r.j_peak = fmax(r.j_peak, j);
        r.x_lo = fmin(r.x_lo, x);
        r.x_hi = fmax(r.x_hi, x);
    } while (r.last.moving && r.steps < max_steps);
    assert_int_equal(r.last.moving, 0);
    return r;
}

/* Ends exactly at x_target, at rest, without overshoot. */
static void assert_ends_at(const run_t *r, double x0, double target) {
    assert_close(r->last.x_m, (svsdp_real)target, 0.0);
    assert_close(r->last.v_mps, 0.0, 0.0);
    assert_close(r->last.a_mps2, 0.0, 0.0);
    assert_close(r->last.j_mps3, 0.0, 0.0);
    const double tol = 4.0 * CHECK_EPS * fmax(fabs(x0), fabs(target));
    assert_true(r->x_lo >= fmin(x0, target) - tol);
    assert_true(r->x_hi <= fmax(x0, target) + tol);
}

static void long_move_is_the_full_seven_segments(void **unused) {
    (void)unused;
    svsdp_trajectory_state_t s;
    assert_int_equal(svsdp_trajectory_init(&FIG9, &s, SVSDP_R(0.05)), SVSDP_OK);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(0.60)), SVSDP_OK);
    /* T = D/v + v/a + a/j when both limits are reached */
    const double t_book = 0.55 / 0.125 + 0.125 / 0.5 + 0.5 / 5.0;
    assert_close(svsdp_trajectory_duration_s(&s), t_book, 1e-12 + 8.0 * CHECK_EPS * t_book);
    const double dt = 1e-3;
    const run_t r = run(&FIG9, &s, dt, 100000);
    assert_close(r.v_peak, 0.125, LIMIT_TOL * 0.125);
    assert_close(r.a_peak, 0.5, LIMIT_TOL * 0.5);
    assert_close(r.j_peak, 5.0, 0.0);
    /* the first sample at t >= T is at rest (T is a multiple of dt here:
     * rounding decides between two samples) */
    assert_close(r.steps, t_book / dt, 1.0 + 1e-6);
    assert_ends_at(&r, 0.05, 0.60);
}

static void negative_move_mirrors_the_positive_one(void **unused) {
    (void)unused;
    svsdp_trajectory_state_t s;
    assert_int_equal(svsdp_trajectory_init(&FIG9, &s, SVSDP_R(0.60)), SVSDP_OK);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(0.15)), SVSDP_OK);
    const double t_book = 0.45 / 0.125 + 0.125 / 0.5 + 0.5 / 5.0;
    assert_close(svsdp_trajectory_duration_s(&s), t_book, 1e-12 + 8.0 * CHECK_EPS * t_book);
    /* first sample: accelerating downwards with jerk -j */
    svsdp_trajectory_outputs_t o;
    const svsdp_trajectory_inputs_t in = {SVSDP_R(0.01)};
    svsdp_trajectory_step(&FIG9, &s, &in, &o);
    assert_close(o.j_mps3, -5.0, 0.0);
    assert_true(o.v_mps < SVSDP_R(0.0));
    const run_t r = run(&FIG9, &s, 1e-3, 100000);
    assert_close(r.v_peak, 0.125, LIMIT_TOL * 0.125);
    assert_close(r.a_peak, 0.5, LIMIT_TOL * 0.5);
    assert_ends_at(&r, 0.60, 0.15);
}

static void slow_jerk_never_reaches_a_max(void **unused) {
    (void)unused;
    /* v j < a^2: even the long move ramps a up and straight down again */
    const svsdp_trajectory_params_t p = {SVSDP_R(0.1), SVSDP_R(1.0), SVSDP_R(2.0), SVSDP_R(-1.0),
                                         SVSDP_R(1.0)};
    svsdp_trajectory_state_t s;
    assert_int_equal(svsdp_trajectory_init(&p, &s, SVSDP_R(0.0)), SVSDP_OK);
    assert_int_equal(svsdp_trajectory_start(&p, &s, SVSDP_R(0.5)), SVSDP_OK);
    const double t_book = 0.5 / 0.1 + 2.0 * sqrt(0.1 / 2.0);
    assert_close(svsdp_trajectory_duration_s(&s), t_book, 8.0 * CHECK_EPS * t_book);
    const run_t r = run(&p, &s, 1e-3, 100000);
    assert_close(r.v_peak, 0.1, LIMIT_TOL * 0.1);
    assert_close(r.a_peak, sqrt(0.1 * 2.0), 2e-3); /* peak at a switch time, sampled */
    assert_ends_at(&r, 0.0, 0.5);
}

static void short_move_reaches_a_max_but_not_v_max(void **unused) {
    (void)unused;
    /* 2 a^3/j^2 = 0.01 m <= D = 0.03 m < v (v/a + a/j) = 0.04375 m */
    svsdp_trajectory_state_t s;
    assert_int_equal(svsdp_trajectory_init(&FIG9, &s, SVSDP_R(0.30)), SVSDP_OK);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(0.33)), SVSDP_OK);
    const double a = 0.5, j = 5.0, d = 0.03;
    const double t_book = a / j + sqrt(a * a / (j * j) + 4.0 * d / a);
    assert_close(svsdp_trajectory_duration_s(&s), t_book, 8.0 * CHECK_EPS * t_book);
    const run_t r = run(&FIG9, &s, 1e-4, 100000);
    const double vp = a * (t_book / 2.0 - a / j);
    assert_true(vp < 0.125 * 0.99);
    assert_close(r.v_peak, vp, 1e-6);
    assert_close(r.a_peak, 0.5, LIMIT_TOL * 0.5);
    assert_ends_at(&r, 0.30, 0.33);
}

static void short_move_reaches_neither_limit(void **unused) {
    (void)unused;
    /* D = 4 mm < 2 a^3/j^2 = 10 mm: four jerk segments, D = 2 j Tj^3 */
    svsdp_trajectory_state_t s;
    assert_int_equal(svsdp_trajectory_init(&FIG9, &s, SVSDP_R(0.30)), SVSDP_OK);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(0.296)), SVSDP_OK);
    const double tj = cbrt(0.004 / (2.0 * 5.0));
    assert_close(svsdp_trajectory_duration_s(&s), 4.0 * tj, 8.0 * CHECK_EPS);
    const run_t r = run(&FIG9, &s, 1e-4, 100000);
    assert_close(r.a_peak, 5.0 * tj, 5.0 * 1e-4); /* a peak sampled within one dt */
    assert_true(r.a_peak < 0.5 * 0.99);
    assert_close(r.v_peak, 5.0 * tj * tj, 1e-6);
    assert_ends_at(&r, 0.30, 0.296);
}

static void move_to_the_rest_position_takes_no_time(void **unused) {
    (void)unused;
    svsdp_trajectory_state_t s;
    svsdp_trajectory_outputs_t o;
    const svsdp_trajectory_inputs_t in = {SVSDP_R(1e-3)};
    assert_int_equal(svsdp_trajectory_init(&FIG9, &s, SVSDP_R(0.25)), SVSDP_OK);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(0.25)), SVSDP_OK);
    assert_close(svsdp_trajectory_duration_s(&s), 0.0, 0.0);
    svsdp_trajectory_step(&FIG9, &s, &in, &o);
    assert_int_equal(o.moving, 0);
    assert_close(o.x_m, 0.25, 0.0);
}

static void start_while_moving_is_refused(void **unused) {
    (void)unused;
    svsdp_trajectory_state_t s;
    svsdp_trajectory_outputs_t o;
    const svsdp_trajectory_inputs_t in = {SVSDP_R(1e-3)};
    assert_int_equal(svsdp_trajectory_init(&FIG9, &s, SVSDP_R(0.05)), SVSDP_OK);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(0.60)), SVSDP_OK);
    svsdp_trajectory_step(&FIG9, &s, &in, &o);
    assert_int_equal(o.moving, 1);
    const svsdp_real t = svsdp_trajectory_duration_s(&s);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(0.15)), SVSDP_E_REQUEST);
    assert_close(svsdp_trajectory_duration_s(&s), t, 0.0); /* plan unchanged */
    assert_int_equal(svsdp_trajectory_stop(&FIG9, &s), SVSDP_OK);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(0.15)), SVSDP_E_REQUEST);
    const run_t r = run(&FIG9, &s, 1e-3, 100000);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(0.15)), SVSDP_OK);
    (void)r;
}

static void bad_targets_and_params_are_refused(void **unused) {
    (void)unused;
    svsdp_trajectory_state_t s;
    assert_int_equal(svsdp_trajectory_init(&FIG9, &s, SVSDP_R(0.05)), SVSDP_OK);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(0.71)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(-0.01)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, (svsdp_real)NAN), SVSDP_E_PARAM);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, (svsdp_real)INFINITY), SVSDP_E_PARAM);
    assert_int_equal(s.moving, 0);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(0.7)), SVSDP_OK); /* bound ok */
    assert_int_equal(svsdp_trajectory_start(NULL, &s, SVSDP_R(0.1)), SVSDP_E_NULL);
    assert_int_equal(svsdp_trajectory_stop(&FIG9, NULL), SVSDP_E_NULL);

    svsdp_trajectory_params_t p = FIG9;
    p.j_max_mps3 = SVSDP_R(0.0);
    assert_int_equal(svsdp_trajectory_init(&p, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    p = FIG9;
    p.a_max_mps2 = (svsdp_real)NAN;
    assert_int_equal(svsdp_trajectory_init(&p, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    p = FIG9;
    p.v_max_mps = SVSDP_R(-1.0);
    assert_int_equal(svsdp_trajectory_init(&p, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    p = FIG9;
    p.x_min_m = SVSDP_R(1.0);
    assert_int_equal(svsdp_trajectory_init(&p, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_trajectory_init(&FIG9, &s, (svsdp_real)INFINITY), SVSDP_E_PARAM);
    assert_int_equal(svsdp_trajectory_init(NULL, &s, SVSDP_R(0.0)), SVSDP_E_NULL);
}

/* Stop after t_stop_s of the fig. 9 first move; returns the run of the stop. */
static run_t stop_after(double t_stop_s, svsdp_trajectory_outputs_t *at_stop) {
    svsdp_trajectory_state_t s;
    const double dt = 1e-3;
    const svsdp_trajectory_inputs_t in = {(svsdp_real)dt};
    assert_int_equal(svsdp_trajectory_init(&FIG9, &s, SVSDP_R(0.05)), SVSDP_OK);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(0.60)), SVSDP_OK);
    for (int k = 0; k < (int)lround(t_stop_s / dt); ++k) {
        svsdp_trajectory_step(&FIG9, &s, &in, at_stop);
    }
    assert_int_equal(svsdp_trajectory_stop(&FIG9, &s), SVSDP_OK);
    /* the stop starts from where the move was: no jump */
    svsdp_trajectory_outputs_t held;
    const svsdp_trajectory_inputs_t none = {SVSDP_R(0.0)};
    svsdp_trajectory_step(&FIG9, &s, &none, &held);
    assert_close(held.x_m, at_stop->x_m, 4.0 * CHECK_EPS);
    assert_close(held.v_mps, at_stop->v_mps, 8.0 * CHECK_EPS);
    assert_close(held.a_mps2, at_stop->a_mps2, 8.0 * CHECK_EPS);
    const run_t r = run(&FIG9, &s, dt, 100000);
    assert_close(r.last.x_m, s.x_end_m, 0.0);
    return r;
}

static void stop_from_cruise_is_the_textbook_brake(void **unused) {
    (void)unused;
    svsdp_trajectory_outputs_t at;
    const run_t r = stop_after(2.0, &at);
    assert_close(at.v_mps, 0.125, LIMIT_TOL);
    /* braking from v: time v/a + a/j, distance v (v/a + a/j) / 2 */
    const double tb = 0.125 / 0.5 + 0.5 / 5.0;
    assert_close(r.steps, tb / 1e-3, 1.0 + 1e-6);
    assert_close(r.last.x_m - at.x_m, 0.125 * tb / 2.0, 1e-5);
    assert_close(r.a_peak, 0.5, LIMIT_TOL * 0.5);
    assert_true(r.x_hi <= 0.60 - 0.01);
}

static void stop_while_accelerating_respects_the_limits(void **unused) {
    (void)unused;
    /* in the jerk-up, the constant-acceleration and the jerk-down segments,
     * in the braking of the move and in its very last segment */
    const double times[] = {0.05, 0.2, 0.33, 4.5, 4.74};
    for (size_t k = 0; k < sizeof times / sizeof times[0]; ++k) {
        svsdp_trajectory_outputs_t at;
        const run_t r = stop_after(times[k], &at);
        assert_true(r.x_lo >= (double)at.x_m - 4.0 * CHECK_EPS); /* forwards only */
        assert_true(r.x_hi <= 0.60 + 4.0 * CHECK_EPS);
    }
}

static void invalid_dt_holds_the_output(void **unused) {
    (void)unused;
    svsdp_trajectory_state_t s;
    svsdp_trajectory_outputs_t o, h;
    const svsdp_trajectory_inputs_t in = {SVSDP_R(0.1)};
    const svsdp_real bad[] = {(svsdp_real)NAN, (svsdp_real)INFINITY, SVSDP_R(0.0), SVSDP_R(-1e-3)};
    assert_int_equal(svsdp_trajectory_init(&FIG9, &s, SVSDP_R(0.05)), SVSDP_OK);
    assert_int_equal(svsdp_trajectory_start(&FIG9, &s, SVSDP_R(0.60)), SVSDP_OK);
    for (int k = 0; k < 10; ++k) {
        svsdp_trajectory_step(&FIG9, &s, &in, &o);
    }
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
        const svsdp_trajectory_inputs_t b = {bad[k]};
        svsdp_trajectory_step(&FIG9, &s, &b, &h);
        assert_int_equal(h.flags, SVSDP_FLAG_INPUT_INVALID);
        assert_close(h.x_m, o.x_m, 0.0);
        assert_close(h.v_mps, o.v_mps, 0.0);
        assert_close(h.a_mps2, o.a_mps2, 0.0);
        assert_int_equal(h.moving, 1);
        assert_true(svsdp_finite(h.x_m) && svsdp_finite(h.v_mps) && svsdp_finite(h.a_mps2));
    }
    svsdp_trajectory_step(&FIG9, &s, &in, &h); /* time resumes where it stopped */
    assert_int_equal(h.flags, 0u);
    assert_close(s.t_s, 1.1, 16.0 * CHECK_EPS);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(long_move_is_the_full_seven_segments),
        cmocka_unit_test(negative_move_mirrors_the_positive_one),
        cmocka_unit_test(slow_jerk_never_reaches_a_max),
        cmocka_unit_test(short_move_reaches_a_max_but_not_v_max),
        cmocka_unit_test(short_move_reaches_neither_limit),
        cmocka_unit_test(move_to_the_rest_position_takes_no_time),
        cmocka_unit_test(start_while_moving_is_refused),
        cmocka_unit_test(bad_targets_and_params_are_refused),
        cmocka_unit_test(stop_from_cruise_is_the_textbook_brake),
        cmocka_unit_test(stop_while_accelerating_respects_the_limits),
        cmocka_unit_test(invalid_dt_holds_the_output),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
