/* The supervisor's state machine (svsdp/supervisor.h, docs/safety.md):
 * transitions and refusals, ENABLE only with fresh inputs and no fault
 * present, the stop categories STOP 0/1/2 of requests and fault reactions,
 * fault latching and RESET_FAULT, stale inputs, the drive's status bits,
 * the rate checks across a gap. Every expected state, refusal and fault bit
 * is the header's or docs/safety.md's rule; the parameters are hand-set
 * round numbers (below), so each threshold's crossing is known beforehand. */
#include <string.h>

#include "check.h"
#include "svsdp/supervisor.h"

#define DT 0.01 /* s, the cycle of these tests */

/* Plausibility and monitor limits; FOLLOWING_ERROR and PRESSURE_RANGE
 * react with STOP 1, EXTERNAL with STOP 2, all others with STOP 0. */
static svsdp_supervisor_params_t params(void) {
    svsdp_supervisor_params_t p;
    memset(&p, 0, sizeof p);
    p.x_min_m = SVSDP_R(0.0), p.x_max_m = SVSDP_R(0.7);
    p.p_min_Pa = SVSDP_R(-1.0e5), p.p_max_Pa = SVSDP_R(300.0e5);
    p.speed_max_radps = SVSDP_R(345.0);
    p.position_rate_max_mps = SVSDP_R(2.0);
    p.pressure_rate_max_Paps = SVSDP_R(5.0e9);
    p.following_error_max_m = SVSDP_R(0.01);
    p.pset_Pa = SVSDP_R(30.0e5);
    p.pressurize_timeout_s = SVSDP_R(1.0);
    p.target_min_m = SVSDP_R(0.02), p.target_max_m = SVSDP_R(0.68);
    p.drive_enable_timeout_s = SVSDP_R(0.2);
    p.drive_lag_s = SVSDP_R(0.0013);
    p.speed_deviation_radps = SVSDP_R(20.0), p.speed_deviation_time_s = SVSDP_R(0.05);
    p.crosscheck_speed_min_radps = SVSDP_R(20.0), p.crosscheck_displacement_m = SVSDP_R(1.0e-3);
    p.crosscheck_ratio_min = SVSDP_R(0.5), p.crosscheck_ratio_max = SVSDP_R(2.0);
    p.crosscheck_pressure_min_Pa = SVSDP_R(5.0e5);
    p.position_stuck_time_s = SVSDP_R(0.0), p.pressure_stuck_time_s = SVSDP_R(0.0);
    p.stop1_faults = SVSDP_FAULT_FOLLOWING_ERROR | SVSDP_FAULT_PRESSURE_RANGE;
    p.stop2_faults = SVSDP_FAULT_EXTERNAL;
    p.force_min_N = SVSDP_R(-30.0e3), p.force_max_N = SVSDP_R(50.0e3); /* FORCE setpoints (round values) */
    return p;
}

/* The supervisor and this cycle's inputs: plausible, fresh, at rest, the
 * drive reporting its power stage enabled. */
typedef struct {
    svsdp_supervisor_params_t p;
    svsdp_supervisor_state_t s;
    svsdp_supervisor_inputs_t in;
    unsigned present; /* what check reported in the last cycle */
} rig_t;

static void rig_init(rig_t *r) {
    r->p = params();
    assert_int_equal(svsdp_supervisor_init(&r->p, &r->s), SVSDP_OK);
    memset(&r->in, 0, sizeof r->in);
    r->in.x_m = SVSDP_R(0.3);
    r->in.pA_Pa = r->in.pB_Pa = SVSDP_R(40.0e5);
    r->in.drive_status = SVSDP_DRIVE_ENABLED;
    r->in.dt_s = SVSDP_R(DT);
    r->present = 0u;
}

/* One cycle as the controller runs it: check, the request, step. Returns
 * the request's refusal. */
static svsdp_refusal_t cycle(rig_t *r, int32_t request, svsdp_real target_m) {
    r->present = svsdp_supervisor_check(&r->p, &r->s, &r->in);
    const svsdp_refusal_t refusal =
        svsdp_supervisor_request(&r->p, &r->s, request, target_m, r->in.stale, r->present);
    svsdp_supervisor_step(&r->p, &r->s, &r->in, r->present);
    return refusal;
}

static void run(rig_t *r, int cycles) {
    for (int k = 0; k < cycles; ++k) {
        assert_int_equal(cycle(r, SVSDP_REQUEST_NONE, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    }
}

/* DISABLED -> PRESSURIZING -> READY: both chambers above pset, the
 * pressurizing motion at rest. */
static void to_ready(rig_t *r) {
    assert_int_equal(cycle(r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    r->in.stopped = 1;
    run(r, 1);
    r->in.stopped = 0;
    assert_int_equal(r->s.state, SVSDP_STATE_READY);
}

static void to_tracking(rig_t *r) {
    to_ready(r);
    assert_int_equal(cycle(r, SVSDP_REQUEST_MOVE, SVSDP_R(0.5)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r->s.state, SVSDP_STATE_TRACKING);
}

/* ---- parameters ------------------------------------------------------------ */

static void init_validates(void **unused) {
    (void)unused;
    svsdp_supervisor_params_t p = params();
    svsdp_supervisor_state_t s;
    assert_int_equal(svsdp_supervisor_init(NULL, &s), SVSDP_E_NULL);
    assert_int_equal(svsdp_supervisor_init(&p, NULL), SVSDP_E_NULL);
    p.pset_Pa = (svsdp_real)NAN;
    assert_int_equal(svsdp_supervisor_init(&p, &s), SVSDP_E_PARAM);
    p = params();
    p.drive_enable_timeout_s = SVSDP_R(0.0); /* > 0 */
    assert_int_equal(svsdp_supervisor_init(&p, &s), SVSDP_E_PARAM);
    p = params();
    p.x_max_m = p.x_min_m;
    assert_int_equal(svsdp_supervisor_init(&p, &s), SVSDP_E_PARAM);
    p = params();
    p.target_max_m = SVSDP_R(0.75); /* end limits inside the plausible stroke */
    assert_int_equal(svsdp_supervisor_init(&p, &s), SVSDP_E_PARAM);
    p = params();
    p.crosscheck_ratio_max = SVSDP_R(1.0); /* (1, inf) */
    assert_int_equal(svsdp_supervisor_init(&p, &s), SVSDP_E_PARAM);
    p = params();
    p.stop2_faults |= SVSDP_FAULT_FOLLOWING_ERROR; /* disjoint */
    assert_int_equal(svsdp_supervisor_init(&p, &s), SVSDP_E_PARAM);
    p = params();
    p.stop1_faults |= 1u << 16; /* no such fault */
    assert_int_equal(svsdp_supervisor_init(&p, &s), SVSDP_E_PARAM);
    p = params();
    memset(&s, 0xA5, sizeof s);
    assert_int_equal(svsdp_supervisor_init(&p, &s), SVSDP_OK);
    assert_int_equal(s.state, SVSDP_STATE_DISABLED);
    assert_int_equal(s.faults, 0u);
    assert_int_equal(svsdp_supervisor_drive_enabled(&s), 0);
}

/* The faults that may react with STOP 1 or 2 are PRESSURE_RANGE,
 * FOLLOWING_ERROR, PRESSURIZE_TIMEOUT, EXTERNAL (docs/safety.md's table,
 * bits 2, 6, 7, 8: 4 + 64 + 128 + 256 = 452); each of the other twelve bits
 * is "STOP 0 only" and refused in either mask. */
static void only_four_faults_may_stop_under_control(void **unused) {
    (void)unused;
    const unsigned controllable = 452u;
    assert_int_equal(SVSDP_FAULTS_STOP0_ONLY, 0xFFFFu & ~controllable);
    svsdp_supervisor_state_t s;
    for (int bit = 0; bit < SVSDP_FAULT_COUNT; ++bit) {
        const unsigned f = 1u << bit;
        const int expected = (f & controllable) != 0u ? SVSDP_OK : SVSDP_E_PARAM;
        svsdp_supervisor_params_t p = params();
        p.stop1_faults = f, p.stop2_faults = 0u;
        assert_int_equal(svsdp_supervisor_init(&p, &s), expected);
        p.stop1_faults = 0u, p.stop2_faults = f;
        assert_int_equal(svsdp_supervisor_init(&p, &s), expected);
    }
}

static void the_strongest_category_of_the_faults_wins(void **unused) {
    (void)unused;
    const svsdp_supervisor_params_t p = params();
    assert_int_equal(svsdp_supervisor_reaction(&p, SVSDP_FAULT_EXTERNAL), SVSDP_STOP_2);
    assert_int_equal(svsdp_supervisor_reaction(&p, SVSDP_FAULT_FOLLOWING_ERROR), SVSDP_STOP_1);
    assert_int_equal(svsdp_supervisor_reaction(&p, SVSDP_FAULT_EXTERNAL | SVSDP_FAULT_PRESSURE_RANGE), SVSDP_STOP_1);
    assert_int_equal(svsdp_supervisor_reaction(&p, SVSDP_FAULT_PRESSURIZE_TIMEOUT), SVSDP_STOP_0);
    assert_int_equal(svsdp_supervisor_reaction(&p, SVSDP_FAULT_EXTERNAL | SVSDP_FAULT_STALE_INPUT), SVSDP_STOP_0);
}

/* ---- ENABLE ---------------------------------------------------------------- */

static void enable_needs_every_input_fresh(void **unused) {
    (void)unused;
    const unsigned bits[] = {SVSDP_STALE_DRIVE, SVSDP_STALE_PRESSURES, SVSDP_STALE_POSITION,
                             SVSDP_STALE_DRIVE | SVSDP_STALE_PRESSURES | SVSDP_STALE_POSITION};
    for (size_t i = 0; i < sizeof bits / sizeof bits[0]; ++i) {
        rig_t r;
        rig_init(&r);
        r.in.stale = bits[i];
        assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_INPUTS_NOT_READY);
        assert_int_equal(r.s.state, SVSDP_STATE_DISABLED);
        /* DISABLED latches nothing: STALE_INPUT is present, not kept */
        assert_true((r.present & SVSDP_FAULT_STALE_INPUT) != 0u);
        assert_int_equal(r.s.faults, 0u);
        r.in.stale = 0u;
        assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
        assert_int_equal(r.s.state, SVSDP_STATE_PRESSURIZING);
        assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 1);
    }
}

static void enable_is_refused_while_a_condition_is_present(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    r.in.drive_status = SVSDP_DRIVE_FAULT; /* the drive's fault bit */
    assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_FAULT_PRESENT);
    assert_int_equal(r.present, SVSDP_FAULT_DRIVE_FAULT);
    assert_int_equal(r.s.state, SVSDP_STATE_DISABLED);
    assert_int_equal(r.s.faults, 0u);
    r.in.drive_status = SVSDP_DRIVE_ENABLED;
    r.in.x_m = SVSDP_R(0.71); /* beyond the stroke */
    assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_FAULT_PRESENT);
    assert_true((r.present & SVSDP_FAULT_POSITION_RANGE) != 0u);
    r.in.x_m = SVSDP_R(0.69);
    r.in.pB_Pa = SVSDP_R(301.0e5);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_FAULT_PRESENT);
    assert_true((r.present & SVSDP_FAULT_PRESSURE_RANGE) != 0u);
    r.in.pB_Pa = SVSDP_R(40.0e5);
    r.in.wm_radps = SVSDP_R(-350.0);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_FAULT_PRESENT);
    assert_true((r.present & SVSDP_FAULT_SPEED_RANGE) != 0u);
    r.in.wm_radps = SVSDP_R(0.0);
    r.in.external_faults = SVSDP_FAULT_EXTERNAL;
    assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_FAULT_PRESENT);
    r.in.external_faults = 0u;
    assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.faults, 0u);
}

/* DRIVE_FAULT is the fault bit "in the cycle it arrives" (docs/safety.md):
 * with the drive's feedback stale its status is no news, STALE_INPUT is. */
static void a_stale_drive_status_is_not_read(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    r.in.stale = SVSDP_STALE_DRIVE;
    r.in.drive_status = SVSDP_DRIVE_FAULT;
    run(&r, 1);
    assert_int_equal(r.present, SVSDP_FAULT_STALE_INPUT);
}

/* ---- PRESSURIZING ---------------------------------------------------------- */

static void ready_once_both_chambers_reached_pset_and_the_motion_rests(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    r.in.pA_Pa = SVSDP_R(35.0e5), r.in.pB_Pa = SVSDP_R(25.0e5); /* B below pset (30 bar) */
    assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    r.in.stopped = 1;
    run(&r, 10);
    assert_int_equal(r.s.state, SVSDP_STATE_PRESSURIZING);
    r.in.stopped = 0; /* the strokes run */
    r.in.pB_Pa = SVSDP_R(30.0e5);
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_PRESSURIZING);
    r.in.pB_Pa = SVSDP_R(29.0e5); /* a stroke lowers B again: pset was reached */
    run(&r, 5);
    assert_int_equal(r.s.state, SVSDP_STATE_PRESSURIZING);
    r.in.stopped = 1; /* the last stroke is back at its centre */
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_READY);
    assert_int_equal(r.s.faults, 0u);
}

/* No pset within pressurize_timeout (1 s): PRESSURIZE_TIMEOUT, STOP 0. */
static void pressurizing_times_out(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    r.in.pA_Pa = r.in.pB_Pa = SVSDP_R(20.0e5);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    run(&r, 90); /* 0.91 s in the state */
    assert_int_equal(r.s.state, SVSDP_STATE_PRESSURIZING);
    run(&r, 20); /* 1.11 s */
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    assert_int_equal(r.s.faults, SVSDP_FAULT_PRESSURIZE_TIMEOUT);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 0);
    /* a condition of operation: it does not block the reset */
    assert_int_equal(cycle(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_DISABLED);
    assert_int_equal(r.s.faults, 0u);
}

/* ---- the drive's power stage ------------------------------------------------- */

/* Not reporting enabled within drive_enable_timeout (0.2 s) of ENABLE is
 * DRIVE_NOT_READY (STOP 0); nothing before it. */
static void the_power_stage_must_report_enabled_in_time(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    r.in.drive_status = 0u;
    assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    run(&r, 14); /* 0.15 s enabled */
    assert_int_equal(r.s.state, SVSDP_STATE_PRESSURIZING);
    run(&r, 10); /* 0.25 s */
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    assert_int_equal(r.s.faults, SVSDP_FAULT_DRIVE_NOT_READY);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 0);
}

/* Dropping out after it reported enabled: DRIVE_NOT_READY in that cycle. */
static void the_power_stage_dropping_out_is_a_fault_at_once(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_tracking(&r);
    r.in.drive_status = 0u;
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    assert_int_equal(r.s.faults, SVSDP_FAULT_DRIVE_NOT_READY);
}

/* The drive's fault bit is DRIVE_FAULT in the cycle it arrives: STOP 0. */
static void the_drive_fault_bit_stops_at_once(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_tracking(&r);
    r.in.drive_status = SVSDP_DRIVE_ENABLED | SVSDP_DRIVE_FAULT;
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    assert_true((r.s.faults & SVSDP_FAULT_DRIVE_FAULT) != 0u);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 0);
    /* RESET_FAULT only once the drive no longer reports it */
    assert_int_equal(cycle(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0)), SVSDP_REFUSAL_FAULT_PRESENT);
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    r.in.drive_status = 0u; /* disabled and no fault: as a drive reports after its reset */
    assert_int_equal(cycle(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_DISABLED);
    assert_int_equal(r.s.faults, 0u);
}

/* The drive's speed against the first-order model of its reference
 * (lag 1.3 ms): 0 rad/s measured for a 100 rad/s reference is 100 rad/s off
 * (> 20) from the second cycle on, SPEED_DEVIATION (STOP 0) once that has
 * lasted over 50 ms: not within 40 ms, by 100 ms. While the drive reports
 * its limit bit it cannot follow by design and the check waits. */
static void the_speed_deviation_waits_while_the_drive_reports_its_limit(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_tracking(&r);
    r.in.wm_ref_radps = SVSDP_R(100.0);
    r.in.drive_status = SVSDP_DRIVE_ENABLED | SVSDP_DRIVE_LIMIT;
    run(&r, 30);
    assert_int_equal(r.s.state, SVSDP_STATE_TRACKING);
    assert_int_equal(r.s.faults, 0u);
    r.in.drive_status = SVSDP_DRIVE_ENABLED;
    run(&r, 4);
    assert_int_equal(r.s.state, SVSDP_STATE_TRACKING);
    run(&r, 6);
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    assert_int_equal(r.s.faults, SVSDP_FAULT_SPEED_DEVIATION);
}

/* ---- stale inputs ---------------------------------------------------------- */

static void a_stale_input_while_enabled_is_stop_0(void **unused) {
    (void)unused;
    const unsigned bits[] = {SVSDP_STALE_DRIVE, SVSDP_STALE_PRESSURES, SVSDP_STALE_POSITION};
    for (size_t i = 0; i < sizeof bits / sizeof bits[0]; ++i) {
        rig_t r;
        rig_init(&r);
        to_tracking(&r);
        r.in.stale = bits[i];
        run(&r, 1);
        assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
        assert_true((r.s.faults & SVSDP_FAULT_STALE_INPUT) != 0u);
        assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 0);
        assert_int_equal(cycle(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0)), SVSDP_REFUSAL_INPUTS_NOT_READY);
        r.in.stale = 0u;
        assert_int_equal(cycle(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
        assert_int_equal(r.s.state, SVSDP_STATE_DISABLED);
    }
}

/* A rate needs two fresh samples: the first after a gap is no jump. */
static void the_first_sample_after_a_gap_is_no_rate_fault(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    r.in.stale = SVSDP_STALE_POSITION;
    r.in.x_m = SVSDP_R(0.0); /* a driver's zero before the first frame */
    run(&r, 3);
    r.in.stale = 0u;
    r.in.x_m = SVSDP_R(0.3); /* 30 m/s from the zero */
    run(&r, 1);
    assert_int_equal(r.present, 0u);
    r.in.x_m = SVSDP_R(0.35); /* 5 m/s > 2 m/s between two fresh samples */
    run(&r, 1);
    assert_int_equal(r.present, SVSDP_FAULT_POSITION_RATE);
    r.in.x_m = SVSDP_R(0.36); /* 1 m/s */
    run(&r, 1);
    assert_int_equal(r.present, 0u);
    r.p.pressure_rate_max_Paps = SVSDP_R(1.0e9); /* 100 bar per cycle: a jump stays in range */
    r.in.pA_Pa = SVSDP_R(160.0e5); /* 120 bar in 10 ms: 1.2e9 Pa/s */
    run(&r, 1);
    assert_int_equal(r.present, SVSDP_FAULT_PRESSURE_RATE);
    r.in.x_m = (svsdp_real)NAN;
    run(&r, 1);
    assert_true((r.present & SVSDP_FAULT_SENSOR_INVALID) != 0u);
}

/* ---- requests -------------------------------------------------------------- */

static void move_only_from_ready_and_within_the_end_limits(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.5)), SVSDP_REFUSAL_NOT_IN_THIS_STATE);
    to_ready(&r);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_MOVE, (svsdp_real)NAN), SVSDP_REFUSAL_TARGET_INVALID);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_MOVE, (svsdp_real)INFINITY), SVSDP_REFUSAL_TARGET_INVALID);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.019)), SVSDP_REFUSAL_TARGET_BEYOND_LIMIT);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.681)), SVSDP_REFUSAL_TARGET_BEYOND_LIMIT);
    assert_int_equal(r.s.state, SVSDP_STATE_READY);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.68)), SVSDP_REFUSAL_NONE); /* the limit itself */
    assert_int_equal(r.s.state, SVSDP_STATE_TRACKING);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.5)), SVSDP_REFUSAL_NOT_IN_THIS_STATE);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_NOT_IN_THIS_STATE);
    r.in.move_finished = 1;
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_READY);
}

static void hold_and_resume(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_HOLD, SVSDP_R(0.0)), SVSDP_REFUSAL_NOT_IN_THIS_STATE);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_RESUME, SVSDP_R(0.0)), SVSDP_REFUSAL_NOT_IN_THIS_STATE);
    r.in.stopped = 1;
    run(&r, 1);
    r.in.stopped = 0;
    assert_int_equal(r.s.state, SVSDP_STATE_READY);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_RESUME, SVSDP_R(0.0)), SVSDP_REFUSAL_NOT_IN_THIS_STATE);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.5)), SVSDP_REFUSAL_NONE);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_HOLD, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_HOLD);
    r.in.stopped = 1;
    run(&r, 20); /* a finished stop does not end the HOLD */
    assert_int_equal(r.s.state, SVSDP_STATE_HOLD);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 1);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.4)), SVSDP_REFUSAL_NOT_IN_THIS_STATE);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_RESUME, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_TRACKING);
    /* HOLD at standstill (from READY) */
    r.in.move_finished = 1;
    run(&r, 1);
    r.in.move_finished = 0;
    assert_int_equal(cycle(&r, SVSDP_REQUEST_HOLD, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_HOLD);
}

static void unknown_requests_are_refused_as_such(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_COUNT, SVSDP_R(0.0)), SVSDP_REFUSAL_UNKNOWN_REQUEST);
    assert_int_equal(cycle(&r, -1, SVSDP_R(0.0)), SVSDP_REFUSAL_UNKNOWN_REQUEST);
    assert_int_equal(cycle(&r, 256 + SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_UNKNOWN_REQUEST);
    assert_int_equal(r.s.state, SVSDP_STATE_DISABLED);
    to_tracking(&r);
    r.in.stale = SVSDP_STALE_POSITION;
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    assert_int_equal(cycle(&r, 42, SVSDP_R(0.0)), SVSDP_REFUSAL_UNKNOWN_REQUEST);
    /* in FAULT every known request but the stops and RESET_FAULT: IN_FAULT */
    const int32_t refused[] = {SVSDP_REQUEST_ENABLE, SVSDP_REQUEST_MOVE, SVSDP_REQUEST_HOLD, SVSDP_REQUEST_RESUME};
    for (size_t i = 0; i < sizeof refused / sizeof refused[0]; ++i) {
        assert_int_equal(cycle(&r, refused[i], SVSDP_R(0.5)), SVSDP_REFUSAL_IN_FAULT);
        assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    }
}

/* DISABLE, QUICK_STOP and STOP are accepted in every state. */
static void stop_requests_are_never_refused(void **unused) {
    (void)unused;
    const int32_t stops[] = {SVSDP_REQUEST_DISABLE, SVSDP_REQUEST_QUICK_STOP, SVSDP_REQUEST_STOP};
    for (int state = 0; state < SVSDP_STATE_COUNT; ++state) {
        for (size_t i = 0; i < sizeof stops / sizeof stops[0]; ++i) {
            rig_t r;
            rig_init(&r);
            switch (state) {
            case SVSDP_STATE_DISABLED:
                break;
            case SVSDP_STATE_PRESSURIZING:
                assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
                break;
            case SVSDP_STATE_READY:
                to_ready(&r);
                break;
            case SVSDP_STATE_TRACKING:
                to_tracking(&r);
                break;
            case SVSDP_STATE_HOLD:
                to_tracking(&r);
                assert_int_equal(cycle(&r, SVSDP_REQUEST_HOLD, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
                break;
            case SVSDP_STATE_FAULT:
                to_tracking(&r);
                r.in.external_faults = SVSDP_FAULT_SENSOR_STUCK; /* not configurable: STOP 0 */
                run(&r, 1);
                r.in.external_faults = 0u;
                break;
            case SVSDP_STATE_FORCE:
                to_ready(&r);
                assert_int_equal(cycle(&r, SVSDP_REQUEST_FORCE, SVSDP_R(10.0e3)), SVSDP_REFUSAL_NONE);
                break;
            default: /* STOPPING */
                to_tracking(&r);
                assert_int_equal(cycle(&r, SVSDP_REQUEST_STOP, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
                break;
            }
            assert_int_equal(r.s.state, state);
            assert_int_equal(cycle(&r, stops[i], SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
        }
    }
}

/* ---- the stop categories ----------------------------------------------------- */

/* DISABLE: STOP 0, the drive off in the same cycle, from every enabled state. */
static void disable_is_stop_0(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_tracking(&r);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_DISABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_DISABLED);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 0);
    assert_int_equal(r.s.faults, 0u);
}

/* QUICK_STOP: STOP 1, decelerate with the drive on, then DISABLED. */
static void quick_stop_is_stop_1_then_disabled(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_tracking(&r);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_QUICK_STOP, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_STOPPING);
    assert_int_equal(r.s.stop_category, SVSDP_STOP_1);
    run(&r, 10);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 1);
    /* a STOP (2) during it does not weaken it */
    assert_int_equal(cycle(&r, SVSDP_REQUEST_STOP, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.stop_category, SVSDP_STOP_1);
    r.in.stopped = 1;
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_DISABLED);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 0);
    assert_int_equal(r.s.faults, 0u);
}

/* STOP: STOP 2, decelerate, then READY with the drive on, without the move. */
static void stop_is_stop_2_then_ready(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_tracking(&r);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_STOP, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_STOPPING);
    assert_int_equal(r.s.stop_category, SVSDP_STOP_2);
    /* STOPPING takes no MOVE or HOLD */
    assert_int_equal(cycle(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.4)), SVSDP_REFUSAL_NOT_IN_THIS_STATE);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_HOLD, SVSDP_R(0.0)), SVSDP_REFUSAL_NOT_IN_THIS_STATE);
    /* a QUICK_STOP during it makes it a STOP 1 */
    assert_int_equal(cycle(&r, SVSDP_REQUEST_QUICK_STOP, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.stop_category, SVSDP_STOP_1);
    r.in.stopped = 1;
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_DISABLED);
    /* and without it: READY, drive on */
    to_tracking(&r);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_STOP, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    run(&r, 5);
    assert_int_equal(r.s.state, SVSDP_STATE_STOPPING);
    r.in.stopped = 1;
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_READY);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 1);
    assert_int_equal(r.s.faults, 0u);
}

/* STOP where it has nothing to stop: HOLD (stopped already), PRESSURIZING,
 * DISABLED stay as they are; QUICK_STOP in DISABLED too. */
static void stop_changes_nothing_where_nothing_moves(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_STOP, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_QUICK_STOP, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_DISABLED);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_STOP, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_PRESSURIZING);
    r.in.stopped = 1;
    run(&r, 1);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_HOLD, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_STOP, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    run(&r, 5);
    assert_int_equal(r.s.state, SVSDP_STATE_HOLD);
}

/* A STOP 1 fault (following error > 10 mm): STOPPING with the drive on,
 * latched, then FAULT with the drive off; RESET_FAULT -> DISABLED. */
static void a_stop_1_fault_decelerates_then_disables(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_tracking(&r);
    r.in.following_error_m = SVSDP_R(0.009);
    run(&r, 5);
    assert_int_equal(r.s.state, SVSDP_STATE_TRACKING);
    r.in.following_error_m = SVSDP_R(-0.011);
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_STOPPING);
    assert_int_equal(r.s.stop_category, SVSDP_STOP_1);
    assert_int_equal(r.s.faults, SVSDP_FAULT_FOLLOWING_ERROR);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 1);
    r.in.following_error_m = SVSDP_R(0.0); /* gone, but latched */
    run(&r, 10);
    assert_int_equal(r.s.state, SVSDP_STATE_STOPPING);
    assert_int_equal(r.s.faults, SVSDP_FAULT_FOLLOWING_ERROR);
    r.in.stopped = 1;
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 0);
    run(&r, 10);
    assert_int_equal(r.s.faults, SVSDP_FAULT_FOLLOWING_ERROR);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_DISABLED);
    assert_int_equal(r.s.faults, 0u);
}

/* A STOP 2 fault (EXTERNAL): STOPPING, then FAULT holding the position with
 * the drive on (PLCopen ErrorStop with power on); RESET_FAULT once the
 * condition is gone -> READY; DISABLE turns the drive off, the fault stays. */
static void a_stop_2_fault_holds_with_the_drive_on(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_tracking(&r);
    r.in.external_faults = SVSDP_FAULT_EXTERNAL;
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_STOPPING);
    assert_int_equal(r.s.stop_category, SVSDP_STOP_2);
    r.in.stopped = 1;
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 1);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0)), SVSDP_REFUSAL_FAULT_PRESENT);
    r.in.external_faults = 0u;
    assert_int_equal(cycle(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_READY);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 1);
    assert_int_equal(r.s.faults, 0u);
    /* again, and DISABLE in the holding FAULT */
    assert_int_equal(cycle(&r, SVSDP_REQUEST_MOVE, SVSDP_R(0.4)), SVSDP_REFUSAL_NONE);
    r.in.stopped = 0;
    r.in.external_faults = SVSDP_FAULT_EXTERNAL;
    run(&r, 1);
    r.in.external_faults = 0u;
    r.in.stopped = 1;
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 1);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_DISABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 0);
    assert_int_equal(r.s.faults, SVSDP_FAULT_EXTERNAL);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
    assert_int_equal(r.s.state, SVSDP_STATE_DISABLED); /* not holding any more */
}

/* A stronger category arriving during a stop takes over at once. */
static void a_stronger_fault_takes_over_a_running_stop(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    to_tracking(&r);
    r.in.external_faults = SVSDP_FAULT_EXTERNAL; /* STOP 2 */
    run(&r, 1);
    assert_int_equal(r.s.stop_category, SVSDP_STOP_2);
    r.in.following_error_m = SVSDP_R(0.02); /* STOP 1 */
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_STOPPING);
    assert_int_equal(r.s.stop_category, SVSDP_STOP_1);
    r.in.stale = SVSDP_STALE_PRESSURES; /* STOP 0 */
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 0);
    assert_int_equal(r.s.faults,
                     SVSDP_FAULT_EXTERNAL | SVSDP_FAULT_FOLLOWING_ERROR | SVSDP_FAULT_STALE_INPUT);
    /* a STOP 2 fault stop made a STOP 1 by a pressure out of range ends
     * in FAULT with the drive off (not holding) */
    rig_init(&r);
    to_tracking(&r);
    r.in.external_faults = SVSDP_FAULT_EXTERNAL;
    run(&r, 1);
    r.in.pA_Pa = SVSDP_R(290.0e5);
    run(&r, 1);
    r.in.pA_Pa = SVSDP_R(301.0e5); /* PRESSURE_RANGE: STOP 1 here */
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_STOPPING);
    assert_int_equal(r.s.stop_category, SVSDP_STOP_1);
    r.in.stopped = 1;
    run(&r, 1);
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
    assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 0);
    assert_int_equal(r.s.faults, SVSDP_FAULT_EXTERNAL | SVSDP_FAULT_PRESSURE_RANGE);
}

/* A STOP 0 fault in every enabled state: FAULT in the same cycle. */
static void a_stop_0_fault_disables_at_once_from_every_enabled_state(void **unused) {
    (void)unused;
    for (int k = 0; k < 4; ++k) {
        rig_t r;
        rig_init(&r);
        if (k == 0) {
            assert_int_equal(cycle(&r, SVSDP_REQUEST_ENABLE, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
        } else if (k == 1) {
            to_ready(&r);
        } else {
            to_tracking(&r);
            if (k == 3) {
                assert_int_equal(cycle(&r, SVSDP_REQUEST_HOLD, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
            }
        }
        r.in.wm_radps = (svsdp_real)NAN;
        run(&r, 1);
        assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
        assert_int_equal(r.s.stop_category, SVSDP_STOP_0);
        assert_int_equal(svsdp_supervisor_drive_enabled(&r.s), 0);
        assert_true((r.s.faults & SVSDP_FAULT_SENSOR_INVALID) != 0u);
        /* the sensor still invalid: no reset */
        assert_int_equal(cycle(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0)), SVSDP_REFUSAL_FAULT_PRESENT);
        r.in.wm_radps = SVSDP_R(0.0);
        assert_int_equal(cycle(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0)), SVSDP_REFUSAL_NONE);
        assert_int_equal(r.s.state, SVSDP_STATE_DISABLED);
    }
}

/* A fault latched in FAULT: a new condition is ORed in, nothing is lost. */
static void faults_latch_until_reset(void **unused) {
    (void)unused;
    rig_t r;
    rig_init(&r);
    assert_int_equal(cycle(&r, SVSDP_REQUEST_RESET_FAULT, SVSDP_R(0.0)), SVSDP_REFUSAL_NOT_IN_THIS_STATE);
    to_tracking(&r);
    r.in.external_faults = SVSDP_FAULT_SENSOR_STUCK;
    run(&r, 1);
    r.in.external_faults = SVSDP_FAULT_POSITION_FROZEN;
    run(&r, 1);
    r.in.external_faults = 0u;
    run(&r, 5);
    assert_int_equal(r.s.faults, SVSDP_FAULT_SENSOR_STUCK | SVSDP_FAULT_POSITION_FROZEN);
    assert_int_equal(r.s.state, SVSDP_STATE_FAULT);
}

static void names(void **unused) {
    (void)unused;
    assert_string_equal(svsdp_state_name(SVSDP_STATE_DISABLED), "DISABLED");
    assert_string_equal(svsdp_state_name(SVSDP_STATE_STOPPING), "STOPPING");
    assert_string_equal(svsdp_state_name(SVSDP_STATE_COUNT), "?");
    assert_string_equal(svsdp_state_name(-1), "?");
    assert_string_equal(svsdp_request_name(SVSDP_REQUEST_RESET_FAULT), "reset_fault");
    assert_string_equal(svsdp_request_name(SVSDP_REQUEST_QUICK_STOP), "quick_stop");
    assert_string_equal(svsdp_refusal_name(SVSDP_REFUSAL_INPUTS_NOT_READY), "INPUTS_NOT_READY");
    assert_string_equal(svsdp_refusal_name(SVSDP_REFUSAL_COUNT), "?");
    /* docs/safety.md's table: bit -> name */
    assert_string_equal(svsdp_fault_name(6), "FOLLOWING_ERROR");
    assert_string_equal(svsdp_fault_name(10), "STALE_INPUT");
    assert_string_equal(svsdp_fault_name(15), "SENSOR_STUCK");
    assert_string_equal(svsdp_fault_name(16), "?");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(init_validates),
        cmocka_unit_test(only_four_faults_may_stop_under_control),
        cmocka_unit_test(the_strongest_category_of_the_faults_wins),
        cmocka_unit_test(enable_needs_every_input_fresh),
        cmocka_unit_test(enable_is_refused_while_a_condition_is_present),
        cmocka_unit_test(a_stale_drive_status_is_not_read),
        cmocka_unit_test(ready_once_both_chambers_reached_pset_and_the_motion_rests),
        cmocka_unit_test(pressurizing_times_out),
        cmocka_unit_test(the_power_stage_must_report_enabled_in_time),
        cmocka_unit_test(the_power_stage_dropping_out_is_a_fault_at_once),
        cmocka_unit_test(the_drive_fault_bit_stops_at_once),
        cmocka_unit_test(the_speed_deviation_waits_while_the_drive_reports_its_limit),
        cmocka_unit_test(a_stale_input_while_enabled_is_stop_0),
        cmocka_unit_test(the_first_sample_after_a_gap_is_no_rate_fault),
        cmocka_unit_test(move_only_from_ready_and_within_the_end_limits),
        cmocka_unit_test(hold_and_resume),
        cmocka_unit_test(unknown_requests_are_refused_as_such),
        cmocka_unit_test(stop_requests_are_never_refused),
        cmocka_unit_test(disable_is_stop_0),
        cmocka_unit_test(quick_stop_is_stop_1_then_disabled),
        cmocka_unit_test(stop_is_stop_2_then_ready),
        cmocka_unit_test(stop_changes_nothing_where_nothing_moves),
        cmocka_unit_test(a_stop_1_fault_decelerates_then_disables),
        cmocka_unit_test(a_stop_2_fault_holds_with_the_drive_on),
        cmocka_unit_test(a_stronger_fault_takes_over_a_running_stop),
        cmocka_unit_test(a_stop_0_fault_disables_at_once_from_every_enabled_state),
        cmocka_unit_test(faults_latch_until_reset),
        cmocka_unit_test(names),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
