/* Force loop: bumpless start, the ramp's rate as feed-forward, the law on
 * an integrating plant, the lost-contact window, bad parameters. The
 * expected values are derived here from the law in svsdp/force.h. */
#include "check.h"
#include "svsdp/force.h"

#define AP 3.117e-3   /* m^2 */
#define CL 1.2e-12    /* m^3/Pa */
#define DT 1e-3

static svsdp_force_params_t params(void) {
    svsdp_force_params_t p;
    p.crossover_radps = SVSDP_R(75.0);
    p.ti_s = SVSDP_R(4.0 / 75.0);
    p.contact_stiffness_Npm = SVSDP_R(5e7);
    p.ql_max_m3ps = SVSDP_R(8e-4);
    p.rate_max_Nps = SVSDP_R(1e5);
    p.rate_change_Nps2 = SVSDP_R(1e5 / 0.03);
    p.force_min_N = SVSDP_R(-3.8e4);
    p.force_max_N = SVSDP_R(6.2e4);
    p.window_m = SVSDP_R(2e-3);
    p.speed_max_mps = SVSDP_R(0.02);
    p.speed_filter_s = SVSDP_R(1.0 / 75.0);
    return p;
}

static void check_refuses_bad_params(void **unused) {
    (void)unused;
    svsdp_force_params_t p = params();
    assert_int_equal(svsdp_force_check(&p), SVSDP_OK);
    assert_int_equal(svsdp_force_check(NULL), SVSDP_E_NULL);
    p.crossover_radps = SVSDP_R(0.0);
    assert_int_equal(svsdp_force_check(&p), SVSDP_E_PARAM);
    p = params();
    p.force_min_N = SVSDP_R(1.0); /* the range must hold 0 */
    assert_int_equal(svsdp_force_check(&p), SVSDP_E_PARAM);
    p = params();
    p.window_m = (svsdp_real)NAN;
    assert_int_equal(svsdp_force_check(&p), SVSDP_E_PARAM);
}

/* At the switch: setpoint = measured force, so the first command is the
 * preset integral exactly (no bump). */
static void start_is_bumpless(void **unused) {
    (void)unused;
    const svsdp_force_params_t p = params();
    svsdp_force_state_t s;
    const double pL = 1.0e3 / AP;
    svsdp_force_start(&p, &s, SVSDP_R(0.4), (svsdp_real)(AP * pL), SVSDP_R(2.5e-6));
    svsdp_force_set(&p, &s, SVSDP_R(15e3));
    const svsdp_force_inputs_t in = {SVSDP_R(0.4), (svsdp_real)pL, (svsdp_real)AP, (svsdp_real)CL, (svsdp_real)DT, 0};
    svsdp_force_outputs_t o;
    svsdp_force_step(&p, &s, &in, &o);
    assert_close(o.ql_m3ps, 2.5e-6, 1e-6 * 2.5e-6 + 1e-18);
    assert_close(o.force_ref_N, 1.0e3, 1e-6);
    assert_int_equal(o.contact_lost, 0);
}

/* On the plant pL' = QL / C_eff (a blocked piston on the design's contact),
 * the ramp is followed within 1 % of the step and the target is reached
 * with under 1 % overshoot (0.56 % measured); QL changes per cycle by no
 * more than the ramp's feed-forward can. */
static void follows_the_ramp_on_an_integrating_plant(void **unused) {
    (void)unused;
    const svsdp_force_params_t p = params();
    const double c_eff = CL + AP * AP / 5e7;
    svsdp_force_state_t s;
    double pL = 0.0, last_ql = 0.0, worst_lag = 0.0, peak = 0.0, worst_step = 0.0;
    svsdp_force_start(&p, &s, SVSDP_R(0.4), SVSDP_R(0.0), SVSDP_R(0.0));
    svsdp_force_set(&p, &s, SVSDP_R(15e3));
    for (int k = 0; k < 600; ++k) {
        const svsdp_force_inputs_t in = {SVSDP_R(0.4), (svsdp_real)pL, (svsdp_real)AP, (svsdp_real)CL,
                                         (svsdp_real)DT, 0};
        svsdp_force_outputs_t o;
        svsdp_force_step(&p, &s, &in, &o);
        worst_lag = fmax(worst_lag, fabs((double)o.force_ref_N - AP * pL));
        worst_step = fmax(worst_step, fabs((double)o.ql_m3ps - last_ql));
        last_ql = (double)o.ql_m3ps;
        pL += (double)o.ql_m3ps / c_eff * DT;
        peak = fmax(peak, AP * pL);
    }
    assert_true(worst_lag < 0.01 * 15e3);
    assert_true(peak < 15e3 * 1.01); /* the acceptance allows 5 % */
    assert_close(AP * pL, 15e3, 1.0);
    /* the feed-forward changes by C_eff / Ap times the rate's change: a dt
     * per cycle, up to 2 a dt in the cycle the setpoint comes to rest at the
     * target; the feedback adds part of that (0.9 rad/s of pump speed here) */
    assert_true(worst_step < 4.0 * c_eff / AP * 1e5 / 0.03 * DT);
}

static void lost_contact_beyond_the_window(void **unused) {
    (void)unused;
    const svsdp_force_params_t p = params();
    svsdp_force_state_t s;
    svsdp_force_start(&p, &s, SVSDP_R(0.4), SVSDP_R(0.0), SVSDP_R(0.0));
    svsdp_force_outputs_t o;
    /* slow creep (1 mm/s) up to 1.9 mm: inside */
    for (int k = 1; k <= 1900; ++k) {
        const svsdp_force_inputs_t in = {(svsdp_real)(0.4 + 1e-6 * k), SVSDP_R(0.0), (svsdp_real)AP, (svsdp_real)CL,
                                         (svsdp_real)DT, 0};
        svsdp_force_step(&p, &s, &in, &o);
        assert_int_equal(o.contact_lost, 0);
    }
    /* beyond 2 mm: lost */
    for (int k = 1901; k <= 2100 && !o.contact_lost; ++k) {
        const svsdp_force_inputs_t in = {(svsdp_real)(0.4 + 1e-6 * k), SVSDP_R(0.0), (svsdp_real)AP, (svsdp_real)CL,
                                         (svsdp_real)DT, 0};
        svsdp_force_step(&p, &s, &in, &o);
    }
    assert_int_equal(o.contact_lost, 1);
    /* fast (50 mm/s) within the window: lost by the speed */
    svsdp_force_start(&p, &s, SVSDP_R(0.4), SVSDP_R(0.0), SVSDP_R(0.0));
    int lost_at = -1;
    for (int k = 1; k <= 30 && lost_at < 0; ++k) {
        const svsdp_force_inputs_t in = {(svsdp_real)(0.4 + 5e-5 * k), SVSDP_R(0.0), (svsdp_real)AP, (svsdp_real)CL,
                                         (svsdp_real)DT, 0};
        svsdp_force_step(&p, &s, &in, &o);
        lost_at = o.contact_lost ? k : -1;
    }
    assert_true(lost_at > 0 && 5e-5 * lost_at < 2e-3);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(check_refuses_bad_params),
        cmocka_unit_test(start_is_bumpless),
        cmocka_unit_test(follows_the_ramp_on_an_integrating_plant),
        cmocka_unit_test(lost_contact_beyond_the_window),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
