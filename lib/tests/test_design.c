/* Controller design (svsdp/design.h) from the bench model: the gains against
 * closed forms evaluated here in double, the figures docs/control.md and
 * docs/parameters.md quote, the trends with the targets, and the refusal of
 * each invalid model field.
 *
 * The model is configs/plant.yaml's nominal set (cylinder: D 0.063 m,
 * d 0.035 m, L 0.700 m, VA0 0.36e-3, VB0 0.54e-3 m^3; mechanics: m 658 kg,
 * F_C 1740.8 N, Bv 6480 N s/m; fluid: beta_F 7.5e8 Pa, eps 0.007, kappa 1.4,
 * p_atm 1.013e5 Pa, p_T 1e5 Pa; pumps: K1w 2.546e-6, K2w 1.751e-6, K3w
 * 2.228e-6 m^3/rad, leakage 1.0e-12 and 0.69e-12 m^3/(s Pa); valve: K_v
 * 1.44e-7 m^3/(s Pa^0.5), the opening table, 133.3 rad/s, damping 1.0;
 * drive: 314.2 rad/s limit, 753.98 rad/s, damping 0.5; load_hold none,
 * valve_time_constant 0.03 s), the targets configs/controller.yaml's
 * (lib/tests/bench_model.h). */
#include <string.h>

#include "bench_model.h" /* the model and targets below: configs/plant.yaml, controller.yaml */
#include "check.h"
#include "svsdp/design.h"

#define PI_D 3.14159265358979323846
#define D_PISTON 0.063
#define D_ROD 0.035
#define STROKE_D 0.7
#define VA0_D 0.36e-3
#define VB0_D 0.54e-3
#define MASS_D 658.0
#define BV_D 6480.0
#define K1_D 2.546e-6
#define K3_D 2.228e-6
#define W_MAX_D 314.2
#define AP_D (PI_D / 4.0 * D_PISTON * D_PISTON)
#define AR_D (AP_D - PI_D / 4.0 * D_ROD * D_ROD)
#define ALPHA_D (AR_D / AP_D)
#define SCAN 64 /* design.h: a scan of 64 positions */

/* Relative tolerance of the design's chain (pow, sqrt, a scan) in the build's real type. */
#define DTOL (2000.0 * CHECK_EPS)

/* docs/plant-model.md, "Component laws": the entrained-air bulk modulus
 * beta(p) = 1/(1/beta_F + 1/(((1-eps)/eps (pabs/p_atm)^(1/kappa) + 1) kappa pabs)). */
static double beta_ref(double p_Pa) {
    const double patm = 1.013e5, eps = 0.007, kappa = 1.4, beta_f = 7.5e8;
    const double pabs = p_Pa + patm;
    const double air = ((1.0 - eps) / eps * pow(pabs / patm, 1.0 / kappa) + 1.0) * kappa * pabs;
    return 1.0 / (1.0 / beta_f + 1.0 / air);
}

/* The hydraulic stiffness over the mass: omega_h^2 = Ap^2/(m C_L) with
 * C_L = H VA/(beta (alpha + H)), H = VB/(alpha VA), is
 * beta (Ap^2/VA + Ar^2/VB)/m (H VA/(alpha + H) = VA VB/(alpha^2 VA + VB)). */
static double omega_h(double beta, double x) {
    const double va = VA0_D + x * AP_D, vb = VB0_D + (STROKE_D - x) * AR_D;
    return sqrt(beta * (AP_D * AP_D / va + AR_D * AR_D / vb) / MASS_D);
}

static double h_at(double x) {
    return (VB0_D + (STROKE_D - x) * AR_D) / (ALPHA_D * (VA0_D + x * AP_D));
}

static void design_bench(svsdp_controller_params_t *p, svsdp_design_report_t *r) {
    svsdp_design_model_t m;
    svsdp_design_targets_t t;
    bench_model(&m, &t);
    assert_int_equal(svsdp_design(&m, &t, p, r), SVSDP_OK);
}

static void bulk_modulus_follows_the_entrained_air_model(void **unused) {
    (void)unused;
    svsdp_design_model_t m;
    svsdp_design_targets_t t;
    bench_model(&m, &t);
    /* docs/parameters.md: 20 MPa at 0 bar, 462 at 10, 678 at 30, 735 MPa at 80 bar */
    static const double quoted[][2] = {{0.0, 20.0e6}, {10.0e5, 462.0e6}, {30.0e5, 678.0e6}, {80.0e5, 735.0e6}};
    for (int i = 0; i < 4; ++i) {
        const double b = (double)svsdp_design_bulk_modulus(&m, (svsdp_real)quoted[i][0]);
        assert_close(b, beta_ref(quoted[i][0]), DTOL * b);
        assert_close(b, quoted[i][1], 0.5e6); /* the docs round to 1 MPa */
    }
    /* it rises with the pressure towards beta_F */
    svsdp_real last = SVSDP_R(0.0);
    for (double p = 0.0; p <= 300.0e5; p += 10.0e5) {
        const svsdp_real b = svsdp_design_bulk_modulus(&m, (svsdp_real)p);
        assert_true(b > last);
        assert_true(b < m.bulk_modulus_oil_Pa);
        last = b;
    }
}

static void slowest_hydraulic_mode_matches_the_closed_form(void **unused) {
    (void)unused;
    svsdp_controller_params_t p;
    svsdp_design_report_t r;
    design_bench(&p, &r);
    const double beta = beta_ref(30.0e5);
    assert_close(r.bulk_modulus_Pa, beta, DTOL * beta);
    assert_close(p.motion.bulk_modulus_Pa, beta, DTOL * beta);
    assert_close(p.level.bulk_modulus_Pa, beta, DTOL * beta);
    /* the same 64-point grid, closed form */
    double w_grid = INFINITY, x_grid = 0.0;
    for (int i = 0; i < SCAN; ++i) {
        const double x = STROKE_D * i / (SCAN - 1.0), w = omega_h(beta, x);
        if (w < w_grid) {
            w_grid = w, x_grid = x;
        }
    }
    assert_close(r.omega_h_min_radps, w_grid, DTOL * w_grid);
    assert_close(r.x_slowest_m, x_grid, DTOL);
    assert_close(r.h_slowest, h_at(x_grid), DTOL * 2.0);
    /* the continuous minimum: d/dx (Ap^2/VA + Ar^2/VB) = 0 at VB/VA =
     * alpha^(3/2), i.e. H = sqrt(alpha) (design.h), at
     * x* = (VB0 + L Ar - alpha^1.5 VA0)/(Ar + alpha^1.5 Ap) */
    const double a15 = pow(ALPHA_D, 1.5);
    const double x_star = (VB0_D + STROKE_D * AR_D - a15 * VA0_D) / (AR_D + a15 * AP_D);
    assert_close(h_at(x_star), sqrt(ALPHA_D), 1e-12);
    assert_close(r.x_slowest_m, x_star, STROKE_D / (SCAN - 1.0)); /* within one grid step */
    assert_true(r.omega_h_min_radps >= (svsdp_real)(omega_h(beta, x_star) * (1.0 - DTOL)));
    assert_close(r.omega_h_min_radps, omega_h(beta, x_star), 1e-3 * omega_h(beta, x_star));
    /* docs/control.md: 100.6 rad/s (16.0 Hz) at x = 0.467 m, H = 0.831 */
    assert_close(r.omega_h_min_radps, 100.6, 0.05);
    assert_close((double)r.omega_h_min_radps / (2.0 * PI_D), 16.0, 0.05);
    assert_close(r.x_slowest_m, 0.467, 0.0005);
    assert_close(r.h_slowest, 0.831, 0.0005);
}

static void motion_gains_follow_the_crossover_rule(void **unused) {
    (void)unused;
    svsdp_controller_params_t p;
    svsdp_design_report_t r;
    design_bench(&p, &r);
    const double w = (double)r.omega_h_min_radps;
    /* crossover 0.35 omega_h,min, corner a factor 4 below: ti = 4/kp */
    assert_close(p.motion.position_pi.kp, 0.35 * w, DTOL * w);
    assert_close(p.motion.position_pi.ti_s, 4.0 / (0.35 * w), DTOL);
    assert_close(r.position_kp_ps, p.motion.position_pi.kp, 0.0);
    assert_close(r.position_ti_s, p.motion.position_pi.ti_s, 0.0);
    /* the static load estimate at the integrator's pace (docs/control.md: 0.11 s) */
    assert_close(p.motion.load_time_constant_s, p.motion.position_pi.ti_s, 0.0);
    assert_close(p.motion.load_time_constant_s, 0.11, 0.005);
    assert_close(p.motion.position_pi.kp, 35.0, 0.5); /* docs/control.md: 35 1/s */
    /* tau = 2 zeta_d/omega_d = 2 * 0.5/753.98 = 1.326 ms (docs: 1.3 ms) */
    assert_close(p.motion.drive_lag_s, 1.0 / 753.98, DTOL * 1e-3);
    assert_close(p.supervisor.drive_lag_s, p.motion.drive_lag_s, 0.0);
    /* the estimates copied: m, Bv, F_C, v_eps, zeta */
    assert_close(p.motion.moving_mass_kg, MASS_D, 0.0);
    assert_close(p.motion.viscous_friction_Nspm, BV_D, 0.0);
    assert_close(p.motion.coulomb_friction_N, SVSDP_R(1740.8), 0.0);
    assert_close(p.motion.friction_velocity_mps, SVSDP_R(0.5e-3), 0.0);
    assert_close(p.motion.damping_ratio, SVSDP_R(0.7), 0.0);
    /* Kad at the slowest position gives the load-pressure loop
     * s^2 + (b + y) s + (w^2 + b y), y = Kad/C_L, b = Bv/m, the damping 0.7 */
    const double h = (double)r.h_slowest, x = (double)r.x_slowest_m;
    const double c_l = h * (VA0_D + x * AP_D) / ((double)r.bulk_modulus_Pa * (ALPHA_D + h));
    const double y = (double)r.kad_slowest_m3psPa / c_l, b = BV_D / MASS_D;
    assert_close((b + y) / (2.0 * sqrt(w * w + b * y)), 0.7, DTOL);
}

static void flow_limit_is_the_weaker_direction_at_full_speed(void **unused) {
    (void)unused;
    svsdp_controller_params_t p;
    svsdp_design_report_t r;
    design_bench(&p, &r);
    /* QL per rad/s in the negative direction (P2 idle): from wm = (alpha + H)/(H Lambda) QL
     * with Lambda = K1w + K3w/H, QL/wm = (H K1w + K3w)/(alpha + H). Its H
     * derivative (K1w alpha - K3w)/(alpha + H)^2 is < 0 by the match
     * condition K3w > K1w alpha, so the least is at the largest H: x = 0. */
    const double h0 = h_at(0.0);
    const double ql_max = (h0 * K1_D + K3_D) / (ALPHA_D + h0) * W_MAX_D;
    assert_close(r.ql_max_m3ps, ql_max, DTOL * ql_max);
    assert_close(p.motion.ql_max_m3ps, ql_max, DTOL * ql_max);
    assert_close(ql_max, 8.2e-4, 0.05e-4); /* docs/control.md: the load-flow limit 8.2e-4 m^3/s */
    /* the PI's velocity correction within the same flow */
    assert_close(p.motion.position_pi.out_max, ql_max / AP_D, DTOL * ql_max / AP_D);
    assert_close(p.motion.position_pi.out_min, -ql_max / AP_D, DTOL * ql_max / AP_D);
    assert_close(p.level.pi.out_max, 4.0 * ql_max, DTOL * ql_max);
    assert_close(p.level.pi.out_min, -4.0 * ql_max, DTOL * ql_max);
}

static void level_gains_follow_the_valve_bandwidth(void **unused) {
    (void)unused;
    svsdp_controller_params_t p;
    svsdp_design_report_t r;
    design_bench(&p, &r);
    /* crossover 0.08 omega_valve = 10.664 rad/s (docs: 10.7), corner a factor 5
     * below: ti = 5/10.664 s; filter at 0.75 omega_valve = 99.975 rad/s, 0.7 */
    assert_close(p.level.crossover_radps, 0.08 * 133.3, DTOL * 10.7);
    assert_close(p.level.crossover_radps, 10.7, 0.05);
    assert_close(p.level.pi.ti_s, 5.0 / (0.08 * 133.3), DTOL);
    assert_close(p.level.pi.kp, 1.0, 0.0); /* the schedule carries the gain (level.h) */
    assert_close(p.level.filter.wn_radps, 0.75 * 133.3, DTOL * 100.0);
    assert_close(p.level.filter.zeta, SVSDP_R(0.7), 0.0);
    assert_close(p.level.pset_Pa, SVSDP_R(30.0e5), 0.0);
    assert_close(r.level_crossover_radps, p.level.crossover_radps, 0.0);
    assert_close(r.level_ti_s, p.level.pi.ti_s, 0.0);
    /* The loop pH/QH = 1/(C_H s) with the scheduled PI, C_H wc (1 + 1/(ti s)):
     * |L(j w)| = (wc/w) sqrt(1 + 1/(w ti)^2), at every position. With ti wc = 5
     * it crosses 1 at u = w/wc, u^4 = u^2 + 1/25: u^2 = (1 + sqrt(1 + 4/25))/2,
     * 1.9 % above wc; the PI's phase there is -atan(1/(5 u)) = -11.1 deg. */
    const double wc = (double)p.level.crossover_radps, ti = (double)p.level.pi.ti_s;
    const double u = sqrt((1.0 + sqrt(1.0 + 4.0 / 25.0)) / 2.0);
    const double w = u * wc;
    assert_close(1.0 / u * sqrt(1.0 + 1.0 / (w * ti * w * ti)), 1.0, DTOL);
    assert_close(atan(1.0 / (w * ti)) * 180.0 / PI_D, 11.1, 0.05);
}

static void the_rest_is_copied_or_derived_as_documented(void **unused) {
    (void)unused;
    svsdp_controller_params_t p;
    design_bench(&p, NULL); /* the report is optional */
    assert_close(p.decoupler.area_a_m2, AP_D, DTOL * AP_D);
    assert_close(p.decoupler.area_b_m2, AR_D, DTOL * AP_D);
    assert_close(p.trajectory.x_min_m, SVSDP_R(0.02), 0.0);
    assert_close(p.trajectory.x_max_m, 0.68, DTOL);
    assert_close(p.supervisor.speed_max_radps, 1.1 * W_MAX_D, DTOL * W_MAX_D);
    assert_close(p.hold_valve_settle_s, 0.15, DTOL); /* five valve time constants */
    assert_close(p.speed_limit_radps, (svsdp_real)W_MAX_D, 0.0);
    assert_int_equal(p.load_hold_concept, SVSDP_HOLD_NONE);
    svsdp_controller_state_t s;
    assert_int_equal(svsdp_controller_init(&p, &s, SVSDP_R(0.35)), SVSDP_OK);
}

/* ---- trends ---------------------------------------------------------------- */

typedef enum {
    KP,
    TI,
    LEVEL_WC,
    LEVEL_TI,
    FILTER_WN,
    KAD,
    QL_MAX
} quantity_t;

static double quantity(const svsdp_controller_params_t *p, const svsdp_design_report_t *r, quantity_t q) {
    switch (q) {
    case KP: return (double)p->motion.position_pi.kp;
    case TI: return (double)p->motion.position_pi.ti_s;
    case LEVEL_WC: return (double)p->level.crossover_radps;
    case LEVEL_TI: return (double)p->level.pi.ti_s;
    case FILTER_WN: return (double)p->level.filter.wn_radps;
    case KAD: return (double)r->kad_slowest_m3psPa;
    case QL_MAX: return (double)r->ql_max_m3ps;
    }
    return NAN;
}

static void larger_targets_give_larger_gains(void **unused) {
    (void)unused;
    /* change: a model or target field scaled by 1.5; q: a result; sign: +1
     * it must grow, -1 shrink, 0 stay */
    static const struct {
        const char *what;
        int in_model;
        size_t offset;
        quantity_t q;
        int sign;
    } cases[] = {
        {"motion crossover -> kp", 0, offsetof(svsdp_design_targets_t, motion_crossover_ratio), KP, 1},
        {"motion crossover -> ti", 0, offsetof(svsdp_design_targets_t, motion_crossover_ratio), TI, -1},
        {"motion crossover -> level", 0, offsetof(svsdp_design_targets_t, motion_crossover_ratio), LEVEL_WC, 0},
        {"motion corner -> ti", 0, offsetof(svsdp_design_targets_t, motion_corner_ratio), TI, 1},
        {"motion corner -> kp", 0, offsetof(svsdp_design_targets_t, motion_corner_ratio), KP, 0},
        {"level crossover -> wc", 0, offsetof(svsdp_design_targets_t, level_crossover_ratio), LEVEL_WC, 1},
        {"level crossover -> ti", 0, offsetof(svsdp_design_targets_t, level_crossover_ratio), LEVEL_TI, -1},
        {"level crossover -> kp", 0, offsetof(svsdp_design_targets_t, level_crossover_ratio), KP, 0},
        {"motion damping -> Kad", 0, offsetof(svsdp_design_targets_t, motion_damping), KAD, 1},
        {"valve bandwidth -> wc", 1, offsetof(svsdp_design_model_t, valve_natural_frequency_radps), LEVEL_WC, 1},
        {"valve bandwidth -> filter", 1, offsetof(svsdp_design_model_t, valve_natural_frequency_radps), FILTER_WN, 1},
        {"oil stiffness -> kp", 1, offsetof(svsdp_design_model_t, bulk_modulus_oil_Pa), KP, 1},
        {"mass -> kp", 1, offsetof(svsdp_design_model_t, moving_mass_kg), KP, -1},
        {"piston -> kp", 1, offsetof(svsdp_design_model_t, piston_diameter_m), KP, 1},
        {"drive speed -> QL max", 1, offsetof(svsdp_design_model_t, drive_speed_limit_radps), QL_MAX, 1},
        {"pset -> kp (stiffer oil)", 0, offsetof(svsdp_design_targets_t, pset_Pa), KP, 1},
    };
    svsdp_controller_params_t p0, p1;
    svsdp_design_report_t r0, r1;
    design_bench(&p0, &r0);
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        svsdp_design_model_t m;
        svsdp_design_targets_t t;
        bench_model(&m, &t);
        char *base = cases[i].in_model ? (char *)&m : (char *)&t;
        svsdp_real *field = (svsdp_real *)(void *)(base + cases[i].offset);
        *field *= SVSDP_R(1.5);
        if (svsdp_design(&m, &t, &p1, &r1) != SVSDP_OK) {
            print_error("%s: the design refused the scaled value\n", cases[i].what);
            _fail(__FILE__, __LINE__);
        }
        const double a = quantity(&p0, &r0, cases[i].q), b = quantity(&p1, &r1, cases[i].q);
        const int ok = cases[i].sign > 0 ? b > a * (1.0 + 1e-3)
                       : cases[i].sign < 0 ? b < a * (1.0 - 1e-3)
                                           : fabs(b - a) <= DTOL * fabs(a);
        if (!ok) {
            print_error("%s: %.6g -> %.6g, expected sign %d\n", cases[i].what, a, b, cases[i].sign);
            _fail(__FILE__, __LINE__);
        }
    }
    /* the crossover rule is linear: 1.5 x the ratio, 1.5 x the gains */
    svsdp_design_model_t m;
    svsdp_design_targets_t t;
    bench_model(&m, &t);
    t.motion_crossover_ratio *= SVSDP_R(1.5);
    t.level_crossover_ratio *= SVSDP_R(1.5);
    assert_int_equal(svsdp_design(&m, &t, &p1, &r1), SVSDP_OK);
    assert_close(p1.motion.position_pi.kp, 1.5 * (double)p0.motion.position_pi.kp, DTOL * 60.0);
    assert_close(p1.level.crossover_radps, 1.5 * (double)p0.level.crossover_radps, DTOL * 20.0);
}

/* ---- refusals ---------------------------------------------------------------- */

#define MODEL_FIELD(name) offsetof(svsdp_design_model_t, name), #name

typedef enum { POSITIVE, NON_NEGATIVE, FINITE } rule_t;

static void refuses_each_invalid_model_field(void **unused) {
    (void)unused;
    static const struct {
        size_t offset;
        const char *name;
        rule_t rule;
    } fields[] = {
        {MODEL_FIELD(piston_diameter_m), POSITIVE},
        {MODEL_FIELD(rod_diameter_m), POSITIVE},
        {MODEL_FIELD(stroke_m), POSITIVE},
        {MODEL_FIELD(dead_volume_a_m3), POSITIVE},
        {MODEL_FIELD(dead_volume_b_m3), POSITIVE},
        {MODEL_FIELD(moving_mass_kg), POSITIVE},
        {MODEL_FIELD(viscous_friction_Nspm), NON_NEGATIVE},
        {MODEL_FIELD(coulomb_friction_N), NON_NEGATIVE},
        {MODEL_FIELD(bulk_modulus_oil_Pa), POSITIVE},
        {MODEL_FIELD(air_fraction), POSITIVE},
        {MODEL_FIELD(polytropic_index), POSITIVE},
        {MODEL_FIELD(atmospheric_pressure_Pa), POSITIVE},
        {MODEL_FIELD(tank_pressure_Pa), FINITE},
        {MODEL_FIELD(p1_displacement_m3prad), POSITIVE},
        {MODEL_FIELD(p2_displacement_m3prad), POSITIVE},
        {MODEL_FIELD(p3_displacement_m3prad), POSITIVE},
        {MODEL_FIELD(p1_leakage_m3psPa), NON_NEGATIVE},
        {MODEL_FIELD(p2_leakage_m3psPa), NON_NEGATIVE},
        {MODEL_FIELD(valve_flow_coefficient), POSITIVE},
        {MODEL_FIELD(valve_natural_frequency_radps), POSITIVE},
        {MODEL_FIELD(valve_damping), POSITIVE},
        {MODEL_FIELD(drive_natural_frequency_radps), POSITIVE},
        {MODEL_FIELD(drive_damping), POSITIVE},
        {MODEL_FIELD(drive_speed_limit_radps), POSITIVE},
        {MODEL_FIELD(hold_valve_time_constant_s), POSITIVE},
    };
    svsdp_controller_params_t p;
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; ++i) {
        const double always_bad[] = {NAN, INFINITY, -INFINITY};
        const double sign_bad[] = {0.0, -1.0e-9};
        for (int k = 0; k < 5; ++k) {
            if (k >= 3 && fields[i].rule == FINITE) {
                break;
            }
            if (k == 3 && fields[i].rule == NON_NEGATIVE) {
                continue; /* 0 is allowed there */
            }
            svsdp_design_model_t m;
            svsdp_design_targets_t t;
            bench_model(&m, &t);
            svsdp_real *field = (svsdp_real *)(void *)((char *)&m + fields[i].offset);
            const double v = k < 3 ? always_bad[k] : sign_bad[k - 3];
            *field = (svsdp_real)v;
            const int rc = svsdp_design(&m, &t, &p, NULL);
            if (rc != SVSDP_E_PARAM) {
                print_error("model.%s = %g: returned %d, not SVSDP_E_PARAM\n", fields[i].name, v, rc);
                _fail(__FILE__, __LINE__);
            }
        }
        /* the edge that is allowed */
        if (fields[i].rule != POSITIVE) {
            svsdp_design_model_t m;
            svsdp_design_targets_t t;
            bench_model(&m, &t);
            *(svsdp_real *)(void *)((char *)&m + fields[i].offset) = SVSDP_R(0.0);
            if (svsdp_design(&m, &t, &p, NULL) != SVSDP_OK) {
                print_error("model.%s = 0 refused\n", fields[i].name);
                _fail(__FILE__, __LINE__);
            }
        }
    }
}

static void refuses_invalid_relations_and_tables(void **unused) {
    (void)unused;
    svsdp_controller_params_t p;
    svsdp_design_model_t m;
    svsdp_design_targets_t t;
    /* rod as thick as the piston: no annulus */
    bench_model(&m, &t);
    m.rod_diameter_m = m.piston_diameter_m;
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_E_PARAM);
    /* match conditions (K1w + K2w) alpha > K3w > K1w alpha; alpha = 56/81:
     * K3w = 1.1 (K1w + K2w) alpha breaks the first, K1w = 1.1 K3w/alpha the second */
    bench_model(&m, &t);
    m.p3_displacement_m3prad = (svsdp_real)(1.1 * (2.546e-6 + 1.751e-6) * ALPHA_D);
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_E_PARAM);
    bench_model(&m, &t);
    m.p1_displacement_m3prad = (svsdp_real)(1.1 * K3_D / ALPHA_D);
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_E_PARAM);
    /* the load-hold concept: NONE, POCV, PVLH only */
    const int32_t concepts[] = {SVSDP_HOLD_NONE - 1, SVSDP_HOLD_NONE, SVSDP_HOLD_POCV, SVSDP_HOLD_PVLH,
                                SVSDP_HOLD_PVLH + 1};
    for (int i = 0; i < 5; ++i) {
        bench_model(&m, &t);
        m.load_hold_concept = concepts[i];
        assert_int_equal(svsdp_design(&m, &t, &p, NULL), i == 0 || i == 4 ? SVSDP_E_PARAM : SVSDP_OK);
    }
    /* the valve opening table: 0 at command 0, 1 at command 1, rising */
    bench_model(&m, &t);
    m.valve_opening_at_command[0] = SVSDP_R(0.01);
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_E_PARAM);
    bench_model(&m, &t);
    m.valve_opening_at_command[SVSDP_VALVE_TABLE_POINTS - 1] = SVSDP_R(0.99);
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_E_PARAM);
    bench_model(&m, &t);
    m.valve_opening_at_command[5] = m.valve_opening_at_command[4];
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_E_PARAM);
    bench_model(&m, &t);
    m.valve_opening_at_command[5] = (svsdp_real)NAN;
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_E_PARAM);
    /* the end margins must leave a stroke: 2 margin < L */
    bench_model(&m, &t);
    t.end_margin_m = SVSDP_R(0.5) * m.stroke_m;
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_E_PARAM);
    t.end_margin_m = SVSDP_R(-1.0e-9);
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_E_PARAM);
    t.end_margin_m = SVSDP_R(0.0);
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_OK);
    /* NULL pointers; the report alone may be NULL */
    bench_model(&m, &t);
    assert_int_equal(svsdp_design(NULL, &t, &p, NULL), SVSDP_E_NULL);
    assert_int_equal(svsdp_design(&m, NULL, &p, NULL), SVSDP_E_NULL);
    assert_int_equal(svsdp_design(&m, &t, NULL, NULL), SVSDP_E_NULL);
}

static void refuses_invalid_targets(void **unused) {
    (void)unused;
    /* each target the design or a block needs positive: 0 and NaN refused */
    static const size_t positive[] = {
        offsetof(svsdp_design_targets_t, pset_Pa),
        offsetof(svsdp_design_targets_t, motion_damping),
        offsetof(svsdp_design_targets_t, motion_crossover_ratio),
        offsetof(svsdp_design_targets_t, motion_corner_ratio),
        offsetof(svsdp_design_targets_t, level_crossover_ratio),
        offsetof(svsdp_design_targets_t, level_corner_ratio),
        offsetof(svsdp_design_targets_t, level_filter_ratio),
        offsetof(svsdp_design_targets_t, level_filter_damping),
        offsetof(svsdp_design_targets_t, friction_velocity_mps),
        offsetof(svsdp_design_targets_t, valve_dp_min_Pa),
        offsetof(svsdp_design_targets_t, valve_capacity_margin),
        offsetof(svsdp_design_targets_t, v_max_mps),
        offsetof(svsdp_design_targets_t, a_max_mps2),
        offsetof(svsdp_design_targets_t, j_max_mps3),
        offsetof(svsdp_design_targets_t, following_error_max_m),
        offsetof(svsdp_design_targets_t, pressure_max_Pa),
        offsetof(svsdp_design_targets_t, pressure_rate_max_Paps),
        offsetof(svsdp_design_targets_t, position_rate_max_mps),
        offsetof(svsdp_design_targets_t, pressurize_timeout_s),
        offsetof(svsdp_design_targets_t, pressurize_period_s),
        offsetof(svsdp_design_targets_t, pressure_limit_Pa),
        offsetof(svsdp_design_targets_t, pressure_limit_time_constant_s),
        offsetof(svsdp_design_targets_t, quick_stop_a_mps2),
        offsetof(svsdp_design_targets_t, quick_stop_j_mps3),
    };
    svsdp_controller_params_t p;
    for (size_t i = 0; i < sizeof positive / sizeof positive[0]; ++i) {
        const double bad[] = {0.0, -1.0, NAN, INFINITY};
        for (int k = 0; k < 4; ++k) {
            svsdp_design_model_t m;
            svsdp_design_targets_t t;
            bench_model(&m, &t);
            *(svsdp_real *)(void *)((char *)&t + positive[i]) = (svsdp_real)bad[k];
            const int rc = svsdp_design(&m, &t, &p, NULL);
            if (rc != SVSDP_E_PARAM) {
                print_error("targets field at offset %u = %g: returned %d\n", (unsigned)positive[i], bad[k], rc);
                _fail(__FILE__, __LINE__);
            }
        }
    }
    /* the blocks' upper bounds: damping ratio <= 2 (motion.h), capacity margin <= 1 */
    svsdp_design_model_t m;
    svsdp_design_targets_t t;
    bench_model(&m, &t);
    t.motion_damping = SVSDP_R(2.0);
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_OK);
    t.motion_damping = SVSDP_R(2.01);
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_E_PARAM);
    bench_model(&m, &t);
    t.valve_capacity_margin = SVSDP_R(1.0);
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_OK);
    t.valve_capacity_margin = SVSDP_R(1.01);
    assert_int_equal(svsdp_design(&m, &t, &p, NULL), SVSDP_E_PARAM);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(bulk_modulus_follows_the_entrained_air_model),
        cmocka_unit_test(slowest_hydraulic_mode_matches_the_closed_form),
        cmocka_unit_test(motion_gains_follow_the_crossover_rule),
        cmocka_unit_test(flow_limit_is_the_weaker_direction_at_full_speed),
        cmocka_unit_test(level_gains_follow_the_valve_bandwidth),
        cmocka_unit_test(the_rest_is_copied_or_derived_as_documented),
        cmocka_unit_test(larger_targets_give_larger_gains),
        cmocka_unit_test(refuses_each_invalid_model_field),
        cmocka_unit_test(refuses_invalid_relations_and_tables),
        cmocka_unit_test(refuses_invalid_targets),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
