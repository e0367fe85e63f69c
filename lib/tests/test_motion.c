/* Motion controller (svsdp/motion.h): the Kad/C_L schedule, the feed-forward
 * terms, the position PI's discrete recursion and anti-windup, the QL limit,
 * the static load estimate (first cycle, while moving, at standstill),
 * refusals and invalid input.
 *
 * Synthetic numbers chosen so that each expected value is a short hand
 * computation from motion.h / docs/control.md:
 *   Ap = 1e-3 m^2, alpha = 0.5, H = 1, VA = 1.5e-3 m^3, beta = 1e9 Pa
 *   -> C_L = H VA/(beta (alpha + H)) = 1.5e-3/1.5e9 = 1e-12 m^3/Pa;
 *   m = 1e4 kg -> omega_h^2 = Ap^2/(m C_L) = 1e-6/1e-8 = 100 (rad/s)^2;
 *   Bv = 1e5 N s/m -> b = Bv/m = 10 1/s;
 *   zeta = 1/sqrt(2): y = Kad/C_L solves (b + y)^2 = 4 zeta^2 (w^2 + b y)
 *   = 2 w^2 + 2 b y, i.e. y^2 = 2 w^2 - b^2 = 100, y = 10, Kad = 1e-11 m^3/(s Pa)
 *   (check: s^2 + 20 s + 200 has zeta = 20/(2 sqrt(200)) = 0.7071);
 *   F_C = 1000 N -> the stiction band F_C/Ap = 1e6 Pa.
 */
#include <float.h>
#include <string.h>

#include "check.h"
#include "svsdp/motion.h"

#ifdef SVSDP_REAL_FLOAT
#define REAL_MAX FLT_MAX
#else
#define REAL_MAX DBL_MAX
#endif

#define AP_D 1.0e-3     /* m^2 */
#define CL_D 1.0e-12    /* m^3/Pa */
#define KAD_D 1.0e-11   /* m^3/(s Pa) */
#define BAND_D 1.0e6    /* F_C/Ap, Pa */
#define DT_D 0.01       /* s */
#define KP_D 10.0       /* 1/s */
#define TI_D 0.5        /* s */
#define VMAX_D 0.05     /* PI output limit, m/s */
#define X_D 0.3         /* m */

/* Relative tolerance of a short chain of operations in the build's real type. */
#define RTOL (400.0 * CHECK_EPS)

static svsdp_motion_params_t params(void) {
    svsdp_motion_params_t p;
    p.bulk_modulus_Pa = SVSDP_R(1.0e9);
    p.moving_mass_kg = SVSDP_R(1.0e4);
    p.viscous_friction_Nspm = SVSDP_R(1.0e5);
    p.coulomb_friction_N = SVSDP_R(1000.0);
    p.friction_velocity_mps = SVSDP_R(1.0e-3);
    p.damping_ratio = (svsdp_real)sqrt(0.5);
    p.drive_lag_s = SVSDP_R(2.0e-3);
    p.ql_max_m3ps = SVSDP_R(1.0e-3);
    p.load_time_constant_s = SVSDP_R(0.09); /* dt/(tau_load + dt) = 0.01/0.1 = 0.1 */
    p.position_pi.kp = (svsdp_real)KP_D;
    p.position_pi.ti_s = (svsdp_real)TI_D;
    p.position_pi.out_min = (svsdp_real)-VMAX_D;
    p.position_pi.out_max = (svsdp_real)VMAX_D;
    return p;
}

/* Only area_a_m2 enters the motion block; the rest is a plausible cylinder. */
static svsdp_decoupler_params_t dec(void) {
    svsdp_decoupler_params_t d;
    d.area_a_m2 = (svsdp_real)AP_D;
    d.area_b_m2 = (svsdp_real)(0.5 * AP_D);
    d.dead_volume_a_m3 = SVSDP_R(1.0e-4);
    d.dead_volume_b_m3 = SVSDP_R(1.0e-4);
    d.stroke_m = SVSDP_R(1.0);
    d.p1_displacement_m3prad = SVSDP_R(1.0e-6);
    d.p2_displacement_m3prad = SVSDP_R(1.0e-6);
    d.p3_displacement_m3prad = SVSDP_R(0.75e-6);
    d.direction_hysteresis_radps = SVSDP_R(1.0);
    return d;
}

static svsdp_w2_t geometry(double pL_Pa) {
    svsdp_w2_t g;
    g.x_m = (svsdp_real)X_D;
    g.volume_a_m3 = SVSDP_R(1.5e-3);
    g.volume_b_m3 = SVSDP_R(0.75e-3);
    g.alpha = SVSDP_R(0.5);
    g.h = SVSDP_R(1.0);
    g.pL_Pa = (svsdp_real)pL_Pa;
    g.pH_Pa = SVSDP_R(60.0e5);
    return g;
}

/* Standing still at x with position error e_m. */
static svsdp_motion_inputs_t still(double e_m) {
    svsdp_motion_inputs_t in;
    in.x_ref_m = (svsdp_real)(X_D + e_m);
    in.v_ref_mps = in.a_ref_mps2 = in.j_ref_mps3 = SVSDP_R(0.0);
    in.x_m = (svsdp_real)X_D;
    in.dt_s = (svsdp_real)DT_D;
    in.pi_hold = 0;
    return in;
}

/* ---- init -------------------------------------------------------------- */

static void init_refuses_each_invalid_parameter(void **unused) {
    (void)unused;
    const svsdp_motion_params_t good = params();
    svsdp_motion_state_t s;
    assert_int_equal(svsdp_motion_init(NULL, &s), SVSDP_E_NULL);
    assert_int_equal(svsdp_motion_init(&good, NULL), SVSDP_E_NULL);
    memset(&s, 0x5a, sizeof s);
    assert_int_equal(svsdp_motion_init(&good, &s), SVSDP_OK);
    assert_close(s.pi.integral, 0.0, 0.0); /* the integrator starts at 0 */
    assert_close(s.ql_m3ps, 0.0, 0.0);
    assert_close(s.pL_load_Pa, 0.0, 0.0);
    assert_int_equal(s.load_known, 0);
    /* field, the boundary value accepted (or NAN: none), a value just outside it */
    static const struct {
        size_t offset;
        double edge_ok, edge_bad;
    } cases[] = {
        {offsetof(svsdp_motion_params_t, bulk_modulus_Pa), NAN, 0.0},
        {offsetof(svsdp_motion_params_t, moving_mass_kg), NAN, 0.0},
        {offsetof(svsdp_motion_params_t, viscous_friction_Nspm), 0.0, -1.0e-6},
        {offsetof(svsdp_motion_params_t, coulomb_friction_N), 0.0, -1.0e-6},
        {offsetof(svsdp_motion_params_t, friction_velocity_mps), NAN, 0.0},
        {offsetof(svsdp_motion_params_t, damping_ratio), 2.0, 2.001},
        {offsetof(svsdp_motion_params_t, damping_ratio), NAN, 0.0},
        {offsetof(svsdp_motion_params_t, drive_lag_s), 0.0, -1.0e-6},
        {offsetof(svsdp_motion_params_t, ql_max_m3ps), NAN, 0.0},
        {offsetof(svsdp_motion_params_t, load_time_constant_s), NAN, 0.0},
        {offsetof(svsdp_motion_params_t, position_pi) + offsetof(svsdp_pi_params_t, kp), 0.0, -1.0e-6},
        {offsetof(svsdp_motion_params_t, position_pi) + offsetof(svsdp_pi_params_t, ti_s), NAN, 0.0},
    };
    const double never[] = {NAN, INFINITY, -INFINITY, -1.0};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        svsdp_motion_params_t p = good;
        svsdp_real *field = (svsdp_real *)(void *)((char *)&p + cases[i].offset);
        *field = (svsdp_real)cases[i].edge_bad;
        if (svsdp_motion_init(&p, &s) != SVSDP_E_PARAM) {
            print_error("field at offset %u = %g accepted\n", (unsigned)cases[i].offset, cases[i].edge_bad);
            _fail(__FILE__, __LINE__);
        }
        for (size_t k = 0; k < sizeof never / sizeof never[0]; ++k) {
            *field = (svsdp_real)never[k];
            assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_E_PARAM);
        }
        if (!isnan(cases[i].edge_ok)) {
            *field = (svsdp_real)cases[i].edge_ok;
            assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_OK);
        }
    }
    svsdp_motion_params_t p = good;
    p.position_pi.out_min = p.position_pi.out_max; /* empty PI range */
    assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_E_PARAM);
}

/* ---- schedule ------------------------------------------------------------ */

static void schedule_matches_hand_values(void **unused) {
    (void)unused;
    const svsdp_decoupler_params_t d = dec();
    const svsdp_w2_t g = geometry(0.0);
    svsdp_motion_params_t p = params();
    svsdp_real kad, cap;
    svsdp_motion_schedule(&p, &d, &g, &kad, &cap);
    assert_close(cap, CL_D, RTOL * CL_D);
    assert_close(kad, KAD_D, RTOL * KAD_D); /* y = 10, see the top of the file */
    /* no viscous friction: y^2 = 4 zeta^2 w^2, Kad = 2 zeta w C_L = 2 * 0.7 * 10 * 1e-12 */
    p.viscous_friction_Nspm = SVSDP_R(0.0);
    p.damping_ratio = SVSDP_R(0.7);
    svsdp_motion_schedule(&p, &d, &g, &kad, &cap);
    assert_close(kad, 1.4e-11, RTOL * 1.4e-11);
    /* friction alone damps more than asked (b/(2w) = 0.5 > 0.1): the
     * quadratic's root is y = -9.6 (lin = 2b - 4 zeta^2 b = 19.6,
     * con = b^2 - 4 zeta^2 w^2 = 96, y = (-19.6 + sqrt(0.16))/2); no
     * negative damping gain: Kad = 0 */
    p.viscous_friction_Nspm = SVSDP_R(1.0e5);
    p.damping_ratio = SVSDP_R(0.1);
    svsdp_motion_schedule(&p, &d, &g, &kad, &cap);
    assert_close(kad, 0.0, 0.0);
    assert_close(cap, CL_D, RTOL * CL_D);
}

static void schedule_gives_the_damping_target_at_every_position(void **unused) {
    (void)unused;
    /* The closed load-pressure loop s^2 + (b + Kad/C_L) s + (w^2 + b Kad/C_L)
     * (docs/control.md "Design") has the damping ratio zeta, for any H and VA. */
    const svsdp_decoupler_params_t d = dec();
    svsdp_motion_params_t p = params();
    p.damping_ratio = SVSDP_R(0.7);
    const double h[] = {0.3, 0.83, 1.3, 8.2};
    const double va[] = {0.36e-3, 1.45e-3, 2.5e-3};
    int scheduled = 0, friction_enough = 0;
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 3; ++j) {
            svsdp_w2_t g = geometry(0.0);
            g.h = (svsdp_real)h[i];
            g.volume_a_m3 = (svsdp_real)va[j];
            svsdp_real kad, cap;
            svsdp_motion_schedule(&p, &d, &g, &kad, &cap);
            const double c = h[i] * va[j] / (1.0e9 * (0.5 + h[i]));
            assert_close(cap, c, RTOL * c);
            const double b = 10.0, w2 = AP_D * AP_D / (1.0e4 * c), y = (double)kad / c;
            const double zeta = (b + y) / (2.0 * sqrt(w2 + b * y));
            if (b / (2.0 * sqrt(w2)) >= 0.7) {
                /* friction alone damps at least as much (the softest
                 * geometry: H = 8.2, VA = 2.5e-3, b/(2 w) = 0.77): no damping gain */
                assert_close(kad, 0.0, 0.0);
                ++friction_enough;
            } else {
                assert_close(zeta, 0.7, 1.0e3 * CHECK_EPS);
                ++scheduled;
            }
        }
    }
    assert_int_equal(scheduled, 11);
    assert_int_equal(friction_enough, 1);
}

/* ---- the control law ----------------------------------------------------- */

static void first_step_matches_the_hand_computed_flow(void **unused) {
    (void)unused;
    /* Moving: v_ref = 0.1 m/s, a_ref = 0.5 m/s^2, j_ref = 5 m/s^3, 1 mm behind.
     * tanh(v/v_eps) = tanh(100) = 1 (to the last bit), its derivative 0:
     *   pL_ff = (m a + Bv v + F_C)/Ap = (5000 + 10000 + 1000)/1e-3 = 1.6e7 Pa
     *   d(pL_ff)/dt = (m j + Bv a)/Ap = (5e4 + 5e4)/1e-3 = 1e8 Pa/s -> C_L * 1e8 = 1e-4 m^3/s
     *   PI: kp e = 10 * 1e-3 = 0.01 m/s (integral 0)
     *   Ap (v + tau a + PI) = 1e-3 (0.1 + 0.001 + 0.01) = 1.11e-4 m^3/s
     *   pL = pL_ff + 1 bar: pL - pL_ff = 1e5 Pa lies within the band (1e6 Pa),
     *   so the first cycle takes no load: pL_load = 0, damping -Kad 1e5 = -1e-6 m^3/s
     *   QL = 1.11e-4 + 1e-4 - 1e-6 = 2.10e-4 m^3/s. */
    const svsdp_motion_params_t p = params();
    const svsdp_decoupler_params_t d = dec();
    svsdp_motion_state_t s;
    assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_OK);
    const svsdp_w2_t g = geometry(1.6e7 + 1.0e5);
    svsdp_motion_inputs_t in = still(1.0e-3);
    in.v_ref_mps = SVSDP_R(0.1);
    in.a_ref_mps2 = SVSDP_R(0.5);
    in.j_ref_mps3 = SVSDP_R(5.0);
    svsdp_motion_outputs_t o;
    svsdp_motion_step(&p, &d, &s, &g, &in, &o);
    assert_int_equal(o.flags, 0u);
    assert_close(o.ql_m3ps, 2.10e-4, RTOL * 2.2e-4);
    assert_close(o.error_m, 1.0e-3, 10.0 * CHECK_EPS);
    assert_close(o.kad_m3psPa, KAD_D, RTOL * KAD_D);
    assert_close(o.capacitance_m3pPa, CL_D, RTOL * CL_D);
    assert_close(o.pL_ff_Pa, 1.6e7, RTOL * 1.6e7);
    assert_close(o.pL_load_Pa, 0.0, 0.0);
    assert_close(o.correction_mps, 0.01, RTOL * 0.01);

    /* Accelerating from rest: v = 0, a = 0.5, j = 0; tanh(0) = 0 and its
     * derivative 1/v_eps:
     *   pL_ff = m a/Ap = 5e6 Pa
     *   d(pL_ff)/dt = (Bv a + F_C a/v_eps)/Ap = (5e4 + 5e5)/1e-3 = 5.5e8 Pa/s -> 5.5e-4 m^3/s
     *   Ap tau a = 1e-3 * 2e-3 * 0.5 = 1e-6 m^3/s; pL = pL_ff: no damping flow
     *   QL = 5.51e-4 m^3/s. */
    assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_OK);
    const svsdp_w2_t g2 = geometry(5.0e6);
    in = still(0.0);
    in.a_ref_mps2 = SVSDP_R(0.5);
    svsdp_motion_step(&p, &d, &s, &g2, &in, &o);
    assert_int_equal(o.flags, 0u);
    assert_close(o.pL_ff_Pa, 5.0e6, RTOL * 5.0e6);
    assert_close(o.ql_m3ps, 5.51e-4, RTOL * 5.6e-4);

    /* The drive-lag advance alone: no friction, a = 0.5, j = 0, pL = m a/Ap:
     * QL = Ap tau a = 1e-3 * 2e-3 * 0.5 = 1e-6 m^3/s. */
    svsdp_motion_params_t p0 = params();
    p0.viscous_friction_Nspm = p0.coulomb_friction_N = SVSDP_R(0.0);
    assert_int_equal(svsdp_motion_init(&p0, &s), SVSDP_OK);
    svsdp_motion_step(&p0, &d, &s, &g2, &in, &o);
    assert_int_equal(o.flags, 0u);
    assert_close(o.ql_m3ps, 1.0e-6, RTOL * 1.0e-6);
}

static void the_ql_limit_clamps_and_flags(void **unused) {
    (void)unused;
    /* the moving case above (QL = +-2.10e-4 m^3/s) with |QL| <= 1e-4 */
    svsdp_motion_params_t p = params();
    p.ql_max_m3ps = SVSDP_R(1.0e-4);
    const svsdp_decoupler_params_t d = dec();
    for (int sign = -1; sign <= 1; sign += 2) {
        svsdp_motion_state_t s;
        assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_OK);
        const svsdp_w2_t g = geometry(sign * (1.6e7 + 1.0e5));
        svsdp_motion_inputs_t in = still(sign * 1.0e-3);
        in.v_ref_mps = (svsdp_real)(sign * 0.1);
        in.a_ref_mps2 = (svsdp_real)(sign * 0.5);
        in.j_ref_mps3 = (svsdp_real)(sign * 5.0);
        svsdp_motion_outputs_t o;
        svsdp_motion_step(&p, &d, &s, &g, &in, &o);
        assert_close(o.ql_m3ps, sign * p.ql_max_m3ps, 0.0);
        assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
        assert_close(o.correction_mps, sign * 0.01, RTOL * 0.01); /* the PI itself is not limited */
        /* below the limit: no flag */
        in = still(0.0);
        const svsdp_w2_t g0 = geometry(0.0);
        svsdp_motion_step(&p, &d, &s, &g0, &in, &o);
        assert_true(svsdp_fabs(o.ql_m3ps) < p.ql_max_m3ps);
        assert_int_equal(o.flags, 0u);
    }
}

/* ---- the position PI ------------------------------------------------------ */

static void constant_error_integrates_by_the_hand_recursion(void **unused) {
    (void)unused;
    /* At standstill with pL = 0 only the PI acts: QL_k = Ap PI_k with
     * PI_k = kp e + kp/ti e dt k (pi.h: step k uses the k earlier
     * increments) = 0.01 + 2e-4 k m/s for e = 1 mm: it reaches the
     * 0.05 m/s limit at k = 200. */
    const svsdp_motion_params_t p = params();
    const svsdp_decoupler_params_t d = dec();
    svsdp_motion_state_t s;
    assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_OK);
    const svsdp_w2_t g = geometry(0.0);
    const svsdp_motion_inputs_t in = still(1.0e-3);
    svsdp_motion_outputs_t o;
    for (int k = 0; k < 150; ++k) {
        svsdp_motion_step(&p, &d, &s, &g, &in, &o);
        const double pi_k = 0.01 + 2.0e-4 * k;
        assert_close(o.correction_mps, pi_k, RTOL * 0.05);
        assert_close(o.ql_m3ps, AP_D * pi_k, RTOL * AP_D * 0.05);
        assert_close(o.pL_load_Pa, 0.0, 0.0);
        assert_int_equal(o.flags, 0u);
    }
    /* and it stops at the limit, flagged */
    for (int k = 150; k < 260; ++k) {
        svsdp_motion_step(&p, &d, &s, &g, &in, &o);
        assert_true(o.correction_mps <= (svsdp_real)VMAX_D);
    }
    assert_close(o.correction_mps, (svsdp_real)VMAX_D, 0.0);
    assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
}

static void saturated_pi_does_not_wind_up(void **unused) {
    (void)unused;
    const svsdp_motion_params_t p = params();
    const svsdp_decoupler_params_t d = dec();
    svsdp_motion_state_t s;
    assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_OK);
    const svsdp_w2_t g = geometry(0.0);
    svsdp_motion_outputs_t o;
    /* 10 steps at e = 1 mm: integral 10 * 2e-4 = 2e-3 m/s */
    svsdp_motion_inputs_t in = still(1.0e-3);
    for (int k = 0; k < 10; ++k) {
        svsdp_motion_step(&p, &d, &s, &g, &in, &o);
    }
    /* 10 s at e = 100 mm: kp e = 1 m/s > 0.05, clamped; the integral stays 2e-3
     * (a free integrator would gain 1000 * 20 * 0.1 * 0.01 = 20 m/s) */
    in = still(0.1);
    for (int k = 0; k < 1000; ++k) {
        svsdp_motion_step(&p, &d, &s, &g, &in, &o);
        assert_close(o.correction_mps, (svsdp_real)VMAX_D, 0.0);
        assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
    }
    /* e = -1 mm: out = kp e + I = -0.01 + 0.002 at once */
    in = still(-1.0e-3);
    svsdp_motion_step(&p, &d, &s, &g, &in, &o);
    assert_close(o.correction_mps, -8.0e-3, RTOL * 0.05);
    assert_int_equal(o.flags, 0u);
}

static void pi_hold_stops_the_integrator_in_the_held_direction(void **unused) {
    (void)unused;
    const svsdp_motion_params_t p = params();
    const svsdp_decoupler_params_t d = dec();
    svsdp_motion_state_t s;
    assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_OK);
    const svsdp_w2_t g = geometry(0.0);
    svsdp_motion_outputs_t o;
    svsdp_motion_inputs_t in = still(1.0e-3);
    svsdp_motion_step(&p, &d, &s, &g, &in, &o); /* PI 0.01, integral 2e-4 */
    assert_close(o.correction_mps, 0.01, RTOL * 0.05);
    /* +1: a bound downstream holds QL up: the PI output may not grow (it
     * would be 0.01 + 2e-4), it stays at 0.01, flagged, and the integral
     * stays at 2e-4 */
    in.pi_hold = 1;
    for (int k = 0; k < 100; ++k) {
        svsdp_motion_step(&p, &d, &s, &g, &in, &o);
        assert_close(o.correction_mps, 0.01, RTOL * 0.05);
        assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
    }
    /* released: 0.01 + 2e-4, then + 2e-4 per step as before */
    in.pi_hold = 0;
    svsdp_motion_step(&p, &d, &s, &g, &in, &o);
    assert_close(o.correction_mps, 0.0102, RTOL * 0.05);
    assert_int_equal(o.flags, 0u);
    svsdp_motion_step(&p, &d, &s, &g, &in, &o);
    assert_close(o.correction_mps, 0.0104, RTOL * 0.05);
    /* -1 (may not shrink) does not hold it back while it grows */
    in.pi_hold = -1;
    svsdp_motion_step(&p, &d, &s, &g, &in, &o);
    assert_close(o.correction_mps, 0.0106, RTOL * 0.05);
    assert_int_equal(o.flags, 0u);
    /* ... but holds it when the error reverses (kp e + I would be -0.01 + 0.0008) */
    in = still(-1.0e-3);
    in.pi_hold = -1;
    svsdp_motion_step(&p, &d, &s, &g, &in, &o);
    assert_close(o.correction_mps, 0.0106, RTOL * 0.05);
    assert_int_equal(o.flags, SVSDP_FLAG_SATURATED);
}

/* ---- the static load estimate ----------------------------------------------- */

static void first_cycle_takes_the_load_beyond_the_band(void **unused) {
    (void)unused;
    /* weight = clamp((|pL - pL_ff| - band)/band, 0, 1), pL_load = weight (pL - pL_ff),
     * band = 1e6 Pa; at standstill pL_ff = 0 */
    const svsdp_motion_params_t p = params();
    const svsdp_decoupler_params_t d = dec();
    static const struct {
        double pL, load;
    } cases[] = {
        {0.5e6, 0.0},            /* within the band: stiction, not a load */
        {1.0e6, 0.0},            /* at its edge */
        {1.5e6, 0.5 * 1.5e6},    /* halfway: weight 0.5 */
        {2.0e6, 2.0e6},          /* twice the band: all of it */
        {6.4e6, 6.4e6},          /* 64 bar, a 20 kN-like load */
        {-1.5e6, -0.5 * 1.5e6},  /* pulling */
        {-3.0e6, -3.0e6},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        svsdp_motion_state_t s;
        assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_OK);
        const svsdp_w2_t g = geometry(cases[i].pL);
        const svsdp_motion_inputs_t in = still(0.0);
        svsdp_motion_outputs_t o;
        svsdp_motion_step(&p, &d, &s, &g, &in, &o);
        assert_close(o.pL_load_Pa, cases[i].load, RTOL * 6.4e6);
        /* the damping acts on the rest: QL = -Kad (pL - pL_load) */
        assert_close(o.ql_m3ps, -KAD_D * (cases[i].pL - cases[i].load), RTOL * KAD_D * 6.4e6);
        assert_int_equal(s.load_known, 1);
    }
    /* without Coulomb friction there is no band: all of it from the first cycle */
    svsdp_motion_params_t p0 = params();
    p0.coulomb_friction_N = SVSDP_R(0.0);
    svsdp_motion_state_t s;
    assert_int_equal(svsdp_motion_init(&p0, &s), SVSDP_OK);
    const svsdp_w2_t g = geometry(0.3e6);
    const svsdp_motion_inputs_t in = still(0.0);
    svsdp_motion_outputs_t o;
    svsdp_motion_step(&p0, &d, &s, &g, &in, &o);
    assert_close(o.pL_load_Pa, 0.3e6, RTOL * 0.3e6);
}

static void load_is_learnt_while_moving(void **unused) {
    (void)unused;
    /* Moving at v = 0.05 m/s: pL_ff = (Bv v + F_C tanh(50))/Ap = (5000 + 1000)/1e-3
     * = 6e6 Pa. The first cycle sees pL - pL_ff = 5e6 (beyond 2 band: all of
     * it); then the load steps to 6e6 and the estimate follows the low-pass
     * load += dt/(tau_load + dt) (target - load) = 0.1 (6e6 - load):
     * load_k = 6e6 - 1e6 0.9^k: 5.1e6, 5.19e6, 5.271e6, ... */
    const svsdp_motion_params_t p = params();
    const svsdp_decoupler_params_t d = dec();
    svsdp_motion_state_t s;
    assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_OK);
    svsdp_motion_inputs_t in = still(0.0);
    in.v_ref_mps = SVSDP_R(0.05);
    svsdp_motion_outputs_t o;
    const svsdp_w2_t g5 = geometry(6.0e6 + 5.0e6);
    svsdp_motion_step(&p, &d, &s, &g5, &in, &o);
    assert_close(o.pL_ff_Pa, 6.0e6, RTOL * 6.0e6);
    assert_close(o.pL_load_Pa, 5.0e6, RTOL * 1.2e7);
    const svsdp_w2_t g6 = geometry(6.0e6 + 6.0e6);
    const double hand[] = {5.1e6, 5.19e6, 5.271e6};
    for (int k = 1; k <= 100; ++k) {
        svsdp_motion_step(&p, &d, &s, &g6, &in, &o);
        const double expected = 6.0e6 - 1.0e6 * pow(0.9, k);
        if (k <= 3) {
            assert_close(expected, hand[k - 1], 1.0e-6);
        }
        assert_close(o.pL_load_Pa, expected, RTOL * 1.2e7);
        /* QL = Ap v - Kad (pL - pL_ff - pL_load) (a = j = 0, no position error) */
        assert_close(o.ql_m3ps, AP_D * 0.05 - KAD_D * (6.0e6 - expected), RTOL * 1.0e-4);
    }
}

static void at_standstill_the_load_moves_only_into_the_band(void **unused) {
    (void)unused;
    const svsdp_motion_params_t p = params();
    const svsdp_decoupler_params_t d = dec();
    svsdp_motion_state_t s;
    assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_OK);
    const svsdp_motion_inputs_t in = still(0.0);
    svsdp_motion_outputs_t o;
    const svsdp_w2_t g0 = geometry(0.0);
    svsdp_motion_step(&p, &d, &s, &g0, &in, &o); /* first cycle: no load */
    assert_close(o.pL_load_Pa, 0.0, 0.0);
    /* 8 bar, within the band of 10 bar about the estimate 0: stiction can
     * hold it, the estimate does not move at all */
    const svsdp_w2_t g8 = geometry(0.8e6);
    for (int k = 0; k < 200; ++k) {
        svsdp_motion_step(&p, &d, &s, &g8, &in, &o);
        assert_close(o.pL_load_Pa, 0.0, 0.0);
    }
    /* 15 bar: the estimate must lie within [5, 25] bar, it moves to the
     * nearer edge 5 bar (not to 15): load_k = 0.5e6 (1 - 0.9^k) */
    const svsdp_w2_t g15 = geometry(1.5e6);
    for (int k = 1; k <= 400; ++k) {
        svsdp_motion_step(&p, &d, &s, &g15, &in, &o);
        assert_close(o.pL_load_Pa, 0.5e6 * (1.0 - pow(0.9, k)), RTOL * 1.5e6);
    }
    /* -15 bar: from 5 bar into [-25, -5] bar, again to the nearer edge */
    const svsdp_w2_t gm15 = geometry(-1.5e6);
    for (int k = 0; k < 400; ++k) {
        svsdp_motion_step(&p, &d, &s, &gm15, &in, &o);
    }
    assert_close(o.pL_load_Pa, -0.5e6, RTOL * 1.5e6);
    /* moving (a = 0.001 m/s^2 only: pL_ff = m a/Ap = 1e4 Pa) it is learnt in full */
    svsdp_motion_inputs_t moving = in;
    moving.a_ref_mps2 = SVSDP_R(1.0e-3);
    const svsdp_w2_t gm = geometry(-1.5e6 + 1.0e4);
    for (int k = 0; k < 400; ++k) {
        svsdp_motion_step(&p, &d, &s, &gm, &moving, &o);
    }
    assert_close(o.pL_load_Pa, -1.5e6, RTOL * 1.5e6);
}

/* ---- invalid input -------------------------------------------------------- */

static void invalid_input_holds_and_flags(void **unused) {
    (void)unused;
    const svsdp_motion_params_t p = params();
    const svsdp_decoupler_params_t d = dec();
    svsdp_motion_state_t s;
    assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_OK);
    const svsdp_w2_t good_g = geometry(3.0e6);
    const svsdp_motion_inputs_t good = still(1.0e-3);
    svsdp_motion_outputs_t o;
    for (int k = 0; k < 5; ++k) {
        svsdp_motion_step(&p, &d, &s, &good_g, &good, &o);
    }
    const svsdp_real ql = o.ql_m3ps, corr = o.correction_mps, load = o.pL_load_Pa;
    assert_true(ql != SVSDP_R(0.0) && corr != SVSDP_R(0.0) && load != SVSDP_R(0.0));
    const svsdp_real bad[] = {(svsdp_real)NAN, (svsdp_real)INFINITY, (svsdp_real)-INFINITY};
    for (int field = 0; field < 6 + 7 + 2; ++field) {
        for (size_t b = 0; b < sizeof bad / sizeof bad[0]; ++b) {
            svsdp_w2_t g = good_g;
            svsdp_motion_inputs_t in = good;
            svsdp_real *in_fields[] = {&in.x_ref_m, &in.v_ref_mps, &in.a_ref_mps2, &in.j_ref_mps3, &in.x_m, &in.dt_s};
            svsdp_real *g_fields[] = {&g.x_m, &g.volume_a_m3, &g.volume_b_m3, &g.alpha, &g.h, &g.pL_Pa, &g.pH_Pa};
            if (field < 6) {
                *in_fields[field] = bad[b];
            } else if (field < 13) {
                *g_fields[field - 6] = bad[b];
            } else {
                in.dt_s = field == 13 ? SVSDP_R(0.0) : SVSDP_R(-0.01);
            }
            svsdp_motion_state_t before;
            memcpy(&before, &s, sizeof s);
            memset(&o, 0x5a, sizeof o);
            svsdp_motion_step(&p, &d, &s, &g, &in, &o);
            assert_int_equal(o.flags, SVSDP_FLAG_INPUT_INVALID);
            assert_close(o.ql_m3ps, ql, 0.0);
            assert_close(o.correction_mps, corr, 0.0);
            assert_close(o.pL_load_Pa, load, 0.0);
            assert_close(o.error_m, 0.0, 0.0);
            assert_close(o.kad_m3psPa, 0.0, 0.0);
            assert_close(o.capacitance_m3pPa, 0.0, 0.0);
            assert_close(o.pL_ff_Pa, 0.0, 0.0);
            assert_int_equal(memcmp(&before, &s, sizeof s), 0);
        }
    }
    /* huge finite values whose difference overflows */
    svsdp_motion_inputs_t in = good;
    in.x_ref_m = SVSDP_R(0.9) * REAL_MAX;
    in.x_m = -in.x_ref_m;
    svsdp_motion_state_t before;
    memcpy(&before, &s, sizeof s);
    svsdp_motion_step(&p, &d, &s, &good_g, &in, &o);
    assert_int_equal(o.flags, SVSDP_FLAG_INPUT_INVALID);
    assert_close(o.ql_m3ps, ql, 0.0);
    assert_int_equal(memcmp(&before, &s, sizeof s), 0);
    /* an invalid first cycle does not set the load */
    assert_int_equal(svsdp_motion_init(&p, &s), SVSDP_OK);
    in = good;
    in.dt_s = (svsdp_real)NAN;
    svsdp_motion_step(&p, &d, &s, &good_g, &in, &o);
    assert_int_equal(s.load_known, 0);
    assert_close(o.ql_m3ps, 0.0, 0.0);
    svsdp_motion_step(&p, &d, &s, &good_g, &good, &o);
    assert_close(o.pL_load_Pa, 3.0e6, RTOL * 3.0e6); /* beyond 2 band: in full */
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(init_refuses_each_invalid_parameter),
        cmocka_unit_test(schedule_matches_hand_values),
        cmocka_unit_test(schedule_gives_the_damping_target_at_every_position),
        cmocka_unit_test(first_step_matches_the_hand_computed_flow),
        cmocka_unit_test(the_ql_limit_clamps_and_flags),
        cmocka_unit_test(constant_error_integrates_by_the_hand_recursion),
        cmocka_unit_test(saturated_pi_does_not_wind_up),
        cmocka_unit_test(pi_hold_stops_the_integrator_in_the_held_direction),
        cmocka_unit_test(first_cycle_takes_the_load_beyond_the_band),
        cmocka_unit_test(load_is_learnt_while_moving),
        cmocka_unit_test(at_standstill_the_load_moves_only_into_the_band),
        cmocka_unit_test(invalid_input_holds_and_flags),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
