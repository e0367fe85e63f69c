/* Pressure level control (svsdp/level.h): the reference, the filter + gain
 * scheduled PI chain for a constant error computed by hand, anti-windup at
 * the feasibility bound, refusals and invalid input.
 *
 * The geometry is synthetic (alpha = 0.5, H = 1, VA = 1e-3 m^3, beta = 1e9
 * Pa) so that every expected value is a short hand computation from the
 * equations of level.h and docs/control.md, written next to each check. */
#include <float.h>
#include <string.h>

#include "check.h"
#include "svsdp/level.h"

#define PI_D 3.14159265358979323846
#define PSET_D 30.0e5    /* Pa */
#define BETA_D 1.0e9     /* Pa */
#define WC_D 10.0        /* level crossover, rad/s */
#define TI_D 0.5         /* PI integral time, s */
#define DT_D 1.0e-3      /* s */
#define ALPHA_D 0.5
#define H_D 1.0
#define VA_D 1.0e-3      /* m^3 */
/* C_H = VA (alpha + H)/beta = 1.5e-12 m^3/Pa; gain wc C_H = 1.5e-11 m^3/(s Pa) */
#define GAIN_D (WC_D * VA_D * (ALPHA_D + H_D) / BETA_D)
#define QMAX_D 1.0e-2    /* static PI limits, m^3/s */

#ifdef SVSDP_REAL_FLOAT
#define REAL_MAX FLT_MAX
#else
#define REAL_MAX DBL_MAX
#endif

/* Relative tolerance of a short chain of operations in the build's real type. */
#define RTOL (400.0 * CHECK_EPS)

/* The filter: wn dt = pi/2, so the prewarped bilinear transform has
 * K = tan(wn dt / 2) = 1 and (zeta = 0.5) H(z) = (z+1)^2 / ((z-1)^2 +
 * (z-1)(z+1) + (z+1)^2) = (z^2 + 2z + 1)/(3 z^2 + 1), i.e.
 *   3 y_k = u_k + 2 u_{k-1} + u_{k-2} - y_{k-2}.
 * From rest, for a step u = e: y1 = e/3, y2 = e, y3 = 11e/9, y4 = e,
 * y5 = 25e/27; odd samples approach e as -(2/3)(-1/3)^m, even ones are e,
 * so sum_{j>=1} (y_j - e) = (-2/3)/(1 + 1/3) = -e/2. */
static svsdp_level_params_t params(void) {
    svsdp_level_params_t p;
    p.pset_Pa = (svsdp_real)PSET_D;
    p.bulk_modulus_Pa = (svsdp_real)BETA_D;
    p.crossover_radps = (svsdp_real)WC_D;
    p.pi.kp = SVSDP_R(1.0);
    p.pi.ti_s = (svsdp_real)TI_D;
    p.pi.out_min = (svsdp_real)-QMAX_D;
    p.pi.out_max = (svsdp_real)QMAX_D;
    p.filter.wn_radps = (svsdp_real)(PI_D / 2.0 / DT_D);
    p.filter.zeta = SVSDP_R(0.5);
    return p;
}

static svsdp_w2_t geometry(double pL_Pa, double pH_Pa) {
    svsdp_w2_t g;
    g.x_m = SVSDP_R(0.3);
    g.volume_a_m3 = (svsdp_real)VA_D;
    g.volume_b_m3 = SVSDP_R(0.5e-3);
    g.alpha = (svsdp_real)ALPHA_D;
    g.h = (svsdp_real)H_D;
    g.pL_Pa = (svsdp_real)pL_Pa;
    g.pH_Pa = (svsdp_real)pH_Pa;
    return g;
}

static svsdp_level_inputs_t wide(void) {
    svsdp_level_inputs_t in = {(svsdp_real)-QMAX_D, (svsdp_real)QMAX_D, (svsdp_real)DT_D, SVSDP_R(0.0)};
    return in;
}

/* Chamber pressures from pL and pH (inverse of W2, level.h):
 * pA = (H pL + alpha pH)/(alpha + H), pB = (pH - pL)/(alpha + H). */
static double p_a(double pL, double pH) { return (H_D * pL + ALPHA_D * pH) / (ALPHA_D + H_D); }
static double p_b(double pL, double pH) { return (pH - pL) / (ALPHA_D + H_D); }

/* ---- init -------------------------------------------------------------- */

static void init_refuses_each_invalid_parameter(void **unused) {
    (void)unused;
    svsdp_level_state_t s;
    const svsdp_level_params_t good = params();
    assert_int_equal(svsdp_level_init(&good, &s), SVSDP_OK);
    assert_int_equal(svsdp_level_init(NULL, &s), SVSDP_E_NULL);
    assert_int_equal(svsdp_level_init(&good, NULL), SVSDP_E_NULL);
    const svsdp_real bad_positive[] = {SVSDP_R(0.0), SVSDP_R(-1.0), (svsdp_real)NAN, (svsdp_real)INFINITY,
                                       (svsdp_real)-INFINITY};
    for (size_t i = 0; i < sizeof bad_positive / sizeof bad_positive[0]; ++i) {
        svsdp_level_params_t p = good;
        p.pset_Pa = bad_positive[i];
        assert_int_equal(svsdp_level_init(&p, &s), SVSDP_E_PARAM);
        p = good;
        p.bulk_modulus_Pa = bad_positive[i];
        assert_int_equal(svsdp_level_init(&p, &s), SVSDP_E_PARAM);
        p = good;
        p.crossover_radps = bad_positive[i];
        assert_int_equal(svsdp_level_init(&p, &s), SVSDP_E_PARAM);
        p = good;
        p.pi.ti_s = bad_positive[i];
        assert_int_equal(svsdp_level_init(&p, &s), SVSDP_E_PARAM);
        p = good;
        p.filter.wn_radps = bad_positive[i];
        assert_int_equal(svsdp_level_init(&p, &s), SVSDP_E_PARAM);
        p = good;
        p.filter.zeta = bad_positive[i];
        assert_int_equal(svsdp_level_init(&p, &s), SVSDP_E_PARAM);
    }
    /* boundaries: the smallest positive values are accepted */
    svsdp_level_params_t p = good;
    p.pset_Pa = SVSDP_R(1.0e-6);
    p.bulk_modulus_Pa = SVSDP_R(1.0e-6);
    p.crossover_radps = SVSDP_R(1.0e-6);
    assert_int_equal(svsdp_level_init(&p, &s), SVSDP_OK);
    /* the PI's own checks: kp < 0 refused (kp = 0 allowed), out_min >= out_max refused */
    p = good;
    p.pi.kp = SVSDP_R(-1.0e-9);
    assert_int_equal(svsdp_level_init(&p, &s), SVSDP_E_PARAM);
    p.pi.kp = SVSDP_R(0.0);
    assert_int_equal(svsdp_level_init(&p, &s), SVSDP_OK);
    p = good;
    p.pi.out_min = p.pi.out_max;
    assert_int_equal(svsdp_level_init(&p, &s), SVSDP_E_PARAM);
    p.pi.out_min = (svsdp_real)NAN;
    assert_int_equal(svsdp_level_init(&p, &s), SVSDP_E_PARAM);
}

/* ---- reference --------------------------------------------------------- */

static void reference_matches_hand_values(void **unused) {
    (void)unused;
    const svsdp_level_params_t p = params();
    /* (alpha + H) pset = 45 bar.
     * pL = 0:  keep B: 0 + 45 = 45 bar; keep A: (45 - 0)/0.5 = 90 bar -> 90 bar
     *          (pA = 0.5*90/1.5 = 30 bar = pset, pB = 90/1.5 = 60 bar).
     * pL = 60 bar: keep B: 105 bar; keep A: (45 - 60)/0.5 = -30 bar -> 105 bar
     *          (pB = 45/1.5 = 30 bar = pset, pA = (60 + 52.5)/1.5 = 75 bar).
     * The two meet at pL = (1 - alpha) pset = 15 bar: 60 bar.
     * pL = -20 bar: keep A: (45 + 20)/0.5 = 130 bar. */
    static const struct {
        double pL, ref;
    } cases[] = {{0.0, 90.0e5}, {60.0e5, 105.0e5}, {15.0e5, 60.0e5}, {-20.0e5, 130.0e5}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        const svsdp_w2_t g = geometry(cases[i].pL, 0.0);
        const svsdp_real ref = svsdp_level_reference(&p, &g, SVSDP_R(0.0));
        assert_close(ref, cases[i].ref, RTOL * 130.0e5);
    }
}

static void reference_keeps_the_lower_chamber_at_pset(void **unused) {
    (void)unused;
    const svsdp_level_params_t p = params();
    /* the defining property: min(pA, pB) = pset at pH_ref, for every pL */
    for (double pL = -100.0e5; pL <= 200.0e5; pL += 7.5e5) {
        const svsdp_w2_t g = geometry(pL, 0.0);
        const double ref = (double)svsdp_level_reference(&p, &g, SVSDP_R(0.0));
        const double lower = fmin(p_a(pL, ref), p_b(pL, ref));
        assert_close(lower, PSET_D, RTOL * 300.0e5);
    }
}

static void reference_covers_the_load_pressure_spread(void **unused) {
    (void)unused;
    const svsdp_level_params_t p = params();
    /* spread 5 bar at pL = 0: keep B at pL + 5 bar: 50 bar; keep A at pL - 5
     * bar: (45 + 5)/0.5 = 100 bar -> 100 bar. */
    const svsdp_w2_t g0 = geometry(0.0, 0.0);
    assert_close(svsdp_level_reference(&p, &g0, SVSDP_R(5.0e5)), 100.0e5, RTOL * 100.0e5);
    /* and in general both ends of [pL - s, pL + s] keep both chambers >= pset,
     * with one of them exactly at pset */
    const double spread = 8.0e5;
    for (double pL = -50.0e5; pL <= 150.0e5; pL += 12.5e5) {
        const svsdp_w2_t g = geometry(pL, 0.0);
        const double ref = (double)svsdp_level_reference(&p, &g, (svsdp_real)spread);
        const double lo_end = fmin(p_a(pL - spread, ref), p_b(pL - spread, ref));
        const double hi_end = fmin(p_a(pL + spread, ref), p_b(pL + spread, ref));
        assert_true(lo_end >= PSET_D - RTOL * 300.0e5);
        assert_true(hi_end >= PSET_D - RTOL * 300.0e5);
        assert_close(fmin(lo_end, hi_end), PSET_D, RTOL * 300.0e5);
    }
}

/* ---- the control chain -------------------------------------------------- */

/* qh_k = kp wc C_H (y_k + dt/ti sum_{j<k} y_j) (level.h and pi.h: the PI's
 * output at step k uses the integral of the steps before it), with y the
 * filter's step response above and e = pH_ref - pH = 90 - 80 = 10 bar. */
static void constant_error_follows_the_hand_recursion(void **unused) {
    (void)unused;
    const svsdp_level_params_t p = params();
    svsdp_level_state_t s;
    assert_int_equal(svsdp_level_init(&p, &s), SVSDP_OK);
    const double e = 10.0e5;
    const svsdp_w2_t g = geometry(0.0, 80.0e5);
    const svsdp_level_inputs_t in = wide();
    svsdp_level_outputs_t o;
    const double y_hand[] = {e / 3.0, e, 11.0 * e / 9.0, e, 25.0 * e / 27.0};
    double y1 = 0.0, y2 = 0.0, u1 = 0.0, u2 = 0.0; /* y_{k-1}, y_{k-2}, u_{k-1}, u_{k-2} */
    double sum = 0.0;
    for (int k = 1; k <= 200; ++k) {
        const double y = (e + 2.0 * u1 + u2 - y2) / 3.0;
        if (k <= 5) {
            assert_close(y, y_hand[k - 1], 1e-9 * e); /* the recursion is the one derived above */
        }
        const double qh = GAIN_D * (y + DT_D / TI_D * sum);
        svsdp_level_step(&p, &s, &g, &in, &o);
        assert_int_equal(o.flags, 0u);
        assert_close(o.pH_ref_Pa, 90.0e5, RTOL * 90.0e5);
        assert_close(o.error_Pa, e, RTOL * 90.0e5);
        assert_close(o.qh_m3ps, qh, RTOL * GAIN_D * e);
        sum += y;
        y2 = y1, y1 = y, u2 = u1, u1 = e;
    }
    /* steady state: sum_{j<k} y_j = (k - 1) e - e/2, so
     * qh_k = wc C_H e (1 + dt/ti (k - 1.5)): at k = 200 1.5e-5 * 1.397 m^3/s */
    assert_close(o.qh_m3ps, GAIN_D * e * (1.0 + DT_D / TI_D * (200.0 - 1.5)), RTOL * GAIN_D * e);
    /* and every further step adds wc C_H e dt/ti = 3e-8 m^3/s */
    const double before = (double)o.qh_m3ps;
    svsdp_level_step(&p, &s, &g, &in, &o);
    assert_close((double)o.qh_m3ps - before, GAIN_D * e * DT_D / TI_D, RTOL * GAIN_D * e);
}

static void gain_is_scheduled_with_the_level_capacitance(void **unused) {
    (void)unused;
    /* The first step gives qh_1 = wc C_H e/3: proportional to C_H = VA (alpha + H)/beta,
     * so the loop pH/QH = 1/(C_H s) crosses over at wc at every position. */
    const svsdp_level_params_t p = params();
    const double va[] = {0.5e-3, 1.0e-3, 2.0e-3};
    const double h[] = {0.3, 1.0, 8.0};
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            svsdp_level_state_t s;
            assert_int_equal(svsdp_level_init(&p, &s), SVSDP_OK);
            svsdp_w2_t g = geometry(0.0, 0.0);
            g.volume_a_m3 = (svsdp_real)va[i];
            g.h = (svsdp_real)h[j];
            const double ah = ALPHA_D + h[j];
            const double e = ah * PSET_D / ALPHA_D; /* pL = 0, pH = 0: keep A */
            const svsdp_level_inputs_t in = wide();
            svsdp_level_outputs_t o;
            svsdp_level_step(&p, &s, &g, &in, &o);
            const double c_h = va[i] * ah / BETA_D;
            assert_int_equal(o.flags, 0u);
            assert_close(o.qh_m3ps, WC_D * c_h * e / 3.0, RTOL * WC_D * c_h * e);
        }
    }
}

/* ---- limits and anti-windup --------------------------------------------- */

static void saturation_is_flagged_and_does_not_wind_up(void **unused) {
    (void)unused;
    const svsdp_level_params_t p = params();
    svsdp_level_state_t s;
    assert_int_equal(svsdp_level_init(&p, &s), SVSDP_OK);
    svsdp_level_inputs_t in = wide();
    in.qh_max_m3ps = SVSDP_R(2.0e-6); /* below qh_1 = 5e-6: clamped from the first step */
    svsdp_w2_t g = geometry(0.0, 80.0e5); /* e = +10 bar */
    svsdp_level_outputs_t o;
    for (int k = 0; k < 1000; ++k) { /* 1 s at the bound */
        svsdp_level_step(&p, &s, &g, &in, &o);
        assert_close(o.qh_m3ps, SVSDP_R(2.0e-6), 0.0);
        assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
    }
    /* Error reversed to -10 bar. The filter (y = e -> e - 2e/3 = e/3 -> -e)
     * keeps the output at the bound for one step, then qh = -wc C_H e + I
     * with I = 0: the clamped PI never integrated (p alone was beyond the
     * bound). An integrator without anti-windup would hold I = 1000 steps *
     * 3e-8 = 3e-5 m^3/s and keep qh at +1.5e-5. */
    g = geometry(0.0, 100.0e5);
    svsdp_level_step(&p, &s, &g, &in, &o);
    assert_close(o.qh_m3ps, SVSDP_R(2.0e-6), 0.0);
    assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
    svsdp_level_step(&p, &s, &g, &in, &o);
    assert_close(o.qh_m3ps, -GAIN_D * 10.0e5, RTOL * GAIN_D * 10.0e5);
    assert_int_equal(o.flags, 0u);

    /* the same at the lower bound */
    in = wide();
    in.qh_min_m3ps = SVSDP_R(-2.0e-6);
    for (int k = 0; k < 1000; ++k) {
        svsdp_level_step(&p, &s, &g, &in, &o);
        assert_true(o.qh_m3ps >= SVSDP_R(-2.0e-6));
    }
    assert_close(o.qh_m3ps, SVSDP_R(-2.0e-6), 0.0);
    assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
    g = geometry(0.0, 80.0e5);
    svsdp_level_step(&p, &s, &g, &in, &o);
    svsdp_level_step(&p, &s, &g, &in, &o);
    assert_true(o.qh_m3ps > SVSDP_R(0.0));
    assert_int_equal(o.flags, 0u);
}

static void a_bound_that_shrinks_below_the_output_clamps_and_flags(void **unused) {
    (void)unused;
    const svsdp_level_params_t p = params();
    svsdp_level_state_t s;
    assert_int_equal(svsdp_level_init(&p, &s), SVSDP_OK);
    const svsdp_w2_t g = geometry(0.0, 80.0e5);
    svsdp_level_inputs_t in = wide();
    svsdp_level_outputs_t o;
    for (int k = 0; k < 100; ++k) {
        svsdp_level_step(&p, &s, &g, &in, &o);
    }
    assert_true(o.qh_m3ps > SVSDP_R(1.5e-5)); /* integrating: 1.5e-5 (1 + 0.002 * 98.5) */
    in.qh_max_m3ps = SVSDP_R(0.0); /* standstill: eq. 21 allows no level flow */
    svsdp_level_step(&p, &s, &g, &in, &o);
    assert_close(o.qh_m3ps, 0.0, 0.0);
    assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
    /* the integral was pulled down to the bound (pi.h): when the bound opens
     * again the output restarts from p alone, with no stored surplus */
    in.qh_max_m3ps = (svsdp_real)QMAX_D;
    svsdp_level_step(&p, &s, &g, &in, &o);
    assert_close(o.qh_m3ps, GAIN_D * 10.0e5, RTOL * GAIN_D * 10.0e5);
    assert_int_equal(o.flags, 0u);
}

/* ---- invalid input ------------------------------------------------------- */

static void invalid_input_holds_and_flags(void **unused) {
    (void)unused;
    const svsdp_level_params_t p = params();
    svsdp_level_state_t s;
    assert_int_equal(svsdp_level_init(&p, &s), SVSDP_OK);
    const svsdp_w2_t good_g = geometry(0.0, 80.0e5);
    const svsdp_level_inputs_t good = wide();
    svsdp_level_outputs_t o;
    for (int k = 0; k < 10; ++k) {
        svsdp_level_step(&p, &s, &good_g, &good, &o);
    }
    const svsdp_real last = o.qh_m3ps;
    assert_true(last > SVSDP_R(0.0));
    svsdp_level_state_t twin;
    memcpy(&twin, &s, sizeof s);
    const svsdp_real bad[] = {(svsdp_real)NAN, (svsdp_real)INFINITY, (svsdp_real)-INFINITY};
    for (int field = 0; field < 11 + 3; ++field) {
        for (size_t b = 0; b < sizeof bad / sizeof bad[0]; ++b) {
            svsdp_w2_t g = good_g;
            svsdp_level_inputs_t in = good;
            svsdp_real *g_fields[] = {&g.x_m, &g.volume_a_m3, &g.volume_b_m3, &g.alpha, &g.h, &g.pL_Pa, &g.pH_Pa};
            svsdp_real *in_fields[] = {&in.qh_min_m3ps, &in.qh_max_m3ps, &in.dt_s, &in.pL_spread_Pa};
            int bound_bad = 0;
            if (field < 7) {
                *g_fields[field] = bad[b];
            } else if (field < 11) {
                *in_fields[field - 7] = bad[b];
                bound_bad = field < 9;
            } else if (field == 11) {
                in.dt_s = SVSDP_R(0.0);
            } else if (field == 12) {
                in.dt_s = SVSDP_R(-1.0e-3);
            } else {
                in.pL_spread_Pa = SVSDP_R(-1.0);
            }
            svsdp_level_state_t before;
            memcpy(&before, &s, sizeof s);
            memset(&o, 0x5a, sizeof o);
            svsdp_level_step(&p, &s, &g, &in, &o);
            assert_int_equal(o.flags, SVSDP_FLAG_INPUT_INVALID);
            assert_close(o.pH_ref_Pa, 0.0, 0.0);
            assert_close(o.error_Pa, 0.0, 0.0);
            assert_close(o.qh_m3ps, bound_bad ? 0.0 : (double)last, 0.0);
            assert_int_equal(memcmp(&before, &s, sizeof s), 0);
        }
    }
    /* the held QH lies within this cycle's bounds */
    svsdp_level_inputs_t in = good;
    in.dt_s = (svsdp_real)NAN;
    in.qh_max_m3ps = SVSDP_R(1.0e-6);
    svsdp_level_step(&p, &s, &good_g, &in, &o);
    assert_close(o.qh_m3ps, SVSDP_R(1.0e-6), 0.0);
    assert_int_equal(o.flags & SVSDP_FLAG_INPUT_INVALID, SVSDP_FLAG_INPUT_INVALID);
    /* a reference that overflows is invalid too: pH_ref = pL + 45 bar = 0.9 MAX,
     * pH_ref - pH = 1.8 MAX */
    svsdp_w2_t huge = good_g;
    huge.pL_Pa = SVSDP_R(0.9) * REAL_MAX;
    huge.pH_Pa = -huge.pL_Pa;
    svsdp_level_step(&p, &s, &huge, &good, &o);
    assert_int_equal(o.flags, SVSDP_FLAG_INPUT_INVALID);
    assert_close(o.qh_m3ps, last, 0.0);
    assert_int_equal(memcmp(&twin, &s, sizeof s), 0);
    /* back to valid input it continues as if the invalid cycles had not been */
    svsdp_level_outputs_t o_twin;
    svsdp_level_step(&p, &s, &good_g, &good, &o);
    svsdp_level_step(&p, &twin, &good_g, &good, &o_twin);
    assert_int_equal(o.flags, 0u);
    assert_close(o.qh_m3ps, o_twin.qh_m3ps, 0.0);
}

static void a_period_beyond_the_filter_margin_is_flagged(void **unused) {
    (void)unused;
    /* the filter refuses wn dt/2 >= 0.95 pi/2 (filter.h); here wn dt/2 = pi/2 */
    const svsdp_level_params_t p = params();
    svsdp_level_state_t s;
    assert_int_equal(svsdp_level_init(&p, &s), SVSDP_OK);
    const svsdp_w2_t g = geometry(0.0, 80.0e5);
    svsdp_level_inputs_t in = wide();
    in.dt_s = (svsdp_real)(2.0 * DT_D);
    svsdp_level_outputs_t o;
    svsdp_level_step(&p, &s, &g, &in, &o);
    assert_int_equal(o.flags & SVSDP_FLAG_INPUT_INVALID, SVSDP_FLAG_INPUT_INVALID);
    assert_true(svsdp_finite(o.qh_m3ps));
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(init_refuses_each_invalid_parameter),
        cmocka_unit_test(reference_matches_hand_values),
        cmocka_unit_test(reference_keeps_the_lower_chamber_at_pset),
        cmocka_unit_test(reference_covers_the_load_pressure_spread),
        cmocka_unit_test(constant_error_follows_the_hand_recursion),
        cmocka_unit_test(gain_is_scheduled_with_the_level_capacitance),
        cmocka_unit_test(saturation_is_flagged_and_does_not_wind_up),
        cmocka_unit_test(a_bound_that_shrinks_below_the_output_clamps_and_flags),
        cmocka_unit_test(invalid_input_holds_and_flags),
        cmocka_unit_test(a_period_beyond_the_filter_margin_is_flagged),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
