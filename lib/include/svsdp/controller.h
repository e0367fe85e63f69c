/*
 * svsdp/controller.h - the SvSDP drive controller: one block composing the
 * whole library (docs/control.md "One cycle", the data flow of one cycle):
 *
 *   plausibility + requests (supervisor) -> W2 (pL, pH) -> references
 *   (trajectory, hold position, pressurizing dither) -> motion controller
 *   (QL) -> level reference + controller (QH, clamped by the feasibility
 *   bound and the valve capacity) -> SCM + W1 -> valve flow-to-command
 *   inversion -> outputs.
 *
 * With the drive disabled (DISABLED, FAULT) the outputs are the safe ones
 * (drive_enable 0, zero speed, the safe valve commands), from the very cycle
 * the state is entered; a FAULT reached by a STOP 2 reaction keeps the drive
 * enabled and holds the position. The position integrator is never reset by
 * a mode change. Gains come from svsdp_design (svsdp/design.h).
 *
 * Limits: MOVE targets outside the software end limits are refused
 * (TARGET_BEYOND_LIMIT) and a trajectory is planned to rest inside them, so
 * the axis decelerates before a limit; at ENABLE the reference starts at
 * the measured position, wherever it is. The speed reference is clamped to
 * speed_limit_radps (SVSDP_FLAG_SATURATED). Pressure limit (like PLCopen
 * MC_LimitLoad): the load flow QL is bounded so that a blocked piston brings
 * the chamber pressure to pressure_limit_Pa with time constant
 * pressure_limit_time_constant_s and no further: the motion yields before
 * the relief valves open; while it is bounded the position integrator holds,
 * the following error is not monitored and SVSDP_FLAG_PRESSURE_LIMITED is
 * set; a move's trajectory pauses meanwhile (its time stands still: the
 * move stays active and goes on where it stopped once the bound lets go).
 * Load limit (PLCopen Part 6 MC_LimitLoad): with inputs load_limit_active
 * set, QL is bounded the same way so that |F| = Ap |pL| approaches
 * load_limit_N and no further (the flow that moves the piston at its
 * measured velocity passes: only what would build pL beyond the limit is
 * cut) (SVSDP_FLAG_LOAD_LIMITED, the same pause and
 * anti-windup); a load_limit_N that is not finite or negative is taken as 0 N
 * (the motion yields to any load). Not applied in FORCE. A zeroed inputs
 * struct has no load limit. Controlled stops (STOPPING) decelerate along the trajectory's fastest
 * jerk-limited stop: with the trajectory's limits for STOP 2, with
 * quick_stop_a_mps2 / quick_stop_j_mps3 for STOP 1.
 *
 * Load hold (HOLD state, paper section 9; docs/control.md "Load hold"), by
 * the load-hold valves the drive has (load_hold_concept):
 *   NONE  the position loop holds the load with the pumps (the motor
 *         carries the load torque: about 600 W at 20 kN);
 *   POCV  once the stop has finished, the motor goes to zero speed and both
 *         proportional valves close; the pilot-operated check valves close
 *         as the lines lose pressure and trap the chambers. RESUME restarts
 *         the loops from their held states (the integrators are frozen, not
 *         reset), so the reference does not jump;
 *   PVLH  once the stop has finished, the position loop keeps holding while
 *         the load-hold valves close (hold_valve_settle_s), then the motor
 *         stops and both proportional valves close (HELD). RESUME opens the
 *         load-hold valves first with the loops running from their frozen
 *         states and starts the move only when they are open. In DISABLED
 *         and FAULT the load-hold valves are closed: the load stays clamped.
 * Force control (FORCE state, svsdp/force.h; docs/control.md "Force
 * control"): a FORCE request (setpoint force_N, N, positive extending) from
 * READY, TRACKING or HOLD (not while PVLH/POCV valves hold: refused
 * NOT_IN_THIS_STATE) switches bumplessly to the force loop: the setpoint
 * ramps from the measured force Ap pL, the loop's integral starts at the load
 * flow commanded last. A FORCE in FORCE changes the target. Leaving it
 * (RELEASE, MOVE, HOLD, STOP, QUICK_STOP, DISABLE, a fault, lost contact)
 * takes the position reference at the actual position with the motion
 * loop's static-load estimate at the present load pressure and its
 * integrator at the load flow commanded last, so neither the position
 * reference nor the speed command jumps.
 * Cost: O(1) per step; see `make bench` for instructions per step (1389 on
 * the fig. 9 replay, x86-64, gcc 12). The blocks' input checks are made once
 * per cycle here, at the controller's boundary: the measurements by the
 * supervisor (SENSOR_INVALID), dt_s, W2 and each block's other inputs
 * before its step; a block then runs without checking them again (its
 * unchecked core), and one whose inputs fail runs its checked public step,
 * so every input gives the outputs it gave with the checks in the blocks.
 * The params are checked by svsdp_controller_init only (as before): after
 * changing them, call it again.
 */
#ifndef SVSDP_CONTROLLER_H
#define SVSDP_CONTROLLER_H

#include "svsdp/decoupler.h"
#include "svsdp/force.h"
#include "svsdp/level.h"
#include "svsdp/motion.h"
#include "svsdp/supervisor.h"
#include "svsdp/trajectory.h"
#include "svsdp/types.h"
#include "svsdp/valve.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    svsdp_decoupler_params_t decoupler;
    svsdp_motion_params_t motion;
    svsdp_level_params_t level;
    svsdp_valve_params_t valve;          /* both proportional valves */
    svsdp_trajectory_params_t trajectory;
    svsdp_supervisor_params_t supervisor;
    svsdp_force_params_t force;          /* its setpoint range: supervisor.force_min_N .. force_max_N */
    svsdp_real valve_capacity_margin;  /* fraction of the full-open flow QH may ask for, (0, 1] */
    svsdp_real safe_valve_a_cmd;         /* valve commands in DISABLED and FAULT, [0, 1] */
    svsdp_real safe_valve_b_cmd;
    svsdp_real pressurize_dither_m;      /* first amplitude of the pressurizing strokes, >= 0 */
    svsdp_real pressurize_dither_max_m;  /* the amplitude grows up to this, >= pressurize_dither_m */
    svsdp_real pressurize_period_s;      /* two strokes' time: speed = 4 amplitude / period, > 0 */
    int32_t load_hold_concept;           /* svsdp_hold_concept_t */
    svsdp_real hold_valve_settle_s;      /* time the PVLH valves need to close or open, > 0 */
    svsdp_real speed_limit_radps;        /* |wm_ref| limit, > 0 */
    svsdp_real pressure_limit_Pa;        /* chamber pressure the motion yields at (gauge, below the relief), > 0 */
    svsdp_real pressure_limit_time_constant_s; /* approach to the limit of a blocked piston, > 0 */
    svsdp_real quick_stop_a_mps2;        /* STOP 1 deceleration limit, > 0 */
    svsdp_real quick_stop_j_mps3;        /* STOP 1 jerk limit, > 0 */
    svsdp_real p1_leakage_m3psPa, p2_leakage_m3psPa; /* pump leakage to tank, >= 0 (cross-check flow model) */
    svsdp_real tank_pressure_Pa;         /* gauge */
} svsdp_controller_params_t;

/* Which load-hold valves the drive has (configs/plant.yaml load_hold.concept). */
typedef enum { SVSDP_HOLD_NONE = 0, SVSDP_HOLD_POCV = 1, SVSDP_HOLD_PVLH = 2 } svsdp_hold_concept_t;

/* Where a load hold is (controller outputs hold_phase). */
typedef enum {
    SVSDP_HOLD_PHASE_OFF = 0,      /* not holding with valves (or concept NONE) */
    SVSDP_HOLD_PHASE_CLOSING = 1,  /* PVLH valves closing, the loops still hold */
    SVSDP_HOLD_PHASE_HELD = 2,     /* the valves hold; motor at zero speed */
    SVSDP_HOLD_PHASE_OPENING = 3   /* PVLH valves opening before the move resumes */
} svsdp_hold_phase_t;

typedef struct {
    svsdp_scm_state_t scm;
    svsdp_motion_state_t motion;
    svsdp_level_state_t level;
    svsdp_trajectory_state_t trajectory;
    svsdp_trajectory_outputs_t reference; /* the trajectory at this cycle's measurement time */
    svsdp_supervisor_state_t supervisor;
    svsdp_real hold_x_m;                 /* position reference when not tracking */
    svsdp_real resume_target_m;          /* target of the move a HOLD interrupted */
    svsdp_trajectory_params_t move_limits; /* the trajectory's limits for the last MOVE (RESUME too) */
    svsdp_real dither_center_m;          /* PRESSURIZING: the strokes' centre (the position at ENABLE) */
    svsdp_real dither_amplitude_m;       /* ... their amplitude */
    svsdp_real dither_deficit_Pa;        /* ... max(pset - pA, pset - pB) two strokes ago; < 0: none yet */
    int32_t dither_direction;            /* ... +1 / -1: the next stroke's side */
    int32_t dither_strokes;              /* ... strokes since the last comparison */
    svsdp_real last_x_ref_m;             /* last cycle's reference, for the following error */
    int32_t hold_phase;                  /* svsdp_hold_phase_t */
    svsdp_real hold_timer_s;             /* time in CLOSING or OPENING */
    svsdp_real last_wm_ref_radps;        /* last cycle's commands, for the monitors */
    svsdp_real last_q_av_ref_m3ps;
    int pressure_limited;                /* last cycle: +1 QL bounded by pA, -1 by pB, 0 free */
    int32_t stop_planned;                /* svsdp_stop_category_t the trajectory's stop was planned for, -1 none */
    svsdp_force_state_t force;           /* the force loop (valid in FORCE) */
    int force_active;                    /* the force loop ran last (for the switch back) */
    svsdp_real last_ql_m3ps;             /* last cycle's load flow command (bumpless switches) */
    svsdp_real velocity_mps;             /* piston velocity from the position, low-passed; kept only
                                            while a load limit is active (0 otherwise) */
} svsdp_controller_state_t;

typedef struct {
    svsdp_real x_m, pA_Pa, pB_Pa, wm_radps;  /* measurements, gauge pressures */
    svsdp_real dt_s;                         /* time since the last step, > 0 */
    int32_t request;                         /* svsdp_request_t: SVSDP_REQUEST_NONE most cycles */
    svsdp_real target_m;                     /* for SVSDP_REQUEST_MOVE */
    /* for SVSDP_REQUEST_MOVE: this move's limits, each in [0, the params'
     * trajectory limit]; 0: the params' limit (zeroed inputs move as before) */
    svsdp_real move_v_max_mps, move_a_max_mps2, move_j_max_mps3;
    svsdp_real force_N;                      /* for SVSDP_REQUEST_FORCE: setpoint, N, positive extending */
    int load_limit_active;                   /* 1: |force| limited to load_limit_N while the motion loop runs */
    svsdp_real load_limit_N;                 /* >= 0 (NaN or < 0: taken as 0 N) */
    unsigned stale;                          /* SVSDP_STALE_*: measurements not (yet) fresh */
    unsigned held;                           /* SVSDP_STALE_* bits: not refreshed this cycle, within the timeout */
    unsigned drive_status;                   /* SVSDP_DRIVE_*: the drive's enabled and fault bits */
    unsigned external_faults;                /* SVSDP_FAULT_* from the caller (e.g. overruns) */
} svsdp_controller_inputs_t;

typedef struct {
    /* actuator commands */
    int drive_enable;                        /* 1: power stage enabled */
    svsdp_real wm_ref_radps;
    svsdp_real valve_a_cmd, valve_b_cmd;     /* [0, 1] */
    svsdp_real hold_valve_a_cmd, hold_valve_b_cmd; /* PVLH openings, [0, 1]; 1 for other concepts */
    /* what the controller did (telemetry) */
    svsdp_real x_ref_m, v_ref_mps, a_ref_mps2;
    svsdp_real pL_Pa, pH_Pa, pH_ref_Pa;
    svsdp_real ql_m3ps, qh_m3ps, qh_max_m3ps;
    svsdp_real q_av_ref_m3ps, q_bv_ref_m3ps;
    svsdp_real kad_m3psPa, h;
    svsdp_real pL_load_Pa;                   /* static load pressure estimate (motion) */
    svsdp_real force_N;                      /* piston force Ap pL = AA pA - AB pB, N (the hold position's
                                                W2 on invalid measurements: 0) */
    svsdp_real force_ref_N;                  /* FORCE: the ramp's setpoint; otherwise force_N */
    int32_t force_end;                       /* svsdp_force_end_t */
    int32_t hold_phase;                      /* svsdp_hold_phase_t */
    int32_t state;                           /* svsdp_state_t */
    unsigned faults;                         /* latched SVSDP_FAULT_* */
    int32_t refusal;                         /* svsdp_refusal_t of this cycle's request */
    unsigned flags;                          /* SVSDP_FLAG_* of the blocks, ORed */
} svsdp_controller_outputs_t;

/* Check every block's parameters and start DISABLED at position x0_m.
 * SVSDP_OK, SVSDP_E_NULL or SVSDP_E_PARAM. */
int svsdp_controller_init(const svsdp_controller_params_t *params, svsdp_controller_state_t *state,
                          svsdp_real x0_m);

/* The bounds of the level flow QH for load flow ql_m3ps at geometry g and
 * chamber pressures pA_Pa, pB_Pa: qh_max is the feasibility bound (eq. 21,
 * valve flows >= 0), qh_min keeps both valve flows within
 * valve_capacity_margin of their full-open flow. Updates the SCM. */
void svsdp_controller_qh_bounds(const svsdp_controller_params_t *params, svsdp_scm_state_t *scm,
                                const svsdp_w2_t *g, svsdp_real ql_m3ps, svsdp_real pA_Pa, svsdp_real pB_Pa,
                                svsdp_real *qh_min_m3ps, svsdp_real *qh_max_m3ps);

/* One control cycle. Never fails; see the outputs' state, faults, refusal.
 * Every output field is written every cycle, on every path. A NaN/inf
 * measurement (SENSOR_INVALID) or a non-finite or non-positive dt_s (an
 * enabled controller faults: CONTROL_INVALID) runs no control block: both
 * react with STOP 0, so from that cycle the outputs are the safe ones
 * (drive_enable 0, wm_ref_radps 0, the safe valve commands, the PVLH valves
 * shut, every flow 0), with x_ref_m = the measured position (the hold
 * position when that is not finite), v_ref_mps = a_ref_mps2 = pH_ref_Pa =
 * kad_m3psPa = 0, pL_Pa, pH_Pa and h from W2 at the hold position with zero
 * pressures, pL_load_Pa the motion's estimate. A NaN target_m is read only
 * with a MOVE, which it makes refused (TARGET_INVALID); the move limits are
 * read only with a MOVE too: one that is negative, NaN/inf or above the
 * params' trajectory limit makes it refused (MOVE_LIMIT_INVALID), never
 * clamped. A RESUME replans with the interrupted move's limits. RESUME is
 * refused (NOT_IN_THIS_STATE) while the stop of a HOLD is still running.
 * The monitors (svsdp/supervisor.h) get the drive's speed and status, the
 * last cycle's speed reference and the piston speed the pump flow implies,
 * ((K1 + K2 [wm >= 0]) wm - (L1 + L2 [wm >= 0]) (pA - pT) - QAV_ref) / Ap,
 * with the part of it that compresses the oil, V_A/beta dpA/dt / Ap. */
void svsdp_controller_step(const svsdp_controller_params_t *params, svsdp_controller_state_t *state,
                           const svsdp_controller_inputs_t *in, svsdp_controller_outputs_t *out);

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_CONTROLLER_H */
