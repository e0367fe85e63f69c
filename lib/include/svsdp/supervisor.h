/*
 * svsdp/supervisor.h - the drive's state machine, its monitoring and its
 * fault reactions (ros2_control / PLCopen style lifecycle, IEC 60204-1
 * stop categories).
 *
 *   DISABLED --ENABLE (inputs fresh, no fault present)--> PRESSURIZING
 *   PRESSURIZING --(both chambers have reached pset, then the pressurizing motion at rest)--> READY
 *   READY --MOVE(target)--> TRACKING --(move finished)--> READY
 *   TRACKING or READY --HOLD--> HOLD --RESUME--> TRACKING (to the interrupted
 *   move's target; at once READY again when there was none)
 *   any --DISABLE--> DISABLED (STOP 0; in FAULT the drive is disabled, the
 *   fault stays latched)
 *   READY, TRACKING --STOP--> STOPPING (category 2) --(stopped)--> READY (HOLD
 *   is stopped already: STOP leaves it HOLD)
 *   any enabled state --QUICK_STOP--> STOPPING (category 1) --(stopped)--> DISABLED
 *   any enabled state --fault--> by the fault's stop category:
 *     STOP 0: FAULT at once, drive disabled, safe outputs;
 *     STOP 1: STOPPING (quick-stop deceleration) --> FAULT, drive disabled;
 *     STOP 2: STOPPING (normal deceleration) --> FAULT holding the position
 *             with the drive enabled (PLCopen ErrorStop with power on);
 *     a stronger (lower) category arriving during a stop takes over at once
 *   READY, TRACKING, HOLD (concept none or not yet held) --FORCE(setpoint)--> FORCE (force control,
 *   svsdp/force.h) --RELEASE--> READY holding the actual position; FORCE --MOVE--> TRACKING,
 *   --HOLD--> HOLD, STOP/QUICK_STOP/DISABLE as in any enabled state; FORCE --(lost contact:
 *   the piston left the force window or moved too fast)--> STOPPING (category 2) --> READY,
 *   force_end = SVSDP_FORCE_END_CONTACT_LOST (a stop with a name, no fault)
 *   FAULT --RESET_FAULT (conditions gone)--> DISABLED (READY when holding)
 *   DISABLED does not latch a fault: ENABLE is refused (INPUTS_NOT_READY
 *   while a measurement is stale, FAULT_PRESENT while a condition is there).
 *
 * Stop requests are never refused: DISABLE, QUICK_STOP and STOP are accepted
 * in every state (where there is nothing to stop they change nothing).
 *
 * Every request is answered with a refusal code (SVSDP_REFUSAL_NONE when it
 * was accepted). Monitoring: the caller's freshness bits, the drive's status
 * (fault bit, power stage enabled in time), sensor plausibility (NaN, range,
 * rate), a model-based cross-check of the position against the piston speed
 * the pump flow implies (over windows in which the flow moves the piston
 * rather than compresses the oil), the drive's speed against its reference (not while
 * the drive reports a limit active: then it cannot follow by design), stuck
 * (bit-identical) noisy sensors, the following error, the pressurizing
 * timeout and faults reported from outside (e.g. cycle overruns). A fault is
 * latched in `faults` (bitwise OR of SVSDP_FAULT_*) and reported in the same
 * cycle. Cost: O(1).
 */
#ifndef SVSDP_SUPERVISOR_H
#define SVSDP_SUPERVISOR_H

#include "svsdp/types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    SVSDP_STATE_DISABLED = 0,
    SVSDP_STATE_PRESSURIZING = 1,
    SVSDP_STATE_READY = 2,
    SVSDP_STATE_TRACKING = 3,
    SVSDP_STATE_HOLD = 4,
    SVSDP_STATE_FAULT = 5,
    SVSDP_STATE_STOPPING = 6,      /* a controlled stop (category 1 or 2) runs */
    SVSDP_STATE_FORCE = 7          /* force control (svsdp/force.h) */
} svsdp_state_t;
#define SVSDP_STATE_COUNT 8

typedef enum {
    SVSDP_REQUEST_NONE = 0,
    SVSDP_REQUEST_ENABLE = 1,
    SVSDP_REQUEST_DISABLE = 2,     /* STOP 0: drive disabled at once, safe outputs */
    SVSDP_REQUEST_MOVE = 3,        /* with a target position */
    SVSDP_REQUEST_HOLD = 4,
    SVSDP_REQUEST_RESUME = 5,
    SVSDP_REQUEST_RESET_FAULT = 6,
    SVSDP_REQUEST_STOP = 7,        /* STOP 2: decelerate, stay enabled holding the position */
    SVSDP_REQUEST_QUICK_STOP = 8,  /* STOP 1: quick-stop deceleration, then disabled */
    SVSDP_REQUEST_FORCE = 9,       /* force control with a setpoint (N, positive pushing: extending) */
    SVSDP_REQUEST_RELEASE = 10     /* FORCE -> READY: position control at the actual position */
} svsdp_request_t;
#define SVSDP_REQUEST_COUNT 11

/* Why force control ended by itself (svsdp_supervisor_state_t.force_end). */
typedef enum {
    SVSDP_FORCE_END_NONE = 0,         /* in force control, never in it, or left by a request */
    SVSDP_FORCE_END_CONTACT_LOST = 1  /* the lost-contact monitor stopped it (STOP 2, then READY) */
} svsdp_force_end_t;

/* IEC 60204-1 stop categories (the fault reaction of each fault). */
typedef enum { SVSDP_STOP_0 = 0, SVSDP_STOP_1 = 1, SVSDP_STOP_2 = 2 } svsdp_stop_category_t;

typedef enum {
    SVSDP_REFUSAL_NONE = 0,            /* accepted (or no request) */
    SVSDP_REFUSAL_NOT_IN_THIS_STATE = 1,
    SVSDP_REFUSAL_FAULT_PRESENT = 2,   /* a fault condition is present now */
    SVSDP_REFUSAL_TARGET_INVALID = 3,  /* NaN/inf target (a MOVE's position, a FORCE's setpoint) */
    SVSDP_REFUSAL_UNKNOWN_REQUEST = 4,
    SVSDP_REFUSAL_IN_FAULT = 5,        /* a request other than a stop or RESET_FAULT while in FAULT */
    SVSDP_REFUSAL_INPUTS_NOT_READY = 6,  /* a measurement has not arrived or is stale */
    SVSDP_REFUSAL_TARGET_BEYOND_LIMIT = 7, /* outside the software end limits (MOVE) or the force range (FORCE) */
    SVSDP_REFUSAL_MOVE_LIMIT_INVALID = 8   /* a MOVE's own speed/acceleration/jerk limit out of range (controller) */
} svsdp_refusal_t;
#define SVSDP_REFUSAL_COUNT 9

enum {
    SVSDP_FAULT_SENSOR_INVALID = 1,    /* a NaN/inf measurement */
    SVSDP_FAULT_POSITION_RANGE = 2,
    SVSDP_FAULT_PRESSURE_RANGE = 4,
    SVSDP_FAULT_SPEED_RANGE = 8,
    SVSDP_FAULT_POSITION_RATE = 16,
    SVSDP_FAULT_PRESSURE_RATE = 32,
    SVSDP_FAULT_FOLLOWING_ERROR = 64,
    SVSDP_FAULT_PRESSURIZE_TIMEOUT = 128,
    SVSDP_FAULT_EXTERNAL = 256,        /* reported by the caller (e.g. cycle overruns) */
    SVSDP_FAULT_CONTROL_INVALID = 512, /* a control block reported a non-finite value */
    SVSDP_FAULT_STALE_INPUT = 1024,    /* a measurement not refreshed in time (inputs' stale bits) */
    SVSDP_FAULT_DRIVE_FAULT = 2048,    /* the drive reports a fault (SVSDP_DRIVE_FAULT) */
    SVSDP_FAULT_DRIVE_NOT_READY = 4096, /* the power stage did not report enabled in time, or dropped out */
    SVSDP_FAULT_POSITION_FROZEN = 8192, /* the position does not follow the pump flow */
    SVSDP_FAULT_SPEED_DEVIATION = 16384, /* the drive does not follow its speed reference */
    SVSDP_FAULT_SENSOR_STUCK = 32768   /* a noisy sensor bit-identical for too long */
};
#define SVSDP_FAULT_COUNT 16

/* Faults that leave nothing to control a deceleration with (a measurement
 * or the drive is gone or wrong): their reaction is always STOP 0. The
 * number is SENSOR_INVALID | POSITION_RANGE | SPEED_RANGE | POSITION_RATE |
 * PRESSURE_RATE | CONTROL_INVALID | STALE_INPUT | DRIVE_FAULT |
 * DRIVE_NOT_READY | POSITION_FROZEN | SPEED_DEVIATION | SENSOR_STUCK
 * (checked in supervisor.c); a plain number so that bindings read it. */
#define SVSDP_FAULTS_STOP0_ONLY 65083

/* Bits of the inputs' `stale`: a measurement that has not arrived yet or
 * was not refreshed within the caller's timeout (its value is the last
 * good one). The same bits in `held`: a measurement not refreshed in this
 * cycle but still within the timeout (a frame a cycle or two late): the
 * rate checks then measure over the time since its last refresh, the
 * position cross-check waits for a fresh position, the stuck check skips
 * it. */
enum {
    SVSDP_STALE_DRIVE = 1,       /* motor speed and drive status */
    SVSDP_STALE_PRESSURES = 2,   /* chamber pressures */
    SVSDP_STALE_POSITION = 4     /* position */
};

/* Bits of the inputs' `drive_status` (the DBC's DriveFeedback.Status bits
 * 0 to 2 have these values). */
enum {
    SVSDP_DRIVE_ENABLED = 1,     /* the power stage reports enabled */
    SVSDP_DRIVE_FAULT = 2,       /* the drive reports a fault */
    SVSDP_DRIVE_LIMIT = 4        /* a torque or acceleration limit is active: its speed may lag */
};

typedef struct {
    svsdp_real x_min_m, x_max_m;           /* plausible position */
    svsdp_real p_min_Pa, p_max_Pa;         /* plausible chamber pressure, gauge */
    svsdp_real speed_max_radps;            /* plausible |motor speed| */
    svsdp_real position_rate_max_mps;      /* plausible |dx/dt| between samples */
    svsdp_real pressure_rate_max_Paps;     /* plausible |dp/dt| between samples */
    svsdp_real following_error_max_m;      /* |x_ref - x| limit when enabled */
    svsdp_real pset_Pa;                    /* PRESSURIZING -> READY threshold */
    svsdp_real pressurize_timeout_s;       /* > 0 */
    svsdp_real target_min_m, target_max_m; /* software end limits: allowed MOVE targets */
    svsdp_real drive_enable_timeout_s;     /* > 0: the power stage reports enabled within this time */
    svsdp_real drive_lag_s;                /* > 0: first-order model of the speed loop */
    svsdp_real speed_deviation_radps;      /* > 0: |speed - model| allowed ... */
    svsdp_real speed_deviation_time_s;     /* > 0: ... for at most this long */
    svsdp_real crosscheck_speed_min_radps; /* > 0: the position cross-check runs above this |speed| */
    svsdp_real crosscheck_displacement_m;  /* > 0: window: implied displacement compared at a time */
    svsdp_real crosscheck_ratio_min;       /* (0, 1): measured / implied displacement allowed ... */
    svsdp_real crosscheck_ratio_max;       /* (1, inf): ... within these bounds */
    svsdp_real crosscheck_pressure_min_Pa; /* a window in which pA fell below this gauge pressure is
                                              inconclusive: near tank pressure the anti-cavitation
                                              valve feeds A and the air makes the oil soft */
    svsdp_real position_stuck_time_s;      /* >= 0: bit-identical position allowed this long (0: off) */
    svsdp_real pressure_stuck_time_s;      /* >= 0: the same for each pressure (0: off) */
    unsigned stop1_faults, stop2_faults;   /* SVSDP_FAULT_* reacting with STOP 1 / STOP 2 (disjoint,
                                              none of SVSDP_FAULTS_STOP0_ONLY); all others STOP 0 */
    svsdp_real force_min_N, force_max_N;   /* allowed FORCE setpoints, force_min_N < 0 < force_max_N */
} svsdp_supervisor_params_t;

typedef struct {
    int32_t state;               /* svsdp_state_t */
    unsigned faults;             /* latched SVSDP_FAULT_* bits */
    svsdp_real time_in_state_s;
    svsdp_real last_x_m, last_pA_Pa, last_pB_Pa;  /* the last refreshed samples */
    svsdp_real last_x_age_s, last_p_age_s;       /* time since them */
    int have_last;               /* the rate checks need one earlier sample */
    int32_t stop_category;       /* svsdp_stop_category_t: STOPPING: of the stop; FAULT: of the reaction */
    int stop_for_fault;          /* STOPPING: 1 when a fault reaction, 0 when a request */
    int fault_holding;           /* FAULT with the drive enabled, holding (a STOP 2 reaction) */
    int pset_reached;            /* PRESSURIZING: both chambers have been at pset at once */
    int32_t force_end;           /* svsdp_force_end_t: why force control last ended by itself; NONE again
                                    at the next FORCE or ENABLE */
    /* monitors */
    svsdp_real drive_wait_s;     /* time enabled without the power stage reporting enabled */
    int drive_was_ready;         /* it has reported enabled since the drive was enabled */
    svsdp_real wm_model_radps;   /* the speed the drive model expects */
    svsdp_real deviation_s;      /* how long |speed - model| has exceeded the tolerance */
    int window_open;             /* position cross-check window */
    svsdp_real window_x0_m, window_pump_m, window_compression_m;
    svsdp_real window_pA_min_Pa;  /* the lowest pA in the window */
    svsdp_real stuck_s[3];       /* how long x, pA, pB have been bit-identical */
} svsdp_supervisor_state_t;

typedef struct {
    svsdp_real x_m, pA_Pa, pB_Pa, wm_radps;  /* measurements */
    unsigned stale;              /* SVSDP_STALE_* */
    unsigned held;               /* SVSDP_STALE_* bits: not refreshed this cycle (within the timeout) */
    unsigned drive_status;       /* SVSDP_DRIVE_* */
    svsdp_real wm_ref_radps;     /* the speed reference the drive got last cycle */
    svsdp_real pump_velocity_mps; /* the piston speed the flow into A implies (pumps less valve A) ... */
    svsdp_real compression_velocity_mps; /* ... of which this much compresses the oil instead (V_A/beta dpA/dt / Ap) */
    svsdp_real following_error_m;
    int following_suspended;     /* the pressure limit holds the motion back */
    int move_finished;           /* the trajectory is at rest at its target */
    int contact_lost;            /* FORCE: the lost-contact monitor (svsdp/force.h) fired */
    int stopped;                 /* the trajectory is at rest (STOPPING: the stop's; PRESSURIZING: the
                                    pressurizing motion's, back at its centre) */
    unsigned external_faults;    /* SVSDP_FAULT_* bits from the caller */
    unsigned control_faults;     /* SVSDP_FAULT_CONTROL_INVALID from the blocks */
    svsdp_real dt_s;
} svsdp_supervisor_inputs_t;

/* SVSDP_OK, SVSDP_E_NULL or SVSDP_E_PARAM; starts DISABLED, no faults. */
int svsdp_supervisor_init(const svsdp_supervisor_params_t *params, svsdp_supervisor_state_t *state);

/* Which fault conditions the measurements show now (not latched),
 * including this cycle's sample in the monitors' windows and timers. */
unsigned svsdp_supervisor_check(const svsdp_supervisor_params_t *params, const svsdp_supervisor_state_t *state,
                                const svsdp_supervisor_inputs_t *in);

/* svsdp_supervisor_check that also writes to *advanced the state with this
 * cycle's sample in the monitors, which svsdp_supervisor_step would compute
 * again (for svsdp_supervisor_step_advanced). advanced may be state itself
 * (the monitors advance in place, no copy) when no request is to be applied
 * before the step. */
unsigned svsdp_supervisor_check_advance(const svsdp_supervisor_params_t *params,
                                        const svsdp_supervisor_state_t *state, const svsdp_supervisor_inputs_t *in,
                                        svsdp_supervisor_state_t *advanced);

/* Apply a request (an svsdp_request_t value; target: the position for MOVE,
 * the force setpoint in N for FORCE, else unused) against
 * the current state, the inputs' stale bits and `present` (the conditions
 * svsdp_supervisor_check reported this cycle). Returns the refusal code
 * (UNKNOWN_REQUEST for a value that is no request); on SVSDP_REFUSAL_NONE
 * the state may have changed. The request is an int32_t like the struct
 * fields (svsdp/types.h): an enum parameter would truncate an unknown code
 * where enums are short (1 byte with arm-none-eabi-gcc). */
svsdp_refusal_t svsdp_supervisor_request(const svsdp_supervisor_params_t *params, svsdp_supervisor_state_t *state,
                                         int32_t request, svsdp_real target_m, unsigned stale,
                                         unsigned present);

/* Monitoring memory, fault reactions and automatic transitions for one
 * cycle; `present` as above. Returns the state after the cycle. */
svsdp_state_t svsdp_supervisor_step(const svsdp_supervisor_params_t *params, svsdp_supervisor_state_t *state,
                                    const svsdp_supervisor_inputs_t *in, unsigned present);

/* svsdp_supervisor_step with the monitors from this cycle's
 * svsdp_supervisor_check_advance (same inputs) instead of advanced again:
 * the same result, at half the monitors' cost, provided the state is still
 * the one that check saw (no request accepted in between). */
svsdp_state_t svsdp_supervisor_step_advanced(const svsdp_supervisor_params_t *params,
                                             svsdp_supervisor_state_t *state,
                                             const svsdp_supervisor_state_t *advanced,
                                             const svsdp_supervisor_inputs_t *in, unsigned present);

/* The stop category of the faults in `faults` (the strongest: the lowest). */
svsdp_stop_category_t svsdp_supervisor_reaction(const svsdp_supervisor_params_t *params, unsigned faults);

/* 1 when the drive's power stage is to be enabled in this state. */
int svsdp_supervisor_drive_enabled(const svsdp_supervisor_state_t *state);

/* Names for logs and status ("?" when unknown): a state, a request (as the
 * configs spell them: "enable", ...), a refusal, a fault bit index 0..15. */
const char *svsdp_state_name(int state);
const char *svsdp_request_name(int request);
const char *svsdp_refusal_name(int refusal);
const char *svsdp_fault_name(int bit);

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_SUPERVISOR_H */
