/* First- and second-order low-pass filters. */
#include <float.h>

#include "check.h"
#include "svsdp/filter.h"

#ifdef SVSDP_REAL_FLOAT
#define TOL 2e-5
#define BIG FLT_MAX
#else
#define TOL 1e-12
#define BIG DBL_MAX
#endif

#define PI 3.14159265358979323846

/* ---- First order ------------------------------------------------------ */

static void lowpass1_init_validates(void **unused) {
    (void)unused;
    svsdp_lowpass1_state_t s;
    const svsdp_lowpass1_params_t ok = {SVSDP_R(0.1)};
    const svsdp_lowpass1_params_t zero = {SVSDP_R(0.0)};
    const svsdp_lowpass1_params_t inf = {(svsdp_real)INFINITY};
    assert_int_equal(svsdp_lowpass1_init(NULL, &s, SVSDP_R(0.0)), SVSDP_E_NULL);
    assert_int_equal(svsdp_lowpass1_init(&ok, NULL, SVSDP_R(0.0)), SVSDP_E_NULL);
    assert_int_equal(svsdp_lowpass1_init(&zero, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_lowpass1_init(&inf, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_lowpass1_init(&ok, &s, (svsdp_real)NAN), SVSDP_E_PARAM);
    assert_int_equal(svsdp_lowpass1_init(&ok, &s, SVSDP_R(2.0)), SVSDP_OK);
    assert_close(s.y, 2.0, 0.0);
}

/* ZOH is exact for a held input: y(t) = 1 - exp(-t / tau) at every call,
 * also when dt changes (the cached coefficient follows it). */
static void lowpass1_step_response_is_exact_for_any_dt(void **unused) {
    (void)unused;
    const svsdp_lowpass1_params_t p = {SVSDP_R(0.1)};
    svsdp_lowpass1_state_t s;
    svsdp_lowpass1_outputs_t o;
    assert_int_equal(svsdp_lowpass1_init(&p, &s, SVSDP_R(0.0)), SVSDP_OK);
    const svsdp_real dts[3] = {SVSDP_R(0.001), SVSDP_R(0.004), SVSDP_R(0.0025)};
    double t = 0.0;
    for (int k = 0; k < 300; ++k) {
        const svsdp_lowpass1_inputs_t in = {SVSDP_R(1.0), dts[k / 100]};
        svsdp_lowpass1_step(&p, &s, &in, &o);
        t += (double)in.dt_s;
        assert_close(o.y, 1.0 - exp(-t / 0.1), TOL);
        assert_int_equal(o.flags, 0u);
        assert_close(s.dt_s, in.dt_s, 0.0);
    }
}

static void lowpass1_holds_on_bad_input(void **unused) {
    (void)unused;
    const svsdp_lowpass1_params_t p = {SVSDP_R(0.1)};
    svsdp_lowpass1_state_t s;
    svsdp_lowpass1_outputs_t o;
    assert_int_equal(svsdp_lowpass1_init(&p, &s, SVSDP_R(1.5)), SVSDP_OK);
    const svsdp_lowpass1_inputs_t bad[4] = {{(svsdp_real)NAN, SVSDP_R(0.01)},
                                            {(svsdp_real)INFINITY, SVSDP_R(0.01)},
                                            {SVSDP_R(1.0), SVSDP_R(0.0)},
                                            {SVSDP_R(1.0), (svsdp_real)NAN}};
    for (int k = 0; k < 4; ++k) {
        svsdp_lowpass1_step(&p, &s, &bad[k], &o);
        assert_close(o.y, 1.5, 0.0);
        assert_int_equal(o.flags, SVSDP_FLAG_INPUT_INVALID);
    }
    const svsdp_lowpass1_inputs_t good = {SVSDP_R(1.5), SVSDP_R(0.01)};
    svsdp_lowpass1_step(&p, &s, &good, &o);
    assert_close(o.y, 1.5, 0.0);
    assert_int_equal(o.flags, 0u);
}

/* ---- Second order ----------------------------------------------------- */

static const svsdp_lowpass2_params_t P2 = {SVSDP_R(2.0 * PI * 20.0), SVSDP_R(0.7)};

static void lowpass2_init_validates(void **unused) {
    (void)unused;
    svsdp_lowpass2_state_t s;
    const svsdp_lowpass2_params_t zero_wn = {SVSDP_R(0.0), SVSDP_R(0.7)};
    const svsdp_lowpass2_params_t zero_zeta = {SVSDP_R(100.0), SVSDP_R(0.0)};
    const svsdp_lowpass2_params_t nan_zeta = {SVSDP_R(100.0), (svsdp_real)NAN};
    assert_int_equal(svsdp_lowpass2_init(NULL, &s, SVSDP_R(0.0)), SVSDP_E_NULL);
    assert_int_equal(svsdp_lowpass2_init(&P2, NULL, SVSDP_R(0.0)), SVSDP_E_NULL);
    assert_int_equal(svsdp_lowpass2_init(&zero_wn, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_lowpass2_init(&zero_zeta, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_lowpass2_init(&nan_zeta, &s, SVSDP_R(0.0)), SVSDP_E_PARAM);
    assert_int_equal(svsdp_lowpass2_init(&P2, &s, (svsdp_real)INFINITY), SVSDP_E_PARAM);
}

/* Starts in steady state and stays there exactly, also across dt changes. */
static void lowpass2_steady_state_is_exact(void **unused) {
    (void)unused;
    svsdp_lowpass2_state_t s;
    svsdp_lowpass2_outputs_t o;
    assert_int_equal(svsdp_lowpass2_init(&P2, &s, SVSDP_R(3.7)), SVSDP_OK);
    for (int k = 0; k < 300; ++k) {
        const svsdp_lowpass2_inputs_t in = {SVSDP_R(3.7), k < 150 ? SVSDP_R(0.001) : SVSDP_R(0.003)};
        svsdp_lowpass2_step(&P2, &s, &in, &o);
        assert_close(o.y, SVSDP_R(3.7), 0.0);
        assert_int_equal(o.flags, 0u);
    }
}

static void lowpass2_dc_gain_is_one(void **unused) {
    (void)unused;
    svsdp_lowpass2_state_t s;
    svsdp_lowpass2_outputs_t o;
    assert_int_equal(svsdp_lowpass2_init(&P2, &s, SVSDP_R(0.0)), SVSDP_OK);
    const svsdp_lowpass2_inputs_t in = {SVSDP_R(-2.5), SVSDP_R(0.001)};
    for (int k = 0; k < 2000; ++k) { /* 2 s = 176 time constants 1/(zeta wn) */
        svsdp_lowpass2_step(&P2, &s, &in, &o);
    }
    assert_close(o.y, -2.5, 10.0 * TOL);
}

static void lowpass2_holds_on_bad_input(void **unused) {
    (void)unused;
    svsdp_lowpass2_state_t s;
    svsdp_lowpass2_outputs_t o;
    assert_int_equal(svsdp_lowpass2_init(&P2, &s, SVSDP_R(0.0)), SVSDP_OK);
    const svsdp_lowpass2_inputs_t step = {SVSDP_R(1.0), SVSDP_R(0.001)};
    for (int k = 0; k < 10; ++k) {
        svsdp_lowpass2_step(&P2, &s, &step, &o);
    }
    const svsdp_lowpass2_state_t before = s;
    /* wn dt / 2 = 0.95 pi / 2 is the first rejected period */
    const svsdp_real nyquist_dt = SVSDP_R(0.95 * PI) / P2.wn_radps;
    const svsdp_real above = SVSDP_R(1.001) * nyquist_dt;
    const svsdp_lowpass2_inputs_t bad[6] = {
        {(svsdp_real)NAN, SVSDP_R(0.001)}, {-(svsdp_real)INFINITY, SVSDP_R(0.001)},
        {SVSDP_R(1.0), SVSDP_R(0.0)},      {SVSDP_R(1.0), SVSDP_R(-0.001)},
        {SVSDP_R(1.0), above},             {BIG, SVSDP_R(0.001)}};
    for (int k = 0; k < 6; ++k) {
        svsdp_lowpass2_step(&P2, &s, &bad[k], &o);
        assert_close(o.y, before.y, 0.0);
        assert_int_equal(o.flags, SVSDP_FLAG_INPUT_INVALID);
        assert_memory_equal(&s, &before, sizeof s);
    }
    const svsdp_lowpass2_inputs_t just_below = {SVSDP_R(1.0), SVSDP_R(0.999) * nyquist_dt};
    svsdp_lowpass2_step(&P2, &s, &just_below, &o);
    assert_int_equal(o.flags, 0u);
}

/* Gain and phase at wn equal the continuous ones, 1 / (2 zeta) and -90 deg,
 * from the DTFT of the impulse response; also at a coarse period. */
static void lowpass2_prewarp_matches_at_wn(void **unused) {
    (void)unused;
    const double dts[2] = {1e-3, 1e-2};
    for (int i = 0; i < 2; ++i) {
        svsdp_lowpass2_state_t s;
        svsdp_lowpass2_outputs_t o;
        assert_int_equal(svsdp_lowpass2_init(&P2, &s, SVSDP_R(0.0)), SVSDP_OK);
        const double w = (double)P2.wn_radps * (double)(svsdp_real)dts[i];
        double re = 0.0;
        double im = 0.0;
        for (int k = 0; k < 3000; ++k) {
            const svsdp_lowpass2_inputs_t in = {k == 0 ? SVSDP_R(1.0) : SVSDP_R(0.0), (svsdp_real)dts[i]};
            svsdp_lowpass2_step(&P2, &s, &in, &o);
            re += (double)o.y * cos(w * k);
            im -= (double)o.y * sin(w * k);
        }
        assert_close(sqrt(re * re + im * im), 1.0 / (2.0 * (double)P2.zeta), 10.0 * TOL);
        assert_close(re, 0.0, 10.0 * TOL);
        assert_true(im < 0.0);
    }
}

static double continuous_step(double wn, double zeta, double t) {
    const double wd = wn * sqrt(1.0 - zeta * zeta);
    return 1.0 - exp(-zeta * wn * t) * (cos(wd * t) + zeta / sqrt(1.0 - zeta * zeta) * sin(wd * t));
}

/* Period changes mid-response: the cache follows dt, and the output keeps
 * tracking the continuous step response as closely as at a fixed period
 * (no jump when the coefficients change). The trapezoidal rule sees the
 * step as a ramp over the first period: compare with the continuous
 * response delayed by half of that period. */
static void lowpass2_dt_change_continues_smoothly(void **unused) {
    (void)unused;
    const double wn = (double)P2.wn_radps;
    const double zeta = (double)P2.zeta;
    const svsdp_real dts[3] = {SVSDP_R(0.001), SVSDP_R(0.0005), SVSDP_R(0.002)};
    double worst_fixed = 0.0;
    for (int i = 0; i < 3; ++i) { /* discretization error at each fixed period */
        svsdp_lowpass2_state_t s;
        svsdp_lowpass2_outputs_t o;
        assert_int_equal(svsdp_lowpass2_init(&P2, &s, SVSDP_R(0.0)), SVSDP_OK);
        const svsdp_lowpass2_inputs_t in = {SVSDP_R(1.0), dts[i]};
        double t = 0.0;
        for (int k = 0; k < 100; ++k) {
            svsdp_lowpass2_step(&P2, &s, &in, &o);
            t += (double)in.dt_s;
            const double ref = continuous_step(wn, zeta, t - 0.5 * (double)in.dt_s);
            worst_fixed = fmax(worst_fixed, fabs((double)o.y - ref));
        }
    }
    svsdp_lowpass2_state_t s;
    svsdp_lowpass2_outputs_t o;
    assert_int_equal(svsdp_lowpass2_init(&P2, &s, SVSDP_R(0.0)), SVSDP_OK);
    double t = 0.0;
    double worst = 0.0;
    svsdp_real coeff = SVSDP_R(0.0);
    for (int k = 0; k < 90; ++k) {
        const svsdp_lowpass2_inputs_t in = {SVSDP_R(1.0), dts[k / 30]};
        svsdp_lowpass2_step(&P2, &s, &in, &o);
        assert_int_equal(o.flags, 0u);
        assert_close(s.dt_s, in.dt_s, 0.0);
        if (k % 30 != 0) { /* same dt: coefficients are reused */
            assert_close(s.c_yu, coeff, 0.0);
        }
        coeff = s.c_yu;
        t += (double)in.dt_s;
        const double ref = continuous_step(wn, zeta, t - 0.5 * (double)dts[0]);
        worst = fmax(worst, fabs((double)o.y - ref));
    }
    assert_true(worst_fixed < 0.01);
    assert_true(worst <= worst_fixed);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(lowpass1_init_validates),
        cmocka_unit_test(lowpass1_step_response_is_exact_for_any_dt),
        cmocka_unit_test(lowpass1_holds_on_bad_input),
        cmocka_unit_test(lowpass2_init_validates),
        cmocka_unit_test(lowpass2_steady_state_is_exact),
        cmocka_unit_test(lowpass2_dc_gain_is_one),
        cmocka_unit_test(lowpass2_holds_on_bad_input),
        cmocka_unit_test(lowpass2_prewarp_matches_at_wn),
        cmocka_unit_test(lowpass2_dt_change_continues_smoothly),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
