/* The composed controller (svsdp/controller.h) with the gains from
 * svsdp_design on the bench's model (bench_model.h: configs/plant.yaml,
 * controller.yaml): the safe outputs in DISABLED and FAULT from the cycle
 * the state is entered, ENABLE with fresh inputs only, the reference at
 * ENABLE, MOVE's end limits, the stop categories' decelerations, the
 * drive's status bits, invalid measurements and dt.
 *
 * No plant: the measured position is the last cycle's reference (the
 * piston follows exactly), the pressures are constant (35 bar, above pset)
 * and the motor speed 0; the two monitors that compare with a plant (the
 * drive's speed model, the position cross-check) are set out of reach, as
 * in tests/synthetic.py QUIET_MONITORS. The expected decelerations are
 * hand-derived from the trajectory limits (each test says how). */
#include <string.h>

#include "bench_model.h"
#include "check.h"
#include "svsdp/controller.h"

#define DT 1.0e-3   /* s */
#define X0 0.3      /* m */
#define P_OK 35.0e5 /* Pa, above pset (30 bar) */
#define V_MAX 0.125 /* m/s, controller.yaml trajectory.v_max */
#define A_MAX 0.5   /* m/s^2, trajectory.a_max */
#define A_QUICK 2.0 /* m/s^2, limits.quick_stop_deceleration */
#define SAFE_A 0.25 /* valve commands in DISABLED and FAULT (set here: not 0, so that they are seen) */
#define SAFE_B 0.5
/* float: a trajectory summed over a few thousand cycles */
#ifdef SVSDP_REAL_FLOAT
#define TOL 1e-4
#else
#define TOL 1e-9
#endif

typedef struct {
    svsdp_controller_params_t p;
    svsdp_controller_state_t s;
    svsdp_controller_inputs_t in;
    svsdp_controller_outputs_t out;
    int follow; /* the measured position is the last reference */
} rig_t;

static void rig_init_concept(rig_t *r, int32_t concept) {
    svsdp_design_model_t m;
    svsdp_design_targets_t t;
    bench_model(&m, &t);
    m.load_hold_concept = concept;
    t.safe_valve_a_cmd = SAFE_A, t.safe_valve_b_cmd = SAFE_B;
    t.speed_deviation_radps = 1e9, t.crosscheck_speed_min_radps = 1e9; /* no plant */
    assert_int_equal(svsdp_design(&m, &t, &r->p, NULL), SVSDP_OK);
    assert_int_equal(svsdp_controller_init(&r->p, &r->s, SVSDP_R(X0)), SVSDP_OK);
    memset(&r->in, 0, sizeof r->in);
    r->in.x_m = SVSDP_R(X0);
    r->in.pA_Pa = r->in.pB_Pa = SVSDP_R(P_OK);
    r->in.dt_s = SVSDP_R(DT);
    r->in.drive_status = SVSDP_DRIVE_ENABLED;
    r->follow = 0;
}

static void rig_init(rig_t *r) {
    rig_init_concept(r, SVSDP_HOLD_NONE);
}

static void step(rig_t *r, int32_t request, svsdp_real target_m) {
    r->in.request = request;
    r->in.target_m = target_m;
    svsdp_controller_step(&r->p, &r->s, &r->in, &r->out);
    if (r->follow && isfinite(r->out.x_ref_m)) {
        r->in.x_m = r->out.x_ref_m;
    }
}

static void run(rig_t *r, int cycles) {
    for (int k = 0; k < cycles; ++k) {
        step(r, SVSDP_REQUEST_NONE, SVSDP_R(0.0));
        assert_int_equal(r->out.refusal, SVSDP_REFUSAL_NONE);
    }
}

/* The header's safe outputs: drive off, zero speed, the safe valve
 * commands, the PVLH valves shut (open for the other concepts), every flow 0. */
static void assert_safe(const rig_t *r) {
    const svsdp_controller_outputs_t *o = &r->out;
    assert_int_equal(o->drive_enable, 0);
    assert_close(o->wm_ref_radps, 0.0, 0.0);
    assert_close(o->valve_a_cmd, SAFE_A, 0.0);
    assert_close(o->valve_b_cmd, SAFE_B, 0.0);
    const double hold = r->p.load_hold_concept == SVSDP_HOLD_PVLH ? 0.0 : 1.0;
    assert_close(o->hold_valve_a_cmd, hold, 0.0);
    assert_close(o->hold_valve_b_cmd, hold, 0.0);
    assert_close(o->ql_m3ps, 0.0, 0.0);
    assert_close(o->qh_m3ps, 0.0, 0.0);
    assert_close(o->q_av_ref_m3ps, 0.0, 0.0);
    assert_close(o->q_bv_ref_m3ps, 0.0, 0.0);
    assert_close(o->v_ref_mps, 0.0, 0.0);
    assert_true(isfinite(o->x_ref_m));
}

static void assert_running(const rig_t *r) {
    assert_int_equal(r->out.drive_enable, 1);
    assert_true(isfinite(r->out.wm_ref_radps) && isfinite(r->out.valve_a_cmd) && isfinite(r->out.valve_b_cmd));
    assert_true(r->out.valve_a_cmd >= SVSDP_R(0.0) && r->out.valve_a_cmd <= SVSDP_R(1.0));
    assert_true(r->out.valve_b_cmd >= SVSDP_R(0.0) && r->out.valve_b_cmd <= SVSDP_R(1.0));
}

static void to_ready(rig_t *r) {
    step(r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0));
    assert_int_equal(r->out.refusal, SVSDP_REFUSAL_NONE);
    for (int k = 0; k < 100 && r->out.state != SVSDP_STATE_READY; ++k) {
        run(r, 1);
    }
    assert_int_equal(r->out.state, SVSDP_STATE_READY);
    assert_int_equal(r->out.faults, 0u);
}

/* READY, then a move 0.3 -> 0.6 m cruising at v_max: the ramp to v_max
 * takes v/a + a/j = 0.25 + 0.1 s, so 0.5 s in it cruises. */
static void to_cruise(rig_t *r) {
    to_ready(r);
    r->follow = 1;
    step(r, SVSDP_REQUEST_MOVE, SVSDP_R(0.6));
    assert_int_equal(r->out.refusal, SVSDP_REFUSAL_NONE);
    assert_int_equal(r->out.state, SVSDP_STATE_TRACKING);
    run(r, 500);
    assert_int_equal(r->out.state, SVSDP_STATE_TRACKING);
    assert_close(r->out.v_ref_mps, V_MAX, 1e-6);
    assert_running(r);
}

/* Steps until the state leaves STOPPING (at most `cycles`); returns the
 * cycles it took and the largest |a_ref| on the way. */
static int stop_time(rig_t *r, int cycles, double *a_peak) {
    *a_peak = 0.0;
    for (int k = 1; k <= cycles; ++k) {
        run(r, 1);
        *a_peak = fmax(*a_peak, fabs((double)r->out.a_ref_mps2));
        if (r->out.state != SVSDP_STATE_STOPPING) {
            return k;
        }
        assert_int_equal(r->out.drive_enable, 1);
    }
    return cycles + 1;
}

/* ---- parameters and the design --------------------------------------------- */

static void init_validates(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    svsdp_controller_state_t s;
    assert_int_equal(svsdp_controller_init(NULL, &s, SVSDP_R(X0)), SVSDP_E_NULL);
    assert_int_equal(svsdp_controller_init(&r.p, NULL, SVSDP_R(X0)), SVSDP_E_NULL);
    svsdp_controller_params_t p = r.p;
    p.safe_valve_a_cmd = SVSDP_R(1.5); /* [0, 1] */
    assert_int_equal(svsdp_controller_init(&p, &s, SVSDP_R(X0)), SVSDP_E_PARAM);
    p = r.p;
    p.valve_capacity_margin = SVSDP_R(0.0); /* (0, 1] */
    assert_int_equal(svsdp_controller_init(&p, &s, SVSDP_R(X0)), SVSDP_E_PARAM);
    p = r.p;
    p.speed_limit_radps = (svsdp_real)NAN;
    assert_int_equal(svsdp_controller_init(&p, &s, SVSDP_R(X0)), SVSDP_E_PARAM);
    p = r.p;
    p.load_hold_concept = 3; /* no such concept */
    assert_int_equal(svsdp_controller_init(&p, &s, SVSDP_R(X0)), SVSDP_E_PARAM);
    p = r.p;
    p.supervisor.pset_Pa = (svsdp_real)INFINITY; /* a block's own check */
    assert_int_equal(svsdp_controller_init(&p, &s, SVSDP_R(X0)), SVSDP_E_PARAM);
}

/* What the design derives for the limits the safety rules name
 * (docs/safety.md): end limits [end_margin, stroke - end_margin] =
 * [0.02, 0.68] m; plausible position the stroke +-1 % = [-0.007, 0.707] m;
 * pressures [-1 bar, pressure_max], the lower bound exactly absolute zero,
 * -1.013 bar gauge (plant.yaml fluid.atmospheric_pressure); speed above 1.1 x 314.2 = 345.62 rad/s
 * implausible; the speed reference limit the drive's 314.2 rad/s. */
static void the_design_sets_the_documented_limits(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    const svsdp_supervisor_params_t *s = &r.p.supervisor;
    assert_close(s->target_min_m, 0.02, 1e-7);
    assert_close(s->target_max_m, 0.68, 1e-7);
    assert_close(s->x_min_m, -0.007, 1e-7);
    assert_close(s->x_max_m, 0.707, 1e-7);
    assert_close(s->p_min_Pa, -1.013e5, 1e-2);
    assert_close(s->p_max_Pa, 300.0e5, 1.0);
    assert_close(s->speed_max_radps, 345.62, 1e-3);
    assert_close(s->pset_Pa, 30.0e5, 0.0);
    assert_close(r.p.speed_limit_radps, 314.2, 1e-4);
    assert_int_equal(s->stop1_faults, SVSDP_FAULT_FOLLOWING_ERROR | SVSDP_FAULT_EXTERNAL);
    assert_int_equal(s->stop2_faults, 0u);
    assert_close(r.p.safe_valve_a_cmd, SAFE_A, 0.0);
    assert_close(r.p.safe_valve_b_cmd, SAFE_B, 0.0);
    /* piston area pi/4 0.063^2 = 3.1172e-3 m^2 */
    assert_close(r.p.decoupler.area_a_m2, 3.11725e-3, 1e-7);
}

/* ---- DISABLED ---------------------------------------------------------------- */

static void disabled_outputs_are_safe(void **unused) {
    (void)unused;
    const int32_t concepts[] = {SVSDP_HOLD_NONE, SVSDP_HOLD_POCV, SVSDP_HOLD_PVLH};
    for (size_t i = 0; i < sizeof concepts / sizeof concepts[0]; ++i) {
        rig_t r;
        rig_init_concept(&r, concepts[i]);
        for (int k = 0; k < 50; ++k) {
            r.in.x_m = SVSDP_R(X0 + 0.001 * k); /* the reference is where the piston is */
            step(&r, SVSDP_REQUEST_NONE, SVSDP_R(0.0));
            assert_int_equal(r.out.state, SVSDP_STATE_DISABLED);
            assert_safe(&r);
            assert_close(r.out.x_ref_m, r.in.x_m, 0.0);
            assert_int_equal(r.out.refusal, SVSDP_REFUSAL_NONE);
        }
        /* MOVE before ENABLE */
        step(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.5));
        assert_int_equal(r.out.refusal, SVSDP_REFUSAL_NOT_IN_THIS_STATE);
        assert_safe(&r);
    }
}

/* ENABLE is refused while an input is stale (INPUTS_NOT_READY) or the
 * drive reports a fault (FAULT_PRESENT); the outputs stay safe and nothing
 * is latched. */
static void enable_is_refused_until_the_inputs_are_fresh(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    r.in.stale = SVSDP_STALE_PRESSURES;
    for (int k = 0; k < 10; ++k) {
        step(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0));
        assert_int_equal(r.out.refusal, SVSDP_REFUSAL_INPUTS_NOT_READY);
        assert_safe(&r);
    }
    r.in.stale = 0u;
    r.in.drive_status = SVSDP_DRIVE_ENABLED | SVSDP_DRIVE_FAULT;
    step(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_FAULT_PRESENT);
    assert_safe(&r);
    assert_int_equal(r.out.state, SVSDP_STATE_DISABLED);
    assert_int_equal(r.out.faults, 0u);
    r.in.drive_status = SVSDP_DRIVE_ENABLED;
    step(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_NONE);
    assert_running(&r);
}

/* At ENABLE the reference starts at the measured position, also outside
 * the end limits (0.69 m > 0.68 m): no motion nobody asked for. */
static void the_reference_starts_where_the_piston_is(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    r.in.x_m = SVSDP_R(0.69);
    to_ready(&r);
    for (int k = 0; k < 200; ++k) {
        run(&r, 1);
        assert_close(r.out.x_ref_m, 0.69, 1e-6);
        assert_close(r.out.v_ref_mps, 0.0, 0.0);
        assert_running(&r);
    }
    /* from there, a move back inside is allowed; one further out is not */
    step(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.7));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_TARGET_BEYOND_LIMIT);
    step(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.6));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_NONE);
}

/* ---- MOVE ----------------------------------------------------------------- */

/* Targets outside [0.02, 0.68] m are refused, NaN is TARGET_INVALID; a
 * valid move ends at rest at its target within the trajectory's limits. */
static void a_move_stays_within_the_limits_and_ends_at_its_target(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_ready(&r);
    step(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.69));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_TARGET_BEYOND_LIMIT);
    step(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.01));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_TARGET_BEYOND_LIMIT);
    step(&r, SVSDP_REQUEST_MOVE, (svsdp_real)NAN);
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_TARGET_INVALID);
    assert_int_equal(r.out.state, SVSDP_STATE_READY);
    r.follow = 1;
    step(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.5));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_NONE);
    /* 0.2 m: 1.6 s at v_max plus the ramps' 0.35 s: READY within 2.5 s */
    int k = 0;
    double v_peak = 0.0, a_peak = 0.0;
    for (; k < 2500 && r.out.state == SVSDP_STATE_TRACKING; ++k) {
        run(&r, 1);
        v_peak = fmax(v_peak, fabs((double)r.out.v_ref_mps));
        a_peak = fmax(a_peak, fabs((double)r.out.a_ref_mps2));
        assert_running(&r);
    }
    assert_int_equal(r.out.state, SVSDP_STATE_READY);
    assert_true(k > 1600);
    assert_close(r.out.x_ref_m, 0.5, TOL);
    assert_close(v_peak, V_MAX, 1e-6);
    assert_true(a_peak <= A_MAX * (1.0 + 1e-5) && a_peak > 0.9 * A_MAX);
    assert_int_equal(r.out.faults, 0u);
}

/* ---- the stop categories ----------------------------------------------------- */

/* STOP (category 2) from v_max with the trajectory's limits: a = 0.5 m/s^2
 * is reached (a^2/j = 0.05 < 0.125 m/s), the stop takes v/a + a/j =
 * 0.25 + 0.1 = 0.35 s; then READY with the drive on. */
static void stop_decelerates_with_the_normal_limits_to_ready(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_cruise(&r);
    step(&r, SVSDP_REQUEST_STOP, SVSDP_R(0.0));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_NONE);
    assert_int_equal(r.out.state, SVSDP_STATE_STOPPING);
    double a_peak;
    const int k = stop_time(&r, 1000, &a_peak);
    assert_true(k >= 330 && k <= 380);
    assert_close(a_peak, A_MAX, 1e-3);
    assert_int_equal(r.out.state, SVSDP_STATE_READY);
    assert_running(&r);
    assert_int_equal(r.out.faults, 0u);
}

/* QUICK_STOP (category 1) with the quick-stop limits (2 m/s^2, 50 m/s^3):
 * a^2/j = 0.08 < 0.125 m/s, so 2 m/s^2 is reached and the stop takes
 * v/a + a/j = 0.0625 + 0.04 = 0.1025 s; then DISABLED, outputs safe. */
static void quick_stop_decelerates_with_the_quick_stop_limits_to_disabled(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_cruise(&r);
    step(&r, SVSDP_REQUEST_QUICK_STOP, SVSDP_R(0.0));
    assert_int_equal(r.out.state, SVSDP_STATE_STOPPING);
    double a_peak;
    const int k = stop_time(&r, 1000, &a_peak);
    assert_true(k >= 95 && k <= 130);
    assert_close(a_peak, A_QUICK, 1e-2);
    assert_int_equal(r.out.state, SVSDP_STATE_DISABLED);
    assert_safe(&r);
    assert_int_equal(r.out.faults, 0u);
}

/* DISABLE (category 0) while moving: safe outputs in the same cycle. */
static void disable_is_safe_in_the_same_cycle(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_cruise(&r);
    step(&r, SVSDP_REQUEST_DISABLE, SVSDP_R(0.0));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_NONE);
    assert_int_equal(r.out.state, SVSDP_STATE_DISABLED);
    assert_safe(&r);
}

/* A following error beyond 10 mm (STOP 1 in controller.yaml): the quick
 * stop with the drive on, then FAULT with the drive off and safe outputs;
 * RESET_FAULT -> DISABLED. */
static void a_following_error_stops_quickly_then_faults(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_cruise(&r);
    r.follow = 0; /* the piston stuck: the reference runs away at 0.125 mm a cycle */
    int k = 0;
    for (; k < 100 && r.out.state == SVSDP_STATE_TRACKING; ++k) {
        run(&r, 1);
    }
    /* 10 mm at 0.125 m/s: after 80 cycles (the error is last cycle's reference less this position) */
    assert_true(k >= 80 && k <= 82);
    assert_int_equal(r.out.state, SVSDP_STATE_STOPPING);
    assert_int_equal(r.out.faults, SVSDP_FAULT_FOLLOWING_ERROR);
    assert_int_equal(r.out.drive_enable, 1);
    double a_peak;
    k = stop_time(&r, 1000, &a_peak);
    assert_true(k >= 95 && k <= 130);
    assert_close(a_peak, A_QUICK, 1e-2);
    assert_int_equal(r.out.state, SVSDP_STATE_FAULT);
    for (int n = 0; n < 100; ++n) {
        assert_safe(&r);
        run(&r, 1);
    }
    step(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_IN_FAULT);
    step(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_NONE);
    assert_int_equal(r.out.state, SVSDP_STATE_DISABLED);
    assert_int_equal(r.out.faults, 0u);
    assert_safe(&r);
}

/* ---- STOP 0 faults: safe from the cycle they are found ------------------------ */

static void stale_input_while_moving_is_safe_at_once(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_cruise(&r);
    r.in.stale = SVSDP_STALE_POSITION;
    step(&r, SVSDP_REQUEST_NONE, SVSDP_R(0.0));
    assert_int_equal(r.out.state, SVSDP_STATE_FAULT);
    assert_true((r.out.faults & SVSDP_FAULT_STALE_INPUT) != 0u);
    assert_safe(&r);
    step(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_INPUTS_NOT_READY);
    r.in.stale = 0u;
    step(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_NONE);
    assert_int_equal(r.out.state, SVSDP_STATE_DISABLED);
    assert_safe(&r);
}

static void the_drive_fault_bit_is_safe_at_once(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_cruise(&r);
    r.in.drive_status = SVSDP_DRIVE_ENABLED | SVSDP_DRIVE_FAULT;
    step(&r, SVSDP_REQUEST_NONE, SVSDP_R(0.0));
    assert_int_equal(r.out.state, SVSDP_STATE_FAULT);
    assert_true((r.out.faults & SVSDP_FAULT_DRIVE_FAULT) != 0u);
    assert_safe(&r);
    step(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_FAULT_PRESENT);
}

/* The power stage not reporting enabled within 0.2 s of ENABLE. */
static void a_power_stage_that_never_reports_enabled_is_a_fault(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    r.in.drive_status = 0u;
    step(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0));
    assert_int_equal(r.out.refusal, SVSDP_REFUSAL_NONE);
    run(&r, 150);
    assert_int_equal(r.out.drive_enable, 1);
    run(&r, 100);
    assert_int_equal(r.out.state, SVSDP_STATE_FAULT);
    assert_int_equal(r.out.faults, SVSDP_FAULT_DRIVE_NOT_READY);
    assert_safe(&r);
}

/* A NaN measurement (SENSOR_INVALID) runs no control block: safe outputs
 * with x_ref = the measured position when that is finite. */
static void a_nan_measurement_is_safe_at_once(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_cruise(&r);
    r.follow = 0;
    const svsdp_real x = r.in.x_m;
    r.in.pB_Pa = (svsdp_real)NAN;
    step(&r, SVSDP_REQUEST_NONE, SVSDP_R(0.0));
    assert_int_equal(r.out.state, SVSDP_STATE_FAULT);
    assert_true((r.out.faults & SVSDP_FAULT_SENSOR_INVALID) != 0u);
    assert_safe(&r);
    assert_close(r.out.x_ref_m, x, 0.0);
    assert_close(r.out.a_ref_mps2, 0.0, 0.0);
    assert_close(r.out.pH_ref_Pa, 0.0, 0.0);
    assert_close(r.out.kad_m3psPa, 0.0, 0.0);
    r.in.x_m = (svsdp_real)NAN;
    step(&r, SVSDP_REQUEST_NONE, SVSDP_R(0.0));
    assert_safe(&r);
}

/* No valid dt while enabled: CONTROL_INVALID, STOP 0. */
static void no_valid_dt_while_enabled_is_safe_at_once(void **unused) {
    (void)unused;
    const double bad[] = {0.0, -1.0e-3, (double)NAN, (double)INFINITY};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        rig_t r;
        rig_init(&r);
        to_cruise(&r);
        r.in.dt_s = (svsdp_real)bad[i];
        step(&r, SVSDP_REQUEST_NONE, SVSDP_R(0.0));
        assert_int_equal(r.out.state, SVSDP_STATE_FAULT);
        assert_true((r.out.faults & SVSDP_FAULT_CONTROL_INVALID) != 0u);
        assert_safe(&r);
    }
}

/* The controller checks the blocks' inputs once and calls their unchecked
 * cores (lib/src/block_cores.h); a value it does not check there, written
 * into the state by a caller, still ends the control as the blocks' own
 * checks did: CONTROL_INVALID, STOP 0, safe commands in the same cycle.
 * The reference's jerk (an input of the motion block only) and the held
 * limit of the position PI (its last output, the limit while the pressure
 * limit acts). */
static void a_nan_written_into_the_state_is_safe_at_once(void **unused) {
    (void)unused;
    for (int which = 0; which < 2; ++which) {
        rig_t r;
        rig_init(&r);
        to_cruise(&r);
        if (which == 0) {
            r.s.reference.j_mps3 = (svsdp_real)NAN; /* not an output: the motion block's only */
        } else {
            r.s.pressure_limited = 1;
            r.s.motion.pi.out = (svsdp_real)NAN;
        }
        step(&r, SVSDP_REQUEST_NONE, SVSDP_R(0.0));
        assert_int_equal(r.out.state, SVSDP_STATE_FAULT);
        assert_true((r.out.faults & SVSDP_FAULT_CONTROL_INVALID) != 0u);
        /* the commands safe (the references stay this cycle's, as for
         * any CONTROL_INVALID of a block) */
        assert_int_equal(r.out.drive_enable, 0);
        assert_close(r.out.wm_ref_radps, 0.0, 0.0);
        assert_close(r.out.valve_a_cmd, SAFE_A, 0.0);
        assert_close(r.out.valve_b_cmd, SAFE_B, 0.0);
        assert_close(r.out.ql_m3ps, 0.0, 0.0);
        assert_close(r.out.qh_m3ps, 0.0, 0.0);
    }
}

/* EXTERNAL (the caller's, STOP 1 in controller.yaml) from READY. */
static void an_external_fault_stops_then_faults(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_ready(&r);
    r.in.external_faults = SVSDP_FAULT_EXTERNAL;
    step(&r, SVSDP_REQUEST_NONE, SVSDP_R(0.0));
    r.in.external_faults = 0u;
    assert_int_equal(r.out.faults, SVSDP_FAULT_EXTERNAL);
    double a_peak;
    (void)stop_time(&r, 100, &a_peak); /* at rest already */
    assert_int_equal(r.out.state, SVSDP_STATE_FAULT);
    assert_safe(&r);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(init_validates),
        cmocka_unit_test(the_design_sets_the_documented_limits),
        cmocka_unit_test(disabled_outputs_are_safe),
        cmocka_unit_test(enable_is_refused_until_the_inputs_are_fresh),
        cmocka_unit_test(the_reference_starts_where_the_piston_is),
        cmocka_unit_test(a_move_stays_within_the_limits_and_ends_at_its_target),
        cmocka_unit_test(stop_decelerates_with_the_normal_limits_to_ready),
        cmocka_unit_test(quick_stop_decelerates_with_the_quick_stop_limits_to_disabled),
        cmocka_unit_test(disable_is_safe_in_the_same_cycle),
        cmocka_unit_test(a_following_error_stops_quickly_then_faults),
        cmocka_unit_test(stale_input_while_moving_is_safe_at_once),
        cmocka_unit_test(the_drive_fault_bit_is_safe_at_once),
        cmocka_unit_test(a_power_stage_that_never_reports_enabled_is_a_fault),
        cmocka_unit_test(a_nan_measurement_is_safe_at_once),
        cmocka_unit_test(no_valid_dt_while_enabled_is_safe_at_once),
        cmocka_unit_test(a_nan_written_into_the_state_is_safe_at_once),
        cmocka_unit_test(an_external_fault_stops_then_faults),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
