/* The PLCopen Part 6 blocks (svsdp/plcopen.h: MC_LoadControl, MC_LimitLoad)
 * over a real controller designed from the bench's model, with the ideal
 * axis of test_plcopen.c: the position follows the reference (plus a drift
 * velocity the tests set), the drive reports enabled when it was enabled.
 * The chamber pressures are the rig's: both at 40 bar, or pA set so that
 * the piston force AA pA - AB pB is what a test asks (the force an ideal
 * press would measure). These tests walk the state rules and the timing of
 * the blocks; the force loop's tracking on the plant is tests/test_plcopen.py.
 * Every cycle every block's outputs are checked for PLCopen's exclusivity
 * rules (check_rules). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "bench_model.h"
#include "check.h"
#include "svsdp/plcopen.h"

#define FAIL(...)                    \
    do {                             \
        print_message(__VA_ARGS__);  \
        print_message("\n");         \
        assert_true(0);              \
    } while (0)

#define X0 0.35
#define P_OK 40e5
#define DT 1e-3

typedef struct {
    svsdp_controller_params_t p;
    svsdp_mc_axis_t ax;
    svsdp_controller_inputs_t in;
    svsdp_controller_outputs_t out;
    double force_N;       /* NaN: both chambers at P_OK; else pA for this piston force, pB at P_OK */
    double drift_mps;     /* the ideal axis moves this much faster than its reference */
    svsdp_mc_power_t power;
    svsdp_mc_move_absolute_t mva;
    svsdp_mc_halt_t halt;
    svsdp_mc_stop_t stop;
    svsdp_mc_load_control_t load, load2;
    svsdp_mc_limit_load_t limit;
    svsdp_mc_read_status_t status;
    long cycles;
} rig_t;

static rig_t rig;

static double area_a(void) {
    return (double)rig.p.decoupler.area_a_m2;
}

static double area_b(void) {
    return (double)rig.p.decoupler.area_b_m2;
}

static void rig_init(void) {
    memset(&rig, 0, sizeof rig);
    svsdp_design_model_t m;
    svsdp_design_targets_t t;
    bench_model(&m, &t);
    t.speed_deviation_radps = 1e6; /* the ideal axis's motor speed is 0 */
    t.crosscheck_speed_min_radps = 1e6;
    assert_int_equal(svsdp_design(&m, &t, &rig.p, NULL), SVSDP_OK);
    assert_int_equal(svsdp_mc_axis_init(&rig.p, &rig.ax, (svsdp_real)X0), SVSDP_OK);
    rig.in.x_m = (svsdp_real)X0;
    rig.in.dt_s = (svsdp_real)DT;
    rig.force_N = NAN;
    rig.status.enable = 1;
    rig.mva.velocity_mps = rig.p.trajectory.v_max_mps;
}

static int count(int a, int b, int c, int d) {
    return (a != 0) + (b != 0) + (c != 0) + (d != 0);
}

/* PLCopen's output exclusivity for an Execute block; `done` is InLoad for
 * MC_LoadControl, which may be TRUE with Busy and Active (like InVelocity). */
static void check_exec(const char *name, int execute, int done, int busy, int active, int aborted, int error,
                       unsigned error_id, int in_load) {
    const int d = in_load ? 0 : done;
    if (count(busy, d, error, aborted) > 1 || count(active, d, error, aborted) > 1) {
        FAIL("cycle %ld, %s: busy %d done %d active %d aborted %d error %d not exclusive", rig.cycles, name, busy,
             done, active, aborted, error);
    }
    if (in_load && done && !active) {
        FAIL("cycle %ld, %s: InLoad without Active", rig.cycles, name);
    }
    if (active && !busy) {
        FAIL("cycle %ld, %s: Active without Busy", rig.cycles, name);
    }
    if (execute && count(busy, d, error, aborted) != 1) {
        FAIL("cycle %ld, %s: Execute TRUE but no output", rig.cycles, name);
    }
    if ((error_id != 0u) != (error != 0)) {
        FAIL("cycle %ld, %s: ErrorID %u with Error %d", rig.cycles, name, error_id, error);
    }
}

static void check_rules(void) {
    check_exec("MC_MoveAbsolute", rig.mva.execute, rig.mva.done, rig.mva.busy, rig.mva.active,
               rig.mva.command_aborted, rig.mva.error, rig.mva.error_id, 0);
    check_exec("MC_Halt", rig.halt.execute, rig.halt.done, rig.halt.busy, rig.halt.active, rig.halt.command_aborted,
               rig.halt.error, rig.halt.error_id, 0);
    check_exec("MC_LoadControl", rig.load.execute, rig.load.in_load, rig.load.busy, rig.load.active,
               rig.load.command_aborted, rig.load.error, rig.load.error_id, 1);
    check_exec("MC_LoadControl 2", rig.load2.execute, rig.load2.in_load, rig.load2.busy, rig.load2.active,
               rig.load2.command_aborted, rig.load2.error, rig.load2.error_id, 1);
    const svsdp_mc_limit_load_t *l = &rig.limit;
    if ((l->busy && l->error) || (l->active && !l->busy) || ((l->busy || l->error) && !l->enable) ||
        ((l->error_id != 0u) != (l->error != 0))) {
        FAIL("cycle %ld, MC_LimitLoad: enable %d busy %d active %d error %d (%u)", rig.cycles, l->enable, l->busy,
             l->active, l->error, l->error_id);
    }
    const svsdp_mc_read_status_t *s = &rig.status;
    const int states = s->error_stop + s->disabled + s->stopping + s->standstill + s->discrete_motion + s->homing +
                       s->continuous_motion + s->synchronized_motion;
    if (states != 1 || s->homing || s->continuous_motion) {
        FAIL("cycle %ld, MC_ReadStatus: %d states at once", rig.cycles, states);
    }
}

static void cycle(void) {
    svsdp_mc_axis_t *ax = &rig.ax;
    svsdp_mc_power(ax, &rig.power);
    svsdp_mc_move_absolute(ax, &rig.mva);
    svsdp_mc_halt(ax, &rig.halt);
    svsdp_mc_stop(ax, &rig.stop);
    svsdp_mc_load_control(ax, &rig.load);
    svsdp_mc_load_control(ax, &rig.load2);
    svsdp_mc_limit_load(ax, &rig.limit);
    svsdp_mc_read_status(ax, &rig.status);
    check_rules();
    rig.in.pB_Pa = (svsdp_real)P_OK;
    rig.in.pA_Pa = (svsdp_real)(isnan(rig.force_N) ? P_OK : (rig.force_N + area_b() * P_OK) / area_a());
    rig.in.drive_status = rig.out.drive_enable ? (unsigned)SVSDP_DRIVE_ENABLED : 0u;
    svsdp_mc_axis_step(&rig.p, ax, &rig.in, &rig.out);
    rig.in.x_m = rig.out.x_ref_m + (svsdp_real)(rig.drift_mps * DT); /* the ideal axis */
    rig.cycles += 1;
}

static int32_t state(void) {
    return svsdp_mc_axis_state(&rig.ax);
}

#define assert_state(want)                                                                               \
    do {                                                                                                 \
        if (state() != (want)) {                                                                         \
            FAIL("cycle %ld: axis %s, expected %s", rig.cycles, svsdp_mc_state_name(state()),        \
                 svsdp_mc_state_name(want));                                                             \
        }                                                                                                \
    } while (0)

#define run_until(cond, max)                                                                             \
    do {                                                                                                 \
        long n_ = 0;                                                                                     \
        while (!(cond)) {                                                                                \
            if (++n_ > (max)) {                                                                          \
                FAIL("cycle %ld: %s not reached in %ld cycles (axis %s)", rig.cycles, #cond, (long)(max), \
                     svsdp_mc_state_name(state()));                                                      \
            }                                                                                            \
            cycle();                                                                                     \
        }                                                                                                \
    } while (0)

static void power_up(void) {
    rig.power.enable = 1;
    run_until(rig.power.status, 200);
    cycle();
    assert_state(SVSDP_MC_STATE_STANDSTILL);
}

/* Power up, then MC_LoadControl at load_N with the rig's force at
 * force_N: in FORCE, SynchronizedMotion. */
static void press(double load_N, double force_N) {
    rig_init();
    power_up();
    rig.force_N = force_N;
    rig.load.load_N = (svsdp_real)load_N;
    rig.load.execute = 1;
    cycle(); /* posted: Busy, the state changes at once */
    assert_true(rig.load.busy && !rig.load.active);
    assert_state(SVSDP_MC_STATE_SYNCHRONIZED_MOTION);
    assert_int_equal(rig.in.request, SVSDP_REQUEST_FORCE); /* issued in the same cycle's step */
    assert_close(rig.in.force_N, load_N, 0.0);
    assert_int_equal(rig.out.state, SVSDP_STATE_FORCE);
    cycle();
    assert_true(rig.load.busy && rig.load.active);
    assert_true(rig.status.synchronized_motion);
}

/* ---- MC_LoadControl ------------------------------------------------------- */

static void load_control_busy_active_in_load_never_done(void **unused) {
    (void)unused;
    press(15e3, 5e3);
    assert_false(rig.load.in_load); /* 5 kN measured, 15 kN asked */
    for (int i = 0; i < 50; ++i) {
        cycle();
        assert_true(rig.load.busy && rig.load.active && !rig.load.in_load);
    }
    rig.force_N = 15e3 - 250.0; /* within 2 % (300 N) of 15 kN */
    cycle();                    /* the step measures it ... */
    cycle();                    /* ... the block shows it */
    assert_true(rig.load.in_load && rig.load.busy && rig.load.active);
    rig.force_N = 15e3 + 350.0; /* beyond the window again: InLoad is the present force */
    cycle();
    cycle();
    assert_false(rig.load.in_load);
    assert_true(rig.load.busy && rig.load.active);
    rig.load.execute = 0; /* a continuous command: it stays in control */
    for (int i = 0; i < 20; ++i) {
        cycle();
        assert_true(rig.load.busy && rig.load.active);
        assert_int_equal(rig.out.state, SVSDP_STATE_FORCE);
    }
}

static void load_control_window_input(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.load.load_N = (svsdp_real)10e3;
    rig.load.in_load_window_N = (svsdp_real)50.0;
    rig.force_N = 10e3 - 80.0; /* inside 2 % but outside 50 N */
    rig.load.execute = 1;
    cycle();
    cycle();
    cycle();
    assert_true(rig.load.active && !rig.load.in_load);
    rig.force_N = 10e3 + 40.0;
    cycle();
    cycle();
    assert_true(rig.load.in_load);
}

static void move_aborts_load_control_and_switches_back(void **unused) {
    (void)unused;
    press(8e3, 8e3);
    cycle();
    const double x_force = (double)rig.in.x_m;
    rig.mva.position_m = (svsdp_real)(X0 - 0.1);
    rig.mva.execute = 1;
    cycle(); /* the move is issued from FORCE in the same cycle (no stop first) */
    assert_int_equal(rig.in.request, SVSDP_REQUEST_MOVE);
    assert_int_equal(rig.out.state, SVSDP_STATE_TRACKING);
    assert_close(rig.out.x_ref_m, x_force, 1e-6); /* position control starts at the actual position */
    assert_state(SVSDP_MC_STATE_DISCRETE_MOTION);
    cycle();
    assert_true(rig.load.command_aborted && !rig.load.busy && !rig.load.active && !rig.load.in_load);
    assert_true(rig.mva.busy && rig.mva.active);
    run_until(rig.mva.done, 5000);
    assert_close(rig.in.x_m, X0 - 0.1, 1e-6);
    assert_state(SVSDP_MC_STATE_STANDSTILL);
    rig.load.execute = 0;
    cycle();
    assert_false(rig.load.command_aborted || rig.load.busy); /* the result went with Execute */
}

static void halt_releases_load_control(void **unused) {
    (void)unused;
    press(8e3, 8e3);
    rig.load.execute = 0; /* aborted with Execute low: CommandAborted shown for one call */
    rig.halt.execute = 1;
    cycle();
    assert_int_equal(rig.in.request, SVSDP_REQUEST_RELEASE);
    assert_int_equal(rig.out.state, SVSDP_STATE_READY); /* holding the actual position */
    assert_close(rig.out.x_ref_m, rig.in.x_m, 1e-6);
    cycle();
    assert_true(rig.halt.done);
    assert_true(rig.load.command_aborted);
    assert_state(SVSDP_MC_STATE_STANDSTILL);
    cycle();
    assert_false(rig.load.command_aborted);
}

static void stop_aborts_load_control(void **unused) {
    (void)unused;
    press(8e3, 8e3);
    rig.stop.execute = 1;
    cycle();
    assert_state(SVSDP_MC_STATE_STOPPING);
    assert_true(rig.load.command_aborted);
    run_until(rig.stop.done, 100);
    assert_int_equal(rig.out.state, SVSDP_STATE_READY);
    rig.stop.execute = 0;
    rig.load.execute = 0;
    cycle();
    cycle();
    assert_state(SVSDP_MC_STATE_STANDSTILL);
}

static void new_load_control_changes_the_setpoint(void **unused) {
    (void)unused;
    press(15e3, 15e3);
    rig.load2.load_N = (svsdp_real)1e3;
    rig.load2.execute = 1;
    cycle();
    assert_int_equal(rig.in.request, SVSDP_REQUEST_FORCE); /* FORCE in FORCE: a new target */
    assert_close(rig.in.force_N, 1e3, 0.0);
    assert_int_equal(rig.out.refusal, SVSDP_REFUSAL_NONE);
    assert_int_equal(rig.out.state, SVSDP_STATE_FORCE);
    cycle();
    assert_true(rig.load.command_aborted);
    assert_true(rig.load2.busy && rig.load2.active);
    assert_state(SVSDP_MC_STATE_SYNCHRONIZED_MOTION);
}

static void load_control_aborts_a_move_bumplessly(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.mva.position_m = (svsdp_real)(X0 + 0.1);
    rig.mva.execute = 1;
    for (int i = 0; i < 200; ++i) {
        cycle();
    }
    assert_true(rig.mva.active);
    rig.load.load_N = (svsdp_real)2e3;
    rig.load.execute = 1;
    cycle(); /* FORCE from TRACKING at once (the controller's switch is bumpless) */
    assert_int_equal(rig.in.request, SVSDP_REQUEST_FORCE);
    assert_int_equal(rig.out.state, SVSDP_STATE_FORCE);
    cycle();
    assert_true(rig.mva.command_aborted && rig.load.active);
}

static void lost_contact_is_the_blocks_error(void **unused) {
    (void)unused;
    press(5e3, 5e3);
    rig.drift_mps = 0.05; /* the workpiece gives way: faster than force.speed_max (20 mm/s) */
    run_until(rig.load.error, 200);
    assert_int_equal(rig.load.error_id, SVSDP_MC_ERR_CONTACT_LOST);
    assert_int_equal(rig.out.force_end, SVSDP_FORCE_END_CONTACT_LOST);
    assert_int_equal(rig.out.faults, 0u); /* a stop, not a fault */
    assert_false(rig.load.busy || rig.load.active || rig.load.in_load);
    rig.drift_mps = 0.0;
    run_until(state() == SVSDP_MC_STATE_STANDSTILL, 500);
    assert_int_equal(rig.out.state, SVSDP_STATE_READY);
    for (int i = 0; i < 5; ++i) { /* the result stays while Execute is TRUE */
        cycle();
        assert_true(rig.load.error);
    }
    rig.load.execute = 0;
    cycle();
    assert_false(rig.load.error);
}

static void load_control_refusals_have_their_error_id(void **unused) {
    (void)unused;
    rig_init();
    rig.load.load_N = (svsdp_real)1e3;
    rig.load.execute = 1;
    cycle();
    assert_true(rig.load.error);
    assert_int_equal(rig.load.error_id, SVSDP_MC_ERR_DISABLED);
    rig.load.execute = 0;
    cycle();
    power_up();
    struct {
        double load, ramp, ramp_d, window;
        int32_t buffer_mode;
        unsigned id;
    } cases[] = {
        {NAN, 0, 0, 0, SVSDP_MC_ABORTING, SVSDP_MC_ERR_LOAD},
        {INFINITY, 0, 0, 0, SVSDP_MC_ABORTING, SVSDP_MC_ERR_LOAD},
        {0, 0, 0, 0, SVSDP_MC_ABORTING, SVSDP_MC_ERR_LOAD},  /* load set below: force_max + 1 N */
        {-1, 0, 0, 0, SVSDP_MC_ABORTING, SVSDP_MC_ERR_LOAD}, /* force_min - 1 N */
        {1e3, 1.0, 0, 0, SVSDP_MC_ABORTING, SVSDP_MC_ERR_LOAD_RAMP},
        {1e3, 0, 1.0, 0, SVSDP_MC_ABORTING, SVSDP_MC_ERR_LOAD_RAMP},
        {1e3, 0, 0, -1.0, SVSDP_MC_ABORTING, SVSDP_MC_ERR_LOAD_WINDOW},
        {1e3, 0, 0, NAN, SVSDP_MC_ABORTING, SVSDP_MC_ERR_LOAD_WINDOW},
        {1e3, 0, 0, 0, SVSDP_MC_BUFFERED, SVSDP_MC_ERR_BUFFER_MODE},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        double load = cases[i].load;
        if (i == 2) {
            load = (double)rig.p.force.force_max_N + 1.0;
        } else if (i == 3) {
            load = (double)rig.p.force.force_min_N - 1.0;
        }
        rig.load.load_N = (svsdp_real)load;
        rig.load.load_ramp_Nps = (svsdp_real)cases[i].ramp;
        rig.load.load_ramp_derivative_Nps2 = (svsdp_real)cases[i].ramp_d;
        rig.load.in_load_window_N = (svsdp_real)cases[i].window;
        rig.load.buffer_mode = cases[i].buffer_mode;
        rig.load.execute = 1;
        cycle();
        if (!rig.load.error || rig.load.error_id != cases[i].id) {
            FAIL("case %d: error %d id %u, expected %u", (int)i, rig.load.error, rig.load.error_id, cases[i].id);
        }
        assert_state(SVSDP_MC_STATE_STANDSTILL);
        assert_int_equal(rig.out.state, SVSDP_STATE_READY);
        rig.load.execute = 0;
        cycle();
    }
    /* the configured ramp values are accepted */
    rig.load.load_N = (svsdp_real)1e3;
    rig.load.load_ramp_Nps = rig.p.force.rate_max_Nps;
    rig.load.load_ramp_derivative_Nps2 = rig.p.force.rate_change_Nps2;
    rig.load.in_load_window_N = (svsdp_real)0.0;
    rig.load.buffer_mode = SVSDP_MC_ABORTING;
    rig.load.execute = 1;
    cycle();
    cycle();
    assert_true(rig.load.active);
}

static void fault_in_force_is_the_blocks_error(void **unused) {
    (void)unused;
    press(5e3, 5e3);
    rig.in.external_faults = SVSDP_FAULT_EXTERNAL;
    cycle();
    cycle();
    assert_true(rig.load.error);
    assert_int_equal(rig.load.error_id, (unsigned)SVSDP_MC_ERR_FAULT + rig.out.faults);
    assert_true((rig.out.faults & (unsigned)SVSDP_FAULT_EXTERNAL) != 0u);
    assert_state(SVSDP_MC_STATE_ERRORSTOP);
}

/* ---- MC_LimitLoad ------------------------------------------------------------ */

static void limit_load_holds_the_move_active_then_done(void **unused) {
    (void)unused;
    /* The ideal axis builds no pressure from the flow, so the controller's
     * bound (it passes the flow that would raise |F| toward the limit with
     * its time constant) holds this move from its start: the layer's rules
     * are what is checked here; the yield against a real load on the plant
     * is tests/test_plcopen.py. */
    rig_init();
    power_up();
    const double f_rest = area_a() * P_OK - area_b() * P_OK; /* the rig's force at equal pressures */
    rig.limit.enable = 1;
    rig.limit.limit_N = (svsdp_real)(f_rest + 2e3);
    cycle();
    assert_true(rig.limit.busy && !rig.limit.active && !rig.limit.error);
    assert_int_equal(rig.in.load_limit_active, 1);
    assert_close(rig.in.load_limit_N, f_rest + 2e3, 1e-3); /* float: 0.5 mN steps at 6 kN */
    rig.mva.position_m = (svsdp_real)(X0 + 0.1);
    rig.mva.execute = 1;
    run_until(rig.limit.active, 50);
    assert_true((rig.out.flags & (unsigned)SVSDP_FLAG_LOAD_LIMITED) != 0u);
    const double x_held = (double)rig.out.x_ref_m;
    for (int i = 0; i < 500; ++i) { /* held: the move stays Active, not aborted, its trajectory paused */
        cycle();
        assert_true(rig.limit.active && rig.limit.busy);
        assert_true(rig.mva.busy && rig.mva.active && !rig.mva.command_aborted && !rig.mva.done);
        assert_state(SVSDP_MC_STATE_DISCRETE_MOTION);
    }
    assert_close(rig.out.x_ref_m, x_held, 1e-6);
    assert_true(x_held < X0 + 0.01);
    rig.limit.enable = 0; /* the limit is lifted: the move goes on where it paused and arrives */
    cycle();
    assert_false(rig.limit.busy || rig.limit.active || rig.limit.error);
    assert_int_equal(rig.in.load_limit_active, 0);
    run_until(rig.mva.done, 5000);
    assert_close(rig.in.x_m, X0 + 0.1, 1e-6);
    assert_state(SVSDP_MC_STATE_STANDSTILL);
}

static void without_limit_load_the_same_move_is_not_held(void **unused) {
    (void)unused; /* the test above can fail: without the limit nothing holds the move */
    rig_init();
    power_up();
    rig.mva.position_m = (svsdp_real)(X0 + 0.1);
    rig.mva.execute = 1;
    for (int i = 0; i < 200; ++i) {
        cycle();
        assert_true((rig.out.flags & (unsigned)SVSDP_FLAG_LOAD_LIMITED) == 0u);
        assert_false(rig.limit.busy || rig.limit.active);
    }
    assert_true((double)rig.out.x_ref_m > X0 + 1e-3);
}

static void limit_load_invalid_limit_is_an_error_and_yields(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.limit.enable = 1;
    rig.limit.limit_N = (svsdp_real)-1.0;
    cycle();
    assert_true(rig.limit.error && !rig.limit.busy);
    assert_int_equal(rig.limit.error_id, SVSDP_MC_ERR_LOAD_LIMIT);
    assert_int_equal(rig.in.load_limit_active, 1); /* the safe side: yield to any load */
    assert_close(rig.in.load_limit_N, 0.0, 0.0);
    rig.limit.limit_N = (svsdp_real)NAN;
    cycle();
    assert_true(rig.limit.error);
    rig.limit.limit_N = (svsdp_real)1e3;
    cycle();
    assert_true(rig.limit.busy && !rig.limit.error);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(load_control_busy_active_in_load_never_done),
        cmocka_unit_test(load_control_window_input),
        cmocka_unit_test(move_aborts_load_control_and_switches_back),
        cmocka_unit_test(halt_releases_load_control),
        cmocka_unit_test(stop_aborts_load_control),
        cmocka_unit_test(new_load_control_changes_the_setpoint),
        cmocka_unit_test(load_control_aborts_a_move_bumplessly),
        cmocka_unit_test(lost_contact_is_the_blocks_error),
        cmocka_unit_test(load_control_refusals_have_their_error_id),
        cmocka_unit_test(fault_in_force_is_the_blocks_error),
        cmocka_unit_test(limit_load_holds_the_move_active_then_done),
        cmocka_unit_test(without_limit_load_the_same_move_is_not_held),
        cmocka_unit_test(limit_load_invalid_limit_is_an_error_and_yields),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
