/* The PLCopen blocks (svsdp/plcopen.h) over a real controller designed from
 * the bench's model. The plant stand-in is an ideal axis: the position
 * follows the reference (x = last cycle's x_ref), the chambers sit at
 * 40 bar (above pset), the drive reports enabled when it was enabled. The
 * speed-based monitors (speed deviation, position cross-check) are set out
 * of reach in the design targets: these tests are about PLCopen's state
 * diagram and timing rules, not tracking. Every cycle every block's outputs
 * are checked for PLCopen's exclusivity rules (check_rules). */
#include <stdio.h>
#include <string.h>

#include "bench_model.h"
#include "check.h"
#include "svsdp/plcopen.h"

/* print and fail (print_message and assert_true run on every test target) */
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
    /* the plant stand-in's knobs */
    unsigned external_faults;
    unsigned drive_fault;
    unsigned stale;
    double p_Pa;          /* both chamber pressures */
    /* the blocks, called every cycle in this order */
    svsdp_mc_power_t power;
    svsdp_mc_reset_t reset;
    svsdp_mc_move_absolute_t mva, mvb;
    svsdp_mc_move_relative_t rel;
    svsdp_mc_halt_t halt;
    svsdp_mc_stop_t stop, stop2;
    svsdp_mc_read_status_t status;
    svsdp_mc_read_actual_position_t pos;
    svsdp_mc_read_axis_error_t err;
    long cycles;
    int32_t seen;         /* the axis state the blocks saw in the last cycle */
} rig_t;

static rig_t rig; /* large: static, reset by rig_init */

static void rig_init(void) {
    memset(&rig, 0, sizeof rig);
    svsdp_design_model_t m;
    svsdp_design_targets_t t;
    bench_model(&m, &t);
    t.speed_deviation_radps = 1e6;      /* the ideal axis's motor speed is 0 */
    t.crosscheck_speed_min_radps = 1e6;
    assert_int_equal(svsdp_design(&m, &t, &rig.p, NULL), SVSDP_OK);
    assert_int_equal(svsdp_mc_axis_init(&rig.p, &rig.ax, (svsdp_real)X0), SVSDP_OK);
    rig.in.x_m = (svsdp_real)X0;
    rig.p_Pa = P_OK;
    rig.in.dt_s = (svsdp_real)DT;
    rig.status.enable = rig.pos.enable = rig.err.enable = 1;
    rig.mva.velocity_mps = rig.mvb.velocity_mps = rig.rel.velocity_mps = rig.p.trajectory.v_max_mps;
}

static int count(int a, int b, int c, int d) {
    return (a != 0) + (b != 0) + (c != 0) + (d != 0);
}

/* PLCopen's output exclusivity for an Execute block (general rules). */
static void check_exec(const char *name, int execute, int done, int busy, int active, int aborted, int error,
                       unsigned error_id, int stop_exception) {
    if (stop_exception && done && busy) { /* MC_Stop holding the axis */
        if (!(active && execute && !aborted && !error)) {
            FAIL("cycle %ld, %s: Done with Busy only while Execute holds (active %d execute %d)", rig.cycles, name,
                     active, execute);
        }
        return;
    }
    if (count(busy, done, error, aborted) > 1 || count(active, done, error, aborted) > 1) {
        FAIL("cycle %ld, %s: busy %d done %d active %d aborted %d error %d not exclusive", rig.cycles, name, busy,
                 done, active, aborted, error);
    }
    if (active && !busy) {
        FAIL("cycle %ld, %s: Active without Busy", rig.cycles, name);
    }
    if (execute && count(busy, done, error, aborted) != 1) {
        FAIL("cycle %ld, %s: Execute TRUE but no output", rig.cycles, name);
    }
    if ((error_id != 0u) != (error != 0)) {
        FAIL("cycle %ld, %s: ErrorID %u with Error %d", rig.cycles, name, error_id, error);
    }
}

static void check_rules(void) {
    check_exec("MC_MoveAbsolute a", rig.mva.execute, rig.mva.done, rig.mva.busy, rig.mva.active,
               rig.mva.command_aborted, rig.mva.error, rig.mva.error_id, 0);
    check_exec("MC_MoveAbsolute b", rig.mvb.execute, rig.mvb.done, rig.mvb.busy, rig.mvb.active,
               rig.mvb.command_aborted, rig.mvb.error, rig.mvb.error_id, 0);
    check_exec("MC_MoveRelative", rig.rel.execute, rig.rel.done, rig.rel.busy, rig.rel.active,
               rig.rel.command_aborted, rig.rel.error, rig.rel.error_id, 0);
    check_exec("MC_Halt", rig.halt.execute, rig.halt.done, rig.halt.busy, rig.halt.active, rig.halt.command_aborted,
               rig.halt.error, rig.halt.error_id, 0);
    check_exec("MC_Stop", rig.stop.execute, rig.stop.done, rig.stop.busy, rig.stop.active, rig.stop.command_aborted,
               rig.stop.error, rig.stop.error_id, 1);
    check_exec("MC_Stop 2", rig.stop2.execute, rig.stop2.done, rig.stop2.busy, rig.stop2.active,
               rig.stop2.command_aborted, rig.stop2.error, rig.stop2.error_id, 1);
    check_exec("MC_Reset", rig.reset.execute, rig.reset.done, rig.reset.busy, 0, 0, rig.reset.error,
               rig.reset.error_id, 0);
    /* Enable blocks: Valid and Error exclusive; MC_Power Busy only while valid */
    if ((rig.power.valid && rig.power.error) || (rig.power.busy && !rig.power.valid) ||
        (rig.power.valid != (rig.power.enable && !rig.power.error))) {
        FAIL("cycle %ld, MC_Power: valid %d busy %d error %d", rig.cycles, rig.power.valid, rig.power.busy,
                 rig.power.error);
    }
    const svsdp_mc_read_status_t *s = &rig.status;
    const int states = s->error_stop + s->disabled + s->stopping + s->standstill + s->discrete_motion + s->homing +
                       s->continuous_motion + s->synchronized_motion;
    if (states != 1 || s->homing || s->continuous_motion || s->synchronized_motion) {
        FAIL("cycle %ld, MC_ReadStatus: %d states at once", rig.cycles, states);
    }
}

/* One PLC cycle: the blocks, the rules, the axis step, the ideal plant. */
static void cycle(void) {
    svsdp_mc_axis_t *ax = &rig.ax;
    svsdp_mc_power(ax, &rig.power);
    svsdp_mc_reset(ax, &rig.reset);
    svsdp_mc_move_absolute(ax, &rig.mva);
    svsdp_mc_move_absolute(ax, &rig.mvb);
    svsdp_mc_move_relative(ax, &rig.rel);
    svsdp_mc_halt(ax, &rig.halt);
    svsdp_mc_stop(ax, &rig.stop);
    svsdp_mc_stop(ax, &rig.stop2);
    svsdp_mc_read_status(ax, &rig.status);
    svsdp_mc_read_actual_position(ax, &rig.pos);
    svsdp_mc_read_axis_error(ax, &rig.err);
    check_rules();
    rig.seen = svsdp_mc_axis_state(ax);
    rig.in.pA_Pa = rig.in.pB_Pa = (svsdp_real)rig.p_Pa;
    rig.in.external_faults = rig.external_faults;
    rig.in.stale = rig.stale;
    rig.in.drive_status = (rig.out.drive_enable ? (unsigned)SVSDP_DRIVE_ENABLED : 0u) | rig.drive_fault;
    svsdp_mc_axis_step(&rig.p, ax, &rig.in, &rig.out);
    rig.in.x_m = rig.out.x_ref_m; /* the ideal axis */
    rig.cycles += 1;
}

static int32_t state(void) {
    return svsdp_mc_axis_state(&rig.ax);
}

#define assert_state(want)                                                                                   \
    do {                                                                                                     \
        if (state() != (want)) {                                                                             \
            FAIL("cycle %ld: axis %s, expected %s", rig.cycles, svsdp_mc_state_name(state()),            \
                     svsdp_mc_state_name(want));                                                             \
        }                                                                                                    \
    } while (0)

/* Cycles until cond holds (fails after max). */
#define run_until(cond, max)                                                                                 \
    do {                                                                                                     \
        long n_ = 0;                                                                                         \
        while (!(cond)) {                                                                                    \
            if (++n_ > (max)) {                                                                              \
                FAIL("cycle %ld: %s not reached in %ld cycles (axis %s)", rig.cycles, #cond, (long)(max), \
                         svsdp_mc_state_name(state()));                                                      \
            }                                                                                                \
            cycle();                                                                                         \
        }                                                                                                    \
    } while (0)

static void power_up(void) {
    rig.power.enable = 1;
    run_until(rig.power.status, 200);
    cycle();
    assert_state(SVSDP_MC_STATE_STANDSTILL);
}

/* ---- MC_Power: Disabled -> (pressurizing) -> Standstill -> Disabled ------- */

static void power_walks_disabled_standstill_disabled(void **unused) {
    (void)unused;
    rig_init();
    cycle();
    assert_state(SVSDP_MC_STATE_DISABLED);
    assert_true(rig.status.disabled && rig.status.valid);
    assert_false(rig.power.valid || rig.power.busy || rig.power.status);
    rig.p_Pa = 20e5; /* below pset: the controller pressurizes */
    rig.power.enable = 1;
    cycle(); /* MC_Power: Busy at once; the step issues ENABLE */
    assert_true(rig.power.busy && rig.power.valid && !rig.power.status);
    assert_int_equal(rig.out.state, SVSDP_STATE_PRESSURIZING);
    for (int i = 0; i < 100; ++i) {
        cycle();
        assert_state(SVSDP_MC_STATE_DISABLED); /* pressurizing is part of powering */
        assert_true(rig.power.busy && !rig.power.status);
    }
    rig.p_Pa = P_OK;
    run_until(rig.power.status, 2000);
    assert_false(rig.power.busy);
    assert_int_equal(rig.ax.ctrl_state, SVSDP_STATE_READY);
    assert_state(SVSDP_MC_STATE_STANDSTILL);
    cycle();
    assert_true(rig.status.standstill);
    /* the measured position through MC_ReadActualPosition */
    assert_true(rig.pos.valid && !rig.pos.error);
    assert_close(rig.pos.position_m, rig.in.x_m, 0.0);
    rig.power.enable = 0;
    cycle(); /* Disabled as soon as Enable is FALSE; the step disables the drive */
    assert_state(SVSDP_MC_STATE_DISABLED);
    assert_int_equal(rig.out.drive_enable, 0);
    assert_int_equal(rig.out.state, SVSDP_STATE_DISABLED);
    cycle();
    assert_false(rig.power.status || rig.power.valid || rig.power.busy);
}

static void power_refused_enable_is_an_error(void **unused) {
    (void)unused;
    rig_init();
    rig.stale = SVSDP_STALE_POSITION; /* the position has not arrived */
    rig.power.enable = 1;
    cycle();
    cycle();
    assert_true(rig.power.error && !rig.power.valid && !rig.power.busy);
    assert_int_equal(rig.power.error_id, SVSDP_MC_ERR_REFUSAL + SVSDP_REFUSAL_INPUTS_NOT_READY);
    assert_state(SVSDP_MC_STATE_DISABLED);
    rig.stale = 0u; /* retried every cycle */
    cycle();
    cycle();
    assert_false(rig.power.error);
    run_until(rig.power.status, 200);
}

/* ---- moves ------------------------------------------------------------------ */

static void move_absolute_busy_active_done(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.mva.position_m = (svsdp_real)(X0 + 0.1);
    rig.mva.execute = 1;
    cycle();
    assert_true(rig.mva.busy && !rig.mva.active); /* posted, not yet taken */
    assert_true(rig.status.discrete_motion); /* the state changed with the post, before the step */
    assert_state(SVSDP_MC_STATE_DISCRETE_MOTION);
    cycle();
    assert_true(rig.mva.busy && rig.mva.active);
    assert_int_equal(rig.ax.ctrl_state, SVSDP_STATE_TRACKING);
    run_until(!rig.mva.busy, 3000);
    assert_true(rig.mva.done);
    assert_state(SVSDP_MC_STATE_STANDSTILL);
    assert_close(rig.ax.x_set_m, X0 + 0.1, 1e-6);
    for (int i = 0; i < 5; ++i) { /* Done stays while Execute is TRUE */
        cycle();
        assert_true(rig.mva.done);
    }
    rig.mva.execute = 0;
    cycle();
    assert_false(rig.mva.done || rig.mva.busy || rig.mva.error || rig.mva.command_aborted);
}

/* Execute falling while Busy: the command runs on, Done shows exactly once. */
static void done_shown_once_after_execute_fell(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.mva.position_m = (svsdp_real)(X0 - 0.05);
    rig.mva.execute = 1;
    cycle();
    rig.mva.execute = 0;
    cycle();
    assert_true(rig.mva.busy);
    long done_cycles = 0;
    for (int i = 0; i < 3000; ++i) {
        cycle();
        done_cycles += rig.mva.done;
    }
    assert_int_equal(done_cycles, 1);
    assert_close(rig.ax.x_set_m, X0 - 0.05, 1e-6);
    assert_state(SVSDP_MC_STATE_STANDSTILL);
}

/* A second rising edge while Busy is ignored: no new command, no feedback. */
static void rising_edge_while_busy_is_ignored(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.mva.position_m = (svsdp_real)(X0 + 0.05);
    rig.mva.execute = 1;
    cycle();
    cycle();
    rig.mva.execute = 0;
    cycle();
    rig.mva.position_m = (svsdp_real)(X0 - 0.1);
    rig.mva.execute = 1;
    cycle();
    assert_true(rig.mva.busy && rig.mva.active);
    run_until(rig.mva.done, 3000);
    assert_close(rig.ax.x_set_m, X0 + 0.05, 1e-6);
}

static void move_relative_from_the_set_position(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    const double start = (double)rig.ax.x_set_m;
    rig.rel.distance_m = (svsdp_real)0.04;
    rig.rel.execute = 1;
    run_until(rig.rel.done, 3000);
    assert_close(rig.ax.x_set_m, start + 0.04, 1e-6);
    rig.rel.execute = 0;
    cycle();
    rig.rel.distance_m = (svsdp_real)-0.1;
    rig.rel.execute = 1;
    run_until(rig.rel.done, 3000);
    assert_close(rig.ax.x_set_m, start - 0.06, 1e-6);
}

/* A slower Velocity is honoured: the long-move time of trajectory.h,
 * T = D/v + v/a + a/j, here 0.1/0.05 + 0.05/0.5 + 0.5/5 = 2.2 s. */
static void move_velocity_below_the_limit_is_used(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    assert_close(rig.p.trajectory.a_max_mps2, 0.5, 1e-6);
    assert_close(rig.p.trajectory.j_max_mps3, 5.0, 1e-5);
    rig.mva.position_m = (svsdp_real)(X0 + 0.1);
    rig.mva.velocity_mps = (svsdp_real)0.05;
    rig.mva.execute = 1;
    cycle();
    const long start = rig.cycles;
    run_until(rig.mva.done, 5000);
    const double t_s = (double)(rig.cycles - start) * DT;
    assert_close(t_s, 2.2, 3.0 * DT);
}

/* BufferMode Aborting: a newer move aborts the active one; the axis stops
 * (rest-to-rest planner) and goes on to the new target in DiscreteMotion. */
static void aborting_move_shows_command_aborted(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.mva.position_m = (svsdp_real)(X0 + 0.2);
    rig.mva.execute = 1;
    for (int i = 0; i < 300; ++i) {
        cycle();
    }
    assert_true(rig.mva.active);
    rig.mvb.position_m = (svsdp_real)(X0 + 0.05);
    rig.mvb.execute = 1;
    cycle();
    assert_true(rig.mvb.busy);
    cycle();
    assert_true(rig.mva.command_aborted && !rig.mva.busy);
    assert_true(rig.mvb.busy && rig.mvb.active);
    for (cycle(); !rig.mvb.done; cycle()) {
        assert_int_equal(rig.seen, SVSDP_MC_STATE_DISCRETE_MOTION); /* never Standstill in between */
        assert_true(rig.mva.command_aborted);  /* shown while Execute stays TRUE */
        assert_true(rig.cycles < 10000);
    }
    assert_close(rig.ax.x_set_m, X0 + 0.05, 1e-6);
    assert_state(SVSDP_MC_STATE_STANDSTILL);
    rig.mva.execute = 0;
    cycle();
    assert_false(rig.mva.command_aborted);
}

/* Two moves started in the same cycle: the later call wins. */
static void same_cycle_moves_the_later_wins(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.mva.position_m = (svsdp_real)(X0 + 0.1);
    rig.mvb.position_m = (svsdp_real)(X0 - 0.1);
    rig.mva.execute = rig.mvb.execute = 1;
    cycle();
    assert_true(rig.mva.busy && rig.mvb.busy);
    cycle();
    assert_true(rig.mva.command_aborted);
    run_until(rig.mvb.done, 4000);
    assert_close(rig.ax.x_set_m, X0 - 0.1, 1e-6);
}

/* ---- MC_Halt ---------------------------------------------------------------- */

static void halt_stops_in_discrete_motion_then_standstill(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.mva.position_m = (svsdp_real)(X0 + 0.2);
    rig.mva.execute = 1;
    for (int i = 0; i < 500; ++i) {
        cycle();
    }
    rig.halt.execute = 1;
    cycle();
    assert_true(rig.halt.busy);
    cycle();
    assert_true(rig.mva.command_aborted && rig.halt.active);
    for (cycle(); !rig.halt.done; cycle()) {
        assert_int_equal(rig.seen, SVSDP_MC_STATE_DISCRETE_MOTION);
        assert_true(rig.cycles < 5000);
    }
    assert_state(SVSDP_MC_STATE_STANDSTILL);
    assert_true(rig.ax.x_set_m > (svsdp_real)(X0 + 0.02) && rig.ax.x_set_m < (svsdp_real)(X0 + 0.2));
    /* not locked: a move starts at once */
    rig.mvb.position_m = (svsdp_real)X0;
    rig.mvb.execute = 1;
    run_until(rig.mvb.done, 4000);
    assert_false(rig.mvb.error);
}

static void halt_is_aborted_by_a_move(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.mva.position_m = (svsdp_real)(X0 + 0.2);
    rig.mva.execute = 1;
    for (int i = 0; i < 500; ++i) {
        cycle();
    }
    rig.halt.execute = 1;
    for (int i = 0; i < 20; ++i) {
        cycle();
    }
    assert_true(rig.halt.busy && rig.ax.ctrl_state == SVSDP_STATE_STOPPING);
    rig.mvb.position_m = (svsdp_real)(X0 - 0.05);
    rig.mvb.execute = 1;
    cycle();
    cycle();
    assert_true(rig.halt.command_aborted && rig.mvb.active);
    run_until(rig.mvb.done, 6000);
    assert_close(rig.ax.x_set_m, X0 - 0.05, 1e-6);
}

static void halt_at_standstill_is_done(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.halt.execute = 1;
    run_until(rig.halt.done, 5);
    assert_state(SVSDP_MC_STATE_STANDSTILL);
}

/* ---- MC_Stop: Stopping locked until Done and Execute FALSE ----------------- */

static void stop_locks_the_axis_until_execute_falls(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.mva.position_m = (svsdp_real)(X0 + 0.2);
    rig.mva.execute = 1;
    for (int i = 0; i < 500; ++i) {
        cycle();
    }
    rig.stop.execute = 1;
    cycle();
    assert_state(SVSDP_MC_STATE_STOPPING); /* at once */
    assert_true(rig.stop.busy && rig.stop.active && !rig.stop.done);
    cycle();
    assert_true(rig.mva.command_aborted);
    assert_int_equal(rig.ax.ctrl_state, SVSDP_STATE_STOPPING);
    /* a move while Stopping is refused */
    rig.mvb.position_m = (svsdp_real)X0;
    rig.mvb.execute = 1;
    cycle();
    assert_true(rig.mvb.error);
    assert_int_equal(rig.mvb.error_id, SVSDP_MC_ERR_STOPPING);
    rig.mvb.execute = 0;
    /* so is a second MC_Stop instance */
    rig.stop2.execute = 1;
    cycle();
    assert_true(rig.stop2.error);
    assert_int_equal(rig.stop2.error_id, SVSDP_MC_ERR_STOP_ACTIVE);
    rig.stop2.execute = 0;
    run_until(rig.stop.done, 3000);
    assert_true(rig.stop.busy && rig.stop.active); /* PLCopen's MC_Stop exception */
    for (int i = 0; i < 20; ++i) { /* at rest, still locked while Execute is TRUE */
        cycle();
        assert_state(SVSDP_MC_STATE_STOPPING);
        assert_int_equal(rig.ax.ctrl_state, SVSDP_STATE_READY);
    }
    rig.mvb.execute = 1;
    cycle();
    assert_true(rig.mvb.error);
    assert_int_equal(rig.mvb.error_id, SVSDP_MC_ERR_STOPPING);
    rig.mvb.execute = 0;
    rig.stop.execute = 0;
    cycle();
    assert_state(SVSDP_MC_STATE_STANDSTILL);
    assert_false(rig.stop.busy || rig.stop.active || rig.stop.done);
    rig.mvb.execute = 1;
    run_until(rig.mvb.done, 5000);
}

/* Execute low before the stop ended: Done once, then Standstill. */
static void stop_with_execute_already_low(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.mva.position_m = (svsdp_real)(X0 + 0.2);
    rig.mva.execute = 1;
    for (int i = 0; i < 500; ++i) {
        cycle();
    }
    rig.stop.execute = 1;
    cycle();
    rig.stop.execute = 0;
    cycle();
    assert_state(SVSDP_MC_STATE_STOPPING);
    long done_cycles = 0;
    while (rig.ax.ctrl_state != SVSDP_STATE_READY || rig.cycles < 3000) {
        cycle();
        done_cycles += rig.stop.done;
        if (rig.stop.done) {
            assert_false(rig.stop.busy || rig.stop.active);
            assert_state(SVSDP_MC_STATE_STANDSTILL);
        }
    }
    assert_int_equal(done_cycles, 1);
}

/* ---- ErrorStop and MC_Reset ----------------------------------------------- */

static void fault_is_errorstop_and_reset_returns(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.mva.position_m = (svsdp_real)(X0 + 0.2);
    rig.mva.execute = 1;
    for (int i = 0; i < 300; ++i) {
        cycle();
    }
    rig.external_faults = SVSDP_FAULT_EXTERNAL; /* a STOP 1 reaction in the bench's targets */
    cycle();
    assert_state(SVSDP_MC_STATE_ERRORSTOP); /* while the reaction's stop runs */
    assert_int_equal(rig.ax.ctrl_state, SVSDP_STATE_STOPPING);
    cycle();
    assert_true(rig.mva.error);
    assert_int_equal(rig.mva.error_id, SVSDP_MC_ERR_FAULT + SVSDP_FAULT_EXTERNAL);
    assert_int_equal(rig.err.axis_error_id, SVSDP_FAULT_EXTERNAL);
    assert_true(rig.status.error_stop);
    /* motion commands are refused in ErrorStop */
    rig.mvb.position_m = (svsdp_real)X0;
    rig.mvb.execute = 1;
    cycle();
    assert_true(rig.mvb.error);
    assert_int_equal(rig.mvb.error_id, SVSDP_MC_ERR_ERRORSTOP);
    rig.mvb.execute = 0;
    rig.stop.execute = 1;
    cycle();
    assert_true(rig.stop.error);
    assert_int_equal(rig.stop.error_id, SVSDP_MC_ERR_ERRORSTOP);
    rig.stop.execute = 0;
    run_until(rig.ax.ctrl_state == SVSDP_STATE_FAULT, 3000);
    /* a reset while the condition is present is refused by the controller */
    rig.reset.execute = 1;
    cycle();
    run_until(!rig.reset.busy, 5);
    assert_true(rig.reset.error);
    assert_int_equal(rig.reset.error_id, SVSDP_MC_ERR_REFUSAL + SVSDP_REFUSAL_FAULT_PRESENT);
    rig.reset.execute = 0;
    cycle();
    assert_false(rig.reset.error);
    rig.external_faults = 0u;
    rig.p_Pa = 20e5; /* so that the pressurizing shows */
    rig.reset.execute = 1;
    cycle();
    assert_true(rig.reset.busy);
    run_until(!rig.reset.busy, 5);
    assert_true(rig.reset.done);
    assert_int_equal(rig.err.axis_error_id, 0u);
    assert_state(SVSDP_MC_STATE_DISABLED); /* STOP 1 left the drive disabled ... */
    cycle();
    assert_int_equal(rig.ax.ctrl_state, SVSDP_STATE_PRESSURIZING); /* ... MC_Power, still enabled, powers it again */
    assert_true(rig.power.busy);
    rig.p_Pa = P_OK;
    run_until(rig.power.status, 3000);
    cycle();
    assert_state(SVSDP_MC_STATE_STANDSTILL);
}

/* A STOP 0 fault at standstill: ErrorStop at once; power off keeps it. */
static void stop0_fault_and_power_off_in_errorstop(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.drive_fault = SVSDP_DRIVE_FAULT;
    cycle();
    assert_state(SVSDP_MC_STATE_ERRORSTOP);
    assert_int_equal(rig.out.drive_enable, 0);
    cycle();
    assert_false(rig.power.status);
    rig.power.enable = 0;
    cycle();
    cycle();
    assert_state(SVSDP_MC_STATE_ERRORSTOP); /* leaving ErrorStop takes MC_Reset */
    rig.drive_fault = 0u;
    rig.reset.execute = 1;
    run_until(rig.reset.done, 5);
    assert_state(SVSDP_MC_STATE_DISABLED);  /* MC_Reset with MC_Power.Status FALSE */
    for (int i = 0; i < 10; ++i) {
        cycle();
        assert_int_equal(rig.out.drive_enable, 0); /* Enable is FALSE: nothing powers */
    }
}

/* A STOP 2 reaction holds the axis powered: MC_Reset goes to Standstill. */
static void stop2_fault_resets_to_standstill(void **unused) {
    (void)unused;
    rig_init();
    rig.p.supervisor.stop1_faults = 0u;
    rig.p.supervisor.stop2_faults = SVSDP_FAULT_EXTERNAL;
    assert_int_equal(svsdp_mc_axis_init(&rig.p, &rig.ax, (svsdp_real)X0), SVSDP_OK);
    power_up();
    rig.external_faults = SVSDP_FAULT_EXTERNAL;
    cycle();
    run_until(rig.ax.ctrl_state == SVSDP_STATE_FAULT, 100);
    assert_state(SVSDP_MC_STATE_ERRORSTOP);
    assert_true(rig.power.status); /* the drive stays enabled, holding */
    rig.external_faults = 0u;
    rig.reset.execute = 1;
    run_until(rig.reset.done, 5);
    assert_state(SVSDP_MC_STATE_STANDSTILL);
}

/* Disabled -> ErrorStop: a fault while pressurizing (the drive never reports enabled). */
static void fault_while_powering(void **unused) {
    (void)unused;
    rig_init();
    rig.power.enable = 1;
    cycle();
    rig.drive_fault = SVSDP_DRIVE_FAULT;
    cycle();
    assert_state(SVSDP_MC_STATE_ERRORSTOP);
    assert_false(rig.power.busy && rig.power.status);
}

/* ---- power off aborts; commands refused while Disabled --------------------- */

static void power_off_aborts_and_disabled_refuses(void **unused) {
    (void)unused;
    rig_init();
    rig.mva.position_m = (svsdp_real)(X0 + 0.1);
    rig.mva.execute = 1;
    cycle();
    assert_true(rig.mva.error);
    assert_int_equal(rig.mva.error_id, SVSDP_MC_ERR_DISABLED);
    rig.mva.execute = 0;
    rig.stop.execute = 1;
    cycle();
    assert_true(rig.stop.error);
    assert_int_equal(rig.stop.error_id, SVSDP_MC_ERR_DISABLED);
    rig.stop.execute = 0;
    rig.p_Pa = 20e5;
    rig.power.enable = 1;
    cycle();
    rig.mva.execute = 1; /* still pressurizing: Disabled */
    cycle();
    assert_int_equal(rig.mva.error_id, SVSDP_MC_ERR_DISABLED);
    rig.mva.execute = 0;
    rig.p_Pa = P_OK;
    run_until(rig.power.status, 3000);
    cycle();
    rig.mva.execute = 1;
    for (int i = 0; i < 300; ++i) {
        cycle();
    }
    assert_true(rig.mva.active);
    rig.power.enable = 0;
    cycle();
    assert_state(SVSDP_MC_STATE_DISABLED);
    cycle();
    assert_true(rig.mva.command_aborted);
    assert_int_equal(rig.out.drive_enable, 0);
}

/* Stopping -> Disabled and Stopping -> ErrorStop. */
static void stopping_left_by_power_off_or_fault(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.stop.execute = 1;
    run_until(rig.stop.done, 10);
    assert_state(SVSDP_MC_STATE_STOPPING);
    rig.power.enable = 0;
    cycle();
    assert_state(SVSDP_MC_STATE_DISABLED);
    cycle();
    assert_true(rig.stop.done && !rig.stop.busy); /* the stop had ended; the lock went with the power */
    rig.stop.execute = 0;
    power_up();
    rig.stop.execute = 1;
    run_until(rig.stop.done, 10);
    rig.drive_fault = SVSDP_DRIVE_FAULT;
    cycle();
    assert_state(SVSDP_MC_STATE_ERRORSTOP);
    rig.drive_fault = 0u;
    rig.stop.execute = 0;
    rig.reset.execute = 1;
    run_until(rig.reset.done, 5);
    assert_int_not_equal(state(), SVSDP_MC_STATE_STOPPING); /* the reset released the lock */
    run_until(state() == SVSDP_MC_STATE_STANDSTILL, 100); /* MC_Power is still enabled */
}

/* ---- refused inputs --------------------------------------------------------- */

static void buffer_modes_other_than_aborting_are_refused(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.mva.position_m = (svsdp_real)(X0 + 0.2);
    rig.mva.execute = 1;
    for (int i = 0; i < 100; ++i) {
        cycle();
    }
    const int32_t modes[] = {SVSDP_MC_BUFFERED, SVSDP_MC_BLENDING_LOW, SVSDP_MC_BLENDING_PREVIOUS,
                             SVSDP_MC_BLENDING_NEXT, SVSDP_MC_BLENDING_HIGH, 99};
    for (size_t k = 0; k < sizeof modes / sizeof modes[0]; ++k) {
        rig.mvb.buffer_mode = modes[k];
        rig.mvb.position_m = (svsdp_real)X0;
        rig.mvb.execute = 1;
        cycle();
        assert_true(rig.mvb.error);
        assert_int_equal(rig.mvb.error_id, SVSDP_MC_ERR_BUFFER_MODE);
        rig.mvb.execute = 0;
        cycle();
        rig.halt.buffer_mode = modes[k];
        rig.halt.execute = 1;
        cycle();
        assert_int_equal(rig.halt.error_id, SVSDP_MC_ERR_BUFFER_MODE);
        rig.halt.execute = 0;
        cycle();
    }
    assert_true(rig.mva.active); /* the running move was not touched */
    run_until(rig.mva.done, 4000);
    assert_close(rig.ax.x_set_m, X0 + 0.2, 1e-6);
}

typedef struct {
    const char *what;
    double position, velocity, acceleration, deceleration, jerk;
    unsigned error_id;
} move_case_t;

static void parameter_errors_have_their_error_id(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    const double v = (double)rig.p.trajectory.v_max_mps, a = (double)rig.p.trajectory.a_max_mps2;
    const double j = (double)rig.p.trajectory.j_max_mps3;
    const double hi = (double)rig.p.supervisor.target_max_m;
    const move_case_t cases[] = {
        {"Velocity 0", X0 + 0.1, 0.0, 0.0, 0.0, 0.0, SVSDP_MC_ERR_VELOCITY},
        {"Velocity < 0", X0 + 0.1, -v, 0.0, 0.0, 0.0, SVSDP_MC_ERR_VELOCITY},
        {"Velocity above the limit", X0 + 0.1, 1.01 * v, 0.0, 0.0, 0.0, SVSDP_MC_ERR_VELOCITY},
        {"Velocity NaN", X0 + 0.1, NAN, 0.0, 0.0, 0.0, SVSDP_MC_ERR_VELOCITY},
        {"Acceleration above", X0 + 0.1, v, 1.01 * a, 1.01 * a, 0.0, SVSDP_MC_ERR_ACCELERATION},
        {"Acceleration < 0", X0 + 0.1, v, -a, 0.0, 0.0, SVSDP_MC_ERR_ACCELERATION},
        {"Deceleration above", X0 + 0.1, v, 0.0, 1.01 * a, 0.0, SVSDP_MC_ERR_DECELERATION},
        {"Deceleration != Acceleration", X0 + 0.1, v, 0.5 * a, 0.25 * a, 0.0, SVSDP_MC_ERR_DECELERATION},
        {"Deceleration 0 != Acceleration", X0 + 0.1, v, 0.5 * a, 0.0, 0.0, SVSDP_MC_ERR_DECELERATION},
        {"Jerk above", X0 + 0.1, v, 0.0, 0.0, 1.01 * j, SVSDP_MC_ERR_JERK},
        {"Jerk NaN", X0 + 0.1, v, 0.0, 0.0, NAN, SVSDP_MC_ERR_JERK},
        {"Position NaN", NAN, v, 0.0, 0.0, 0.0, SVSDP_MC_ERR_POSITION},
        {"Position inf", INFINITY, v, 0.0, 0.0, 0.0, SVSDP_MC_ERR_POSITION},
        {"Position beyond the end limit", hi + 0.001, v, 0.0, 0.0, 0.0, SVSDP_MC_ERR_TARGET_BEYOND_LIMIT},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        const move_case_t *c = &cases[k];
        rig.mva.position_m = (svsdp_real)c->position;
        rig.mva.velocity_mps = (svsdp_real)c->velocity;
        rig.mva.acceleration_mps2 = (svsdp_real)c->acceleration;
        rig.mva.deceleration_mps2 = (svsdp_real)c->deceleration;
        rig.mva.jerk_mps3 = (svsdp_real)c->jerk;
        rig.mva.execute = 1;
        cycle();
        if (!rig.mva.error || rig.mva.error_id != c->error_id) {
            FAIL("%s: error %d ErrorID %u, expected %u", c->what, rig.mva.error, rig.mva.error_id, c->error_id);
        }
        cycle();
        assert_state(SVSDP_MC_STATE_STANDSTILL);
        rig.mva.execute = 0;
        cycle();
        assert_false(rig.mva.error);
    }
    /* every limit at its configured value, given explicitly, is accepted */
    rig.mva.position_m = (svsdp_real)(X0 + 0.01);
    rig.mva.velocity_mps = rig.p.trajectory.v_max_mps;
    rig.mva.acceleration_mps2 = rig.mva.deceleration_mps2 = rig.p.trajectory.a_max_mps2;
    rig.mva.jerk_mps3 = rig.p.trajectory.j_max_mps3;
    rig.mva.execute = 1;
    run_until(rig.mva.done, 2000);
    /* stops: 0 or exactly the configured deceleration and jerk */
    rig.halt.deceleration_mps2 = (svsdp_real)(0.5 * a);
    rig.halt.execute = 1;
    cycle();
    assert_int_equal(rig.halt.error_id, SVSDP_MC_ERR_STOP_DYNAMICS);
    rig.halt.execute = 0;
    cycle();
    rig.stop.jerk_mps3 = (svsdp_real)(2.0 * j);
    rig.stop.execute = 1;
    cycle();
    assert_int_equal(rig.stop.error_id, SVSDP_MC_ERR_STOP_DYNAMICS);
    assert_state(SVSDP_MC_STATE_STANDSTILL);
    rig.stop.execute = 0;
    cycle();
    rig.stop.jerk_mps3 = rig.p.trajectory.j_max_mps3;
    rig.stop.deceleration_mps2 = rig.p.trajectory.a_max_mps2;
    rig.stop.execute = 1;
    run_until(rig.stop.done, 5);
}

/* MC_Reset outside ErrorStop has nothing to do: Done. */
static void reset_outside_errorstop_is_done(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.reset.execute = 1;
    cycle();
    assert_true(rig.reset.done);
    assert_state(SVSDP_MC_STATE_STANDSTILL);
}

/* A NaN position measurement: MC_ReadActualPosition errs, the axis faults. */
static void nan_position_reads_as_an_error(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    rig.in.x_m = (svsdp_real)NAN;
    rig.stale = 0u;
    svsdp_mc_axis_step(&rig.p, &rig.ax, &rig.in, &rig.out);
    svsdp_mc_read_actual_position(&rig.ax, &rig.pos);
    svsdp_mc_read_axis_error(&rig.ax, &rig.err);
    assert_true(rig.pos.error && !rig.pos.valid);
    assert_int_equal(rig.pos.error_id, SVSDP_MC_ERR_POSITION);
    assert_true((rig.err.axis_error_id & SVSDP_FAULT_SENSOR_INVALID) != 0u);
    assert_state(SVSDP_MC_STATE_ERRORSTOP);
    rig.pos.enable = 0;
    svsdp_mc_read_actual_position(&rig.ax, &rig.pos);
    assert_false(rig.pos.error || rig.pos.valid || rig.pos.busy);
}

/* The controller refuses a MOVE whose own limits are out of range. */
static void controller_refuses_move_limits_out_of_range(void **unused) {
    (void)unused;
    rig_init();
    power_up();
    svsdp_controller_inputs_t in = rig.in;
    in.request = SVSDP_REQUEST_MOVE;
    in.target_m = (svsdp_real)(X0 + 0.1);
    const svsdp_real bad[] = {SVSDP_R(-1.0), (svsdp_real)NAN, rig.p.trajectory.v_max_mps * SVSDP_R(1.5)};
    for (size_t k = 0; k < 3; ++k) {
        svsdp_controller_state_t s = rig.ax.controller;
        in.move_v_max_mps = bad[k];
        svsdp_controller_step(&rig.p, &s, &in, &rig.out);
        assert_int_equal(rig.out.refusal, SVSDP_REFUSAL_MOVE_LIMIT_INVALID);
        assert_int_equal(rig.out.state, SVSDP_STATE_READY);
    }
    in.move_v_max_mps = SVSDP_R(0.0);
    in.move_j_max_mps3 = rig.p.trajectory.j_max_mps3 * SVSDP_R(2.0);
    svsdp_controller_state_t s = rig.ax.controller;
    svsdp_controller_step(&rig.p, &s, &in, &rig.out);
    assert_int_equal(rig.out.refusal, SVSDP_REFUSAL_MOVE_LIMIT_INVALID);
    assert_true(strcmp(svsdp_refusal_name(SVSDP_REFUSAL_MOVE_LIMIT_INVALID), "MOVE_LIMIT_INVALID") == 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(power_walks_disabled_standstill_disabled),
        cmocka_unit_test(power_refused_enable_is_an_error),
        cmocka_unit_test(move_absolute_busy_active_done),
        cmocka_unit_test(done_shown_once_after_execute_fell),
        cmocka_unit_test(rising_edge_while_busy_is_ignored),
        cmocka_unit_test(move_relative_from_the_set_position),
        cmocka_unit_test(move_velocity_below_the_limit_is_used),
        cmocka_unit_test(aborting_move_shows_command_aborted),
        cmocka_unit_test(same_cycle_moves_the_later_wins),
        cmocka_unit_test(halt_stops_in_discrete_motion_then_standstill),
        cmocka_unit_test(halt_is_aborted_by_a_move),
        cmocka_unit_test(halt_at_standstill_is_done),
        cmocka_unit_test(stop_locks_the_axis_until_execute_falls),
        cmocka_unit_test(stop_with_execute_already_low),
        cmocka_unit_test(fault_is_errorstop_and_reset_returns),
        cmocka_unit_test(stop0_fault_and_power_off_in_errorstop),
        cmocka_unit_test(stop2_fault_resets_to_standstill),
        cmocka_unit_test(fault_while_powering),
        cmocka_unit_test(power_off_aborts_and_disabled_refuses),
        cmocka_unit_test(stopping_left_by_power_off_or_fault),
        cmocka_unit_test(buffer_modes_other_than_aborting_are_refused),
        cmocka_unit_test(parameter_errors_have_their_error_id),
        cmocka_unit_test(reset_outside_errorstop_is_done),
        cmocka_unit_test(nan_position_reads_as_an_error),
        cmocka_unit_test(controller_refuses_move_limits_out_of_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
