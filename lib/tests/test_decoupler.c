/* Decoupling W2, W1 and the switching compensation (svsdp/decoupler.h),
 * against the equations of docs/control.md "Decoupling" evaluated
 * independently in double precision, with the bench geometry and pumps
 * (configs/plant.yaml). */
#include <float.h>
#include <string.h>

#include "check.h"
#include "svsdp/decoupler.h"

#define PI_D 3.14159265358979323846
#define D_PISTON 0.063
#define D_ROD 0.035
#define AP_D (PI_D / 4.0 * D_PISTON * D_PISTON)
#define AR_D (AP_D - PI_D / 4.0 * D_ROD * D_ROD)
#define ALPHA_D (AR_D / AP_D)
#define STROKE_D 0.7
#define VA0_D 0.36e-3
#define VB0_D 0.54e-3
#define K1_D 2.546e-6
#define K2_D 1.751e-6
#define K3_D 2.228e-6
#define HYST_D 1.0

/* Relative tolerance of a single evaluation in the build's real type. */
#define RTOL (200.0 * CHECK_EPS)

static svsdp_decoupler_params_t bench(void) {
    svsdp_decoupler_params_t p;
    p.area_a_m2 = (svsdp_real)AP_D;
    p.area_b_m2 = (svsdp_real)AR_D;
    p.dead_volume_a_m3 = (svsdp_real)VA0_D;
    p.dead_volume_b_m3 = (svsdp_real)VB0_D;
    p.stroke_m = (svsdp_real)STROKE_D;
    p.p1_displacement_m3prad = (svsdp_real)K1_D;
    p.p2_displacement_m3prad = (svsdp_real)K2_D;
    p.p3_displacement_m3prad = (svsdp_real)K3_D;
    p.direction_hysteresis_radps = (svsdp_real)HYST_D;
    return p;
}

/* H from the formulas, in double. */
static double h_ref(double x) {
    const double va = VA0_D + x * AP_D, vb = VB0_D + (STROKE_D - x) * AR_D;
    return vb / (ALPHA_D * va);
}

static double lambda_ref(double h, int direction) {
    return K1_D + (direction > 0 ? K2_D : 0.0) + K3_D / h;
}

static double delta_ref(int direction) { return K1_D + (direction > 0 ? K2_D : 0.0) - K3_D / ALPHA_D; }

/* QL that W1 turns into speed w for the direction (inverse of wm = (a+H)/(H Lambda) QL). */
static double ql_for_speed(double w, double h, int direction) {
    return w * h * lambda_ref(h, direction) / (ALPHA_D + h);
}

static const double positions[] = {0.0, 0.02, 0.1, 0.35, 0.6, 0.68, 0.7};
#define N_POS ((int)(sizeof positions / sizeof positions[0]))

/* ---- W2 -------------------------------------------------------------- */

static void w2_matches_hand_computed_values(void **unused) {
    (void)unused;
    const svsdp_decoupler_params_t p = bench();
    assert_int_equal(svsdp_decoupler_check(&p), SVSDP_OK);
    /* alpha = 1 - (35/63)^2 = 56/81; volumes and H computed by hand */
    static const struct {
        double x, va, vb, h, ph;
    } ref[] = {
        {0.0, 0.36e-3, 2.0485927922538187e-3, 8.230953183162665, 29692859.549487997},
        {0.35, 1.4510358586835653e-3, 1.2942963961269094e-3, 1.2901867834978527, 8870560.350493558},
        {0.7, 2.5420717173671305e-3, 0.54e-3, 0.307257825668427, 5921773.477005281},
    };
    for (size_t k = 0; k < sizeof ref / sizeof ref[0]; ++k) {
        svsdp_w2_t g;
        svsdp_decoupler_w2(&p, (svsdp_real)ref[k].x, SVSDP_R(50.0e5), SVSDP_R(30.0e5), &g);
        assert_close(g.x_m, ref[k].x, CHECK_EPS);
        assert_close(g.alpha, 56.0 / 81.0, RTOL * 1.0);
        assert_close(g.volume_a_m3, ref[k].va, RTOL * ref[k].va);
        assert_close(g.volume_b_m3, ref[k].vb, RTOL * ref[k].vb);
        assert_close(g.h, ref[k].h, RTOL * ref[k].h);
        assert_close(g.pL_Pa, 50.0e5 - 56.0 / 81.0 * 30.0e5, RTOL * 50.0e5);
        assert_close(g.pH_Pa, ref[k].ph, RTOL * ref[k].ph);
    }
}

static void w2_follows_the_formulas_over_the_stroke(void **unused) {
    (void)unused;
    const svsdp_decoupler_params_t p = bench();
    const double pa[] = {0.0, 30.0e5, 120.0e5, -0.5e5};
    const double pb[] = {30.0e5, 0.0, 80.0e5, 250.0e5};
    for (int i = 0; i < N_POS; ++i) {
        for (int k = 0; k < 4; ++k) {
            svsdp_w2_t g;
            svsdp_decoupler_w2(&p, (svsdp_real)positions[i], (svsdp_real)pa[k], (svsdp_real)pb[k], &g);
            const double h = h_ref(positions[i]);
            assert_close(g.h, h, RTOL * h);
            assert_close(g.pL_Pa, pa[k] - ALPHA_D * pb[k], RTOL * (fabs(pa[k]) + fabs(pb[k])));
            assert_close(g.pH_Pa, pa[k] + h * pb[k], RTOL * (fabs(pa[k]) + h * fabs(pb[k])));
        }
    }
    /* H falls monotonically from the retracted to the extended end */
    svsdp_w2_t g0, g1;
    for (int i = 1; i < N_POS; ++i) {
        svsdp_decoupler_w2(&p, (svsdp_real)positions[i - 1], SVSDP_R(0.0), SVSDP_R(0.0), &g0);
        svsdp_decoupler_w2(&p, (svsdp_real)positions[i], SVSDP_R(0.0), SVSDP_R(0.0), &g1);
        assert_true(g1.h < g0.h);
    }
}

static void w2_clamps_the_position_into_the_stroke(void **unused) {
    (void)unused;
    const svsdp_decoupler_params_t p = bench();
    svsdp_w2_t g;
    svsdp_decoupler_w2(&p, SVSDP_R(-0.1), SVSDP_R(40.0e5), SVSDP_R(30.0e5), &g);
    assert_close(g.x_m, 0.0, 0.0);
    assert_close(g.h, h_ref(0.0), RTOL * h_ref(0.0));
    svsdp_decoupler_w2(&p, SVSDP_R(0.9), SVSDP_R(40.0e5), SVSDP_R(30.0e5), &g);
    assert_close(g.x_m, STROKE_D, CHECK_EPS);
    assert_close(g.h, h_ref(STROKE_D), RTOL * h_ref(STROKE_D));
}

/* ---- W1 -------------------------------------------------------------- */

/* The forward map of docs/control.md "Decoupling", in double, with Lambda and Delta
 * computed here for the direction W1 reports. */
static void forward(double h, int direction, const svsdp_w1_t *o, double *ql, double *qh, double *qh_scale) {
    const double lam = lambda_ref(h, direction), del = delta_ref(direction);
    const double wm = o->wm_radps, qav = o->q_av_m3ps, qbv = o->q_bv_m3ps;
    *ql = h / (ALPHA_D + h) * (lam * wm - qav + qbv / h);
    *qh = (ALPHA_D + h) * (del * wm - qav - qbv / ALPHA_D);
    *qh_scale = (ALPHA_D + h) * (fabs(del * wm) + fabs(qav) + fabs(qbv / ALPHA_D));
}

static void w1_inverts_the_forward_map_in_both_directions(void **unused) {
    (void)unused;
    const svsdp_decoupler_params_t p = bench();
    const double speeds[] = {250.0, 60.0, 3.0, -3.0, -60.0, -250.0}; /* rad/s, outside the SCM band */
    const double qh_fraction[] = {1.0, 0.5, 0.0, -0.7, -3.0};          /* qh = fraction * qh_max */
    for (int i = 0; i < N_POS; ++i) {
        svsdp_w2_t g;
        svsdp_decoupler_w2(&p, (svsdp_real)positions[i], SVSDP_R(40.0e5), SVSDP_R(30.0e5), &g);
        const double h = h_ref(positions[i]);
        for (int k = 0; k < 6; ++k) {
            const int dir = speeds[k] > 0.0 ? 1 : -1;
            const double ql = ql_for_speed(speeds[k], h, dir);
            const double qh_max = (ALPHA_D + h) * delta_ref(dir) * speeds[k];
            for (int m = 0; m < 5; ++m) {
                svsdp_scm_state_t scm;
                svsdp_scm_init(&scm);
                scm.direction = dir;
                const double qh = qh_fraction[m] * qh_max;
                svsdp_w1_t o;
                svsdp_decoupler_w1(&p, &scm, &g, (svsdp_real)ql, (svsdp_real)qh, &o);
                assert_int_equal(o.direction, dir);
                assert_int_equal(scm.direction, dir);
                assert_close(o.wm_radps, speeds[k], RTOL * fabs(speeds[k]));
                assert_close(o.lambda_m3prad, lambda_ref(h, dir), RTOL * lambda_ref(h, dir));
                assert_close(o.delta_m3prad, delta_ref(dir), RTOL * K3_D / ALPHA_D);
                /* eq. 20 written out */
                const double lam = lambda_ref(h, dir), del = delta_ref(dir);
                const double qav = ALPHA_D * del / (h * lam) * ql - ALPHA_D / ((ALPHA_D + h) * (ALPHA_D + h)) * qh;
                const double qav_scale = fabs(ALPHA_D * del / (h * lam) * ql) +
                                         fabs(ALPHA_D / ((ALPHA_D + h) * (ALPHA_D + h)) * qh);
                assert_close(o.q_av_m3ps, qav, RTOL * qav_scale);
                /* QBV = H QAV */
                assert_close(o.q_bv_m3ps, h * (double)o.q_av_m3ps, RTOL * h * fabs((double)o.q_av_m3ps));
                /* forward(W1(QL, QH)) = (QL, QH) */
                double ql_back, qh_back, qh_scale;
                forward(h, dir, &o, &ql_back, &qh_back, &qh_scale);
                assert_close(ql_back, ql, RTOL * (fabs(ql) + qh_scale));
                assert_close(qh_back, qh, RTOL * qh_scale);
                /* Q0 = QAV - QBV/H = 0 */
                assert_close((double)o.q_av_m3ps - (double)o.q_bv_m3ps / h, 0.0, RTOL * fabs((double)o.q_av_m3ps));
            }
        }
    }
}

/* svsdp_w1_with_qh turns a W1 at one QH into the W1 at another: the same
 * fields as svsdp_decoupler_w1 at that QH (checked against eq. 20 above);
 * a NaN QH makes every real field NaN and keeps the direction. */
static void w1_with_qh_is_w1_at_that_qh(void **unused) {
    (void)unused;
    const svsdp_decoupler_params_t p = bench();
    const double speeds[] = {250.0, 3.0, 0.2, -0.2, -3.0, -250.0}; /* rad/s, also inside the SCM band */
    const double qh_fraction[] = {1.0, 0.5, 0.0, -0.7, -3.0};
    for (int i = 0; i < N_POS; ++i) {
        svsdp_w2_t g;
        svsdp_decoupler_w2(&p, (svsdp_real)positions[i], SVSDP_R(40.0e5), SVSDP_R(30.0e5), &g);
        const double h = h_ref(positions[i]);
        for (int k = 0; k < 6; ++k) {
            const int dir = speeds[k] > 0.0 ? 1 : -1;
            const double ql = ql_for_speed(speeds[k], h, dir);
            const double qh_max = (ALPHA_D + h) * delta_ref(dir) * speeds[k];
            for (int m = 0; m < 5; ++m) {
                const svsdp_real qh = (svsdp_real)(qh_fraction[m] * qh_max);
                svsdp_scm_state_t scm_a = {-dir}, scm_b = {-dir};
                svsdp_w1_t a, b;
                svsdp_decoupler_w1(&p, &scm_a, &g, (svsdp_real)ql, qh, &a);
                svsdp_decoupler_w1(&p, &scm_b, &g, (svsdp_real)ql, SVSDP_R(0.0), &b);
                svsdp_w1_with_qh(&g, qh, &b);
                assert_int_equal(b.direction, a.direction);
                assert_int_equal(scm_b.direction, scm_a.direction);
                assert_true(b.wm_radps == a.wm_radps && b.lambda_m3prad == a.lambda_m3prad &&
                            b.delta_m3prad == a.delta_m3prad && b.qh_max_m3ps == a.qh_max_m3ps);
                assert_true(b.q_av_m3ps == a.q_av_m3ps && b.q_bv_m3ps == a.q_bv_m3ps);
                svsdp_w1_with_qh(&g, (svsdp_real)NAN, &b);
                assert_int_equal(b.direction, a.direction);
                assert_true(isnan(b.wm_radps) && isnan(b.q_av_m3ps) && isnan(b.q_bv_m3ps) && isnan(b.lambda_m3prad) &&
                            isnan(b.delta_m3prad) && isnan(b.qh_max_m3ps));
            }
        }
    }
}

static void w1_at_standstill_asks_for_no_speed_and_no_surplus(void **unused) {
    (void)unused;
    const svsdp_decoupler_params_t p = bench();
    svsdp_w2_t g;
    svsdp_decoupler_w2(&p, SVSDP_R(0.35), SVSDP_R(40.0e5), SVSDP_R(30.0e5), &g);
    svsdp_scm_state_t scm;
    svsdp_scm_init(&scm);
    assert_int_equal(scm.direction, 1);
    svsdp_w1_t o;
    svsdp_decoupler_w1(&p, &scm, &g, SVSDP_R(0.0), SVSDP_R(0.0), &o);
    assert_close(o.wm_radps, 0.0, 0.0);
    assert_close(o.qh_max_m3ps, 0.0, 0.0);
    assert_close(o.q_av_m3ps, 0.0, 0.0);
    assert_close(o.q_bv_m3ps, 0.0, 0.0);
    /* a negative QH (bleed) at standstill is feasible, a positive one is not */
    svsdp_decoupler_w1(&p, &scm, &g, SVSDP_R(0.0), SVSDP_R(-1.0e-5), &o);
    assert_true(o.q_av_m3ps > SVSDP_R(0.0) && o.q_bv_m3ps > SVSDP_R(0.0));
    svsdp_decoupler_w1(&p, &scm, &g, SVSDP_R(0.0), SVSDP_R(1.0e-5), &o);
    assert_true(o.q_av_m3ps < SVSDP_R(0.0) && o.q_bv_m3ps < SVSDP_R(0.0));
}

/* ---- feasibility (eq. 21) -------------------------------------------- */

static void feasibility_bound_is_nonnegative_and_keeps_valve_flows_nonnegative(void **unused) {
    (void)unused;
    const svsdp_decoupler_params_t p = bench();
    /* the match conditions: Delta > 0 with P2, < 0 without */
    assert_true(delta_ref(1) > 0.0);
    assert_true(delta_ref(-1) < 0.0);
    for (int i = 0; i < N_POS; ++i) {
        svsdp_w2_t g;
        svsdp_decoupler_w2(&p, (svsdp_real)positions[i], SVSDP_R(40.0e5), SVSDP_R(30.0e5), &g);
        const double h = h_ref(positions[i]);
        for (int k = -40; k <= 40; ++k) {
            if (k == 0) {
                continue;
            }
            const double w = 7.5 * (double)k; /* +-7.5 ... +-300 rad/s */
            const int dir = w > 0.0 ? 1 : -1;
            const double ql = ql_for_speed(w, h, dir);
            svsdp_scm_state_t scm;
            svsdp_scm_init(&scm);
            scm.direction = dir;
            const svsdp_real qh_max = svsdp_w1_qh_max(&p, &scm, &g, (svsdp_real)ql);
            const double qh_max_ref = (ALPHA_D + h) * delta_ref(dir) * w;
            assert_true(qh_max_ref > 0.0);
            assert_true(qh_max > SVSDP_R(0.0));
            assert_close(qh_max, qh_max_ref, RTOL * qh_max_ref);
            /* QH at and below the bound: both valve flows >= 0 */
            const double frac[] = {1.0, 0.999, 0.5, 0.0, -1.0, -10.0};
            for (int m = 0; m < 6; ++m) {
                svsdp_w1_t o;
                svsdp_decoupler_w1(&p, &scm, &g, (svsdp_real)ql, (svsdp_real)(frac[m] * (double)qh_max), &o);
                assert_close(o.qh_max_m3ps, qh_max, 0.0);
                assert_true(o.q_av_m3ps >= SVSDP_R(0.0));
                assert_true(o.q_bv_m3ps >= SVSDP_R(0.0));
            }
            /* above the bound: both negative (infeasible) */
            svsdp_w1_t o;
            svsdp_decoupler_w1(&p, &scm, &g, (svsdp_real)ql, (svsdp_real)(1.01 * (double)qh_max), &o);
            assert_true(o.q_av_m3ps < SVSDP_R(0.0));
            assert_true(o.q_bv_m3ps < SVSDP_R(0.0));
        }
    }
}

/* docs/control.md "Decoupling": "the bound is >= 0 in both directions". Inside the SCM band
 * the direction is deliberately kept while the speed W1 asks for may have the
 * other sign; the bound must still not ask for a negative QH. */
static void feasibility_bound_is_nonnegative_inside_the_hysteresis_band(void **unused) {
    (void)unused;
    const svsdp_decoupler_params_t p = bench();
    double worst = 0.0, worst_x = 0.0, worst_w = 0.0;
    int worst_dir = 0;
    for (int i = 0; i < N_POS; ++i) {
        svsdp_w2_t g;
        svsdp_decoupler_w2(&p, (svsdp_real)positions[i], SVSDP_R(40.0e5), SVSDP_R(30.0e5), &g);
        const double h = h_ref(positions[i]);
        for (int dir = -1; dir <= 1; dir += 2) {
            for (int k = -9; k <= 9; ++k) {
                const double w = 0.1 * (double)k; /* inside the 1 rad/s band */
                svsdp_scm_state_t scm;
                svsdp_scm_init(&scm);
                scm.direction = dir;
                const double ql = ql_for_speed(w, h, -1); /* smallest Lambda: |speed| < band either way */
                svsdp_w1_t o;
                svsdp_decoupler_w1(&p, &scm, &g, (svsdp_real)ql, SVSDP_R(0.0), &o);
                assert_int_equal(o.direction, dir); /* no switch inside the band */
                if ((double)o.qh_max_m3ps < worst) {
                    worst = (double)o.qh_max_m3ps;
                    worst_x = positions[i];
                    worst_w = (double)o.wm_radps;
                    worst_dir = dir;
                }
            }
        }
    }
    if (worst < 0.0) {
        print_error("inside the SCM band the bound goes negative: worst qh_max = %.4g m^3/s "
                    "at x = %.2f m, SCM direction %+d, wm = %+.3f rad/s\n", worst, worst_x, worst_dir, worst_w);
        fail();
    }
}

/* ---- SCM --------------------------------------------------------------- */

static int run_oscillation(const svsdp_decoupler_params_t *p, const svsdp_w2_t *g, svsdp_scm_state_t *scm,
                           double amplitude_m3ps, int cycles, int *last_direction) {
    int switches = 0;
    int dir = scm->direction;
    for (int k = 0; k < cycles; ++k) {
        const double ql = (k % 2 == 0 ? -amplitude_m3ps : amplitude_m3ps) * (1.0 + 0.01 * (double)(k % 7));
        svsdp_w1_t o;
        svsdp_decoupler_w1(p, scm, g, (svsdp_real)ql, SVSDP_R(0.0), &o);
        assert_int_equal(o.direction, scm->direction);
        if (o.direction != dir) {
            ++switches;
            dir = o.direction;
        }
    }
    *last_direction = dir;
    return switches;
}

static void scm_keeps_the_direction_inside_the_band(void **unused) {
    (void)unused;
    const svsdp_decoupler_params_t p = bench();
    for (int i = 0; i < N_POS; ++i) {
        svsdp_w2_t g;
        svsdp_decoupler_w2(&p, (svsdp_real)positions[i], SVSDP_R(40.0e5), SVSDP_R(30.0e5), &g);
        const double h = h_ref(positions[i]);
        /* |speed| <= 0.6 rad/s whichever Lambda is used: inside the 1 rad/s band */
        const double small = ql_for_speed(0.55, h, -1);
        svsdp_scm_state_t scm;
        svsdp_scm_init(&scm);
        int last;
        assert_int_equal(run_oscillation(&p, &g, &scm, small, 200, &last), 0);
        assert_int_equal(last, 1);
        /* the same from the negative direction */
        scm.direction = -1;
        assert_int_equal(run_oscillation(&p, &g, &scm, small, 200, &last), 0);
        assert_int_equal(last, -1);
        /* svsdp_w1_qh_max uses the same SCM and does not chatter either */
        scm.direction = 1;
        for (int k = 0; k < 100; ++k) {
            (void)svsdp_w1_qh_max(&p, &scm, &g, (svsdp_real)(k % 2 ? small : -small));
            assert_int_equal(scm.direction, 1);
        }
    }
}

static void scm_switches_on_a_large_speed(void **unused) {
    (void)unused;
    const svsdp_decoupler_params_t p = bench();
    for (int i = 0; i < N_POS; ++i) {
        svsdp_w2_t g;
        svsdp_decoupler_w2(&p, (svsdp_real)positions[i], SVSDP_R(40.0e5), SVSDP_R(30.0e5), &g);
        const double h = h_ref(positions[i]);
        /* |speed| >= 1.5 rad/s whichever Lambda is used: outside the band */
        const double large = ql_for_speed(1.5, h, 1);
        svsdp_scm_state_t scm;
        svsdp_scm_init(&scm);
        int last;
        /* starts positive, the first sample is negative: every sample switches */
        assert_int_equal(run_oscillation(&p, &g, &scm, large, 200, &last), 200);
        assert_int_equal(last, 1);
        /* and the speed W1 asks for has the sign of QL after a switch */
        svsdp_w1_t o;
        svsdp_decoupler_w1(&p, &scm, &g, (svsdp_real)(-large), SVSDP_R(0.0), &o);
        assert_int_equal(o.direction, -1);
        assert_true(o.wm_radps < SVSDP_R(-1.0));
        svsdp_decoupler_w1(&p, &scm, &g, (svsdp_real)large, SVSDP_R(0.0), &o);
        assert_int_equal(o.direction, 1);
        assert_true(o.wm_radps > SVSDP_R(1.0));
    }
}

static void scm_switches_just_outside_the_band(void **unused) {
    (void)unused;
    const svsdp_decoupler_params_t p = bench();
    svsdp_w2_t g;
    svsdp_decoupler_w2(&p, SVSDP_R(0.35), SVSDP_R(40.0e5), SVSDP_R(30.0e5), &g);
    const double h = h_ref(0.35);
    svsdp_scm_state_t scm;
    svsdp_scm_init(&scm);
    svsdp_w1_t o;
    /* the speed in the other direction (P2 idling) decides: 0.95 rad/s stays, 1.05 switches */
    svsdp_decoupler_w1(&p, &scm, &g, (svsdp_real)ql_for_speed(-0.95, h, -1), SVSDP_R(0.0), &o);
    assert_int_equal(o.direction, 1);
    svsdp_decoupler_w1(&p, &scm, &g, (svsdp_real)ql_for_speed(-1.05, h, -1), SVSDP_R(0.0), &o);
    assert_int_equal(o.direction, -1);
    svsdp_decoupler_w1(&p, &scm, &g, (svsdp_real)ql_for_speed(0.95, h, 1), SVSDP_R(0.0), &o);
    assert_int_equal(o.direction, -1);
    svsdp_decoupler_w1(&p, &scm, &g, (svsdp_real)ql_for_speed(1.05, h, 1), SVSDP_R(0.0), &o);
    assert_int_equal(o.direction, 1);
    /* without a band every sign change switches */
    svsdp_decoupler_params_t p0 = bench();
    p0.direction_hysteresis_radps = SVSDP_R(0.0);
    assert_int_equal(svsdp_decoupler_check(&p0), SVSDP_OK);
    svsdp_decoupler_w1(&p0, &scm, &g, (svsdp_real)ql_for_speed(-0.01, h, -1), SVSDP_R(0.0), &o);
    assert_int_equal(o.direction, -1);
    svsdp_decoupler_w1(&p0, &scm, &g, (svsdp_real)ql_for_speed(0.01, h, 1), SVSDP_R(0.0), &o);
    assert_int_equal(o.direction, 1);
}

/* ---- parameter check --------------------------------------------------- */

/* svsdp_w2_finite: 0 for NaN, +inf or -inf in any one field, 1 for finite
 * values up to the largest and for -0. */
static void w2_finite_tells_every_non_finite_field(void **unused) {
    (void)unused;
    const svsdp_real huge = sizeof(svsdp_real) == sizeof(float) ? (svsdp_real)FLT_MAX : (svsdp_real)DBL_MAX;
    svsdp_w2_t ok = {SVSDP_R(0.3), huge, -huge, SVSDP_R(0.69), SVSDP_R(-0.0), SVSDP_R(1e5), SVSDP_R(-2e5)};
    assert_int_equal(svsdp_w2_finite(&ok), 1);
    const svsdp_real bad[] = {(svsdp_real)NAN, (svsdp_real)INFINITY, -(svsdp_real)INFINITY};
    const size_t field[] = {offsetof(svsdp_w2_t, x_m),   offsetof(svsdp_w2_t, volume_a_m3),
                            offsetof(svsdp_w2_t, volume_b_m3), offsetof(svsdp_w2_t, alpha),
                            offsetof(svsdp_w2_t, h),     offsetof(svsdp_w2_t, pL_Pa),
                            offsetof(svsdp_w2_t, pH_Pa)};
    for (size_t i = 0; i < sizeof field / sizeof field[0]; ++i) {
        for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
            svsdp_w2_t g = ok;
            memcpy((char *)&g + field[i], &bad[k], sizeof bad[k]);
            assert_int_equal(svsdp_w2_finite(&g), 0);
        }
    }
}

static void check_accepts_the_bench(void **unused) {
    (void)unused;
    const svsdp_decoupler_params_t p = bench();
    assert_int_equal(svsdp_decoupler_check(&p), SVSDP_OK);
    assert_int_equal(svsdp_decoupler_check(NULL), SVSDP_E_NULL);
}

static void check_rejects_non_finite_values(void **unused) {
    (void)unused;
    const size_t n = sizeof(svsdp_decoupler_params_t) / sizeof(svsdp_real);
    assert_int_equal(n * sizeof(svsdp_real), sizeof(svsdp_decoupler_params_t)); /* all fields real */
    const svsdp_real bad[] = {(svsdp_real)NAN, (svsdp_real)INFINITY, -(svsdp_real)INFINITY};
    for (size_t i = 0; i < n; ++i) {
        for (int k = 0; k < 3; ++k) {
            svsdp_decoupler_params_t p = bench();
            ((svsdp_real *)(void *)&p)[i] = bad[k];
            if (svsdp_decoupler_check(&p) != SVSDP_E_PARAM) {
                print_error("field %u = %g accepted\n", (unsigned)i, (double)bad[k]);
                fail();
            }
        }
    }
}

static void check_rejects_bad_geometry(void **unused) {
    (void)unused;
    svsdp_decoupler_params_t p = bench();
    p.area_b_m2 = p.area_a_m2; /* Ar = Ap: no annulus ratio < 1 */
    assert_int_equal(svsdp_decoupler_check(&p), SVSDP_E_PARAM);
    p = bench();
    p.area_b_m2 = SVSDP_R(1.1) * p.area_a_m2;
    assert_int_equal(svsdp_decoupler_check(&p), SVSDP_E_PARAM);
    /* pumps that match at alpha ~ 1 (K1 < K3 < K1 + K2): Ar = Ap is rejected for
     * the geometry alone, Ar slightly below Ap is accepted */
    p = bench();
    p.p3_displacement_m3prad = SVSDP_R(3.0e-6);
    p.area_b_m2 = SVSDP_R(0.999) * p.area_a_m2;
    assert_int_equal(svsdp_decoupler_check(&p), SVSDP_OK);
    p.area_b_m2 = p.area_a_m2;
    assert_int_equal(svsdp_decoupler_check(&p), SVSDP_E_PARAM);
    const size_t n = sizeof(svsdp_decoupler_params_t) / sizeof(svsdp_real);
    for (size_t i = 0; i < n; ++i) {
        p = bench();
        ((svsdp_real *)(void *)&p)[i] = SVSDP_R(-1.0e-6);
        assert_int_equal(svsdp_decoupler_check(&p), SVSDP_E_PARAM);
        if (i + 1 < n) { /* every value but the hysteresis must be > 0 */
            p = bench();
            ((svsdp_real *)(void *)&p)[i] = SVSDP_R(0.0);
            assert_int_equal(svsdp_decoupler_check(&p), SVSDP_E_PARAM);
        }
    }
    p = bench();
    p.direction_hysteresis_radps = SVSDP_R(0.0);
    assert_int_equal(svsdp_decoupler_check(&p), SVSDP_OK);
}

static void check_rejects_pumps_that_violate_the_match_conditions(void **unused) {
    (void)unused;
    /* (K1 + K2) alpha > K3 > K1 alpha; bench: 2.971e-6 > 2.228e-6 > 1.760e-6 */
    svsdp_decoupler_params_t p = bench();
    p.p3_displacement_m3prad = (svsdp_real)((K1_D + K2_D) * ALPHA_D * 1.001); /* K3 too large */
    assert_int_equal(svsdp_decoupler_check(&p), SVSDP_E_PARAM);
    p.p3_displacement_m3prad = (svsdp_real)((K1_D + K2_D) * ALPHA_D * 0.999);
    assert_int_equal(svsdp_decoupler_check(&p), SVSDP_OK);
    p.p3_displacement_m3prad = (svsdp_real)(K1_D * ALPHA_D * 0.999); /* K3 too small */
    assert_int_equal(svsdp_decoupler_check(&p), SVSDP_E_PARAM);
    p.p3_displacement_m3prad = (svsdp_real)(K1_D * ALPHA_D * 1.001);
    assert_int_equal(svsdp_decoupler_check(&p), SVSDP_OK);
    p = bench();
    p.p2_displacement_m3prad = SVSDP_R(0.5e-6); /* P2 too small: (K1 + K2) alpha < K3 */
    assert_int_equal(svsdp_decoupler_check(&p), SVSDP_E_PARAM);
    p = bench();
    p.p1_displacement_m3prad = SVSDP_R(3.5e-6); /* P1 alone too large: K1 alpha > K3 */
    assert_int_equal(svsdp_decoupler_check(&p), SVSDP_E_PARAM);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(w2_matches_hand_computed_values),
        cmocka_unit_test(w2_follows_the_formulas_over_the_stroke),
        cmocka_unit_test(w2_clamps_the_position_into_the_stroke),
        cmocka_unit_test(w1_inverts_the_forward_map_in_both_directions),
        cmocka_unit_test(w1_with_qh_is_w1_at_that_qh),
        cmocka_unit_test(w1_at_standstill_asks_for_no_speed_and_no_surplus),
        cmocka_unit_test(feasibility_bound_is_nonnegative_and_keeps_valve_flows_nonnegative),
        cmocka_unit_test(feasibility_bound_is_nonnegative_inside_the_hysteresis_band),
        cmocka_unit_test(scm_keeps_the_direction_inside_the_band),
        cmocka_unit_test(scm_switches_on_a_large_speed),
        cmocka_unit_test(scm_switches_just_outside_the_band),
        cmocka_unit_test(w2_finite_tells_every_non_finite_field),
        cmocka_unit_test(check_accepts_the_bench),
        cmocka_unit_test(check_rejects_non_finite_values),
        cmocka_unit_test(check_rejects_bad_geometry),
        cmocka_unit_test(check_rejects_pumps_that_violate_the_match_conditions),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
