/*
 * svsdp/supervisor.h - the drive's state machine and its monitoring
 * (ros2_control / PLCopen style lifecycle).
 *
 *   DISABLED --ENABLE--> PRESSURIZING --(lower chamber >= pset)--> READY
 *   READY --MOVE(target)--> TRACKING --(move finished)--> READY
 *   TRACKING or READY --HOLD--> HOLD --RESUME--> TRACKING (to the interrupted
 *   move's target; at once READY again when there was none)
 *   any --DISABLE--> DISABLED (not out of FAULT)
 *   any enabled state --fault--> FAULT (latched) --RESET_FAULT (conditions gone)--> DISABLED
 *   DISABLED does not latch a fault: ENABLE is refused (FAULT_PRESENT) while one is present
 *
 * Every request is answered with a refusal code (SVSDP_REFUSAL_NONE when it
 * was accepted). Monitoring: sensor plausibility (NaN, range, rate), the
 * following error, the pressurizing timeout and faults reported from outside
 * (the runtime's stale inputs). A fault is latched in `faults` (bitwise OR of
 * SVSDP_FAULT_*) and reported in the same cycle. Cost: O(1).
 */
#ifndef SVSDP_SUPERVISOR_H
#define SVSDP_SUPERVISOR_H

#include "svsdp/types.h"

typedef enum {
    SVSDP_STATE_DISABLED = 0,
    SVSDP_STATE_PRESSURIZING = 1,
    SVSDP_STATE_READY = 2,
    SVSDP_STATE_TRACKING = 3,
    SVSDP_STATE_HOLD = 4,
    SVSDP_STATE_FAULT = 5
} svsdp_state_t;

typedef enum {
    SVSDP_REQUEST_NONE = 0,
    SVSDP_REQUEST_ENABLE = 1,
    SVSDP_REQUEST_DISABLE = 2,
    SVSDP_REQUEST_MOVE = 3,        /* with a target position */
    SVSDP_REQUEST_HOLD = 4,
    SVSDP_REQUEST_RESUME = 5,
    SVSDP_REQUEST_RESET_FAULT = 6
} svsdp_request_t;

typedef enum {
    SVSDP_REFUSAL_NONE = 0,            /* accepted (or no request) */
    SVSDP_REFUSAL_NOT_IN_THIS_STATE = 1,
    SVSDP_REFUSAL_FAULT_PRESENT = 2,   /* reset while a fault condition is still present */
    SVSDP_REFUSAL_TARGET_INVALID = 3,  /* NaN/inf or outside the allowed range */
    SVSDP_REFUSAL_UNKNOWN_REQUEST = 4,
    SVSDP_REFUSAL_IN_FAULT = 5         /* any request but RESET_FAULT while in FAULT */
} svsdp_refusal_t;

enum {
    SVSDP_FAULT_SENSOR_INVALID = 1,    /* a NaN/inf measurement */
    SVSDP_FAULT_POSITION_RANGE = 2,
    SVSDP_FAULT_PRESSURE_RANGE = 4,
    SVSDP_FAULT_SPEED_RANGE = 8,
    SVSDP_FAULT_POSITION_RATE = 16,
    SVSDP_FAULT_PRESSURE_RATE = 32,
    SVSDP_FAULT_FOLLOWING_ERROR = 64,
    SVSDP_FAULT_PRESSURIZE_TIMEOUT = 128,
    SVSDP_FAULT_EXTERNAL = 256,        /* reported by the caller (e.g. stale input frames) */
    SVSDP_FAULT_CONTROL_INVALID = 512  /* a control block reported a non-finite value */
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
    svsdp_real target_min_m, target_max_m; /* allowed MOVE targets */
} svsdp_supervisor_params_t;

typedef struct {
    svsdp_state_t state;
    unsigned faults;             /* latched SVSDP_FAULT_* bits */
    svsdp_real time_in_state_s;
    svsdp_real last_x_m, last_pA_Pa, last_pB_Pa;
    int have_last;               /* the rate checks need one earlier sample */
} svsdp_supervisor_state_t;

typedef struct {
    svsdp_real x_m, pA_Pa, pB_Pa, wm_radps;  /* measurements */
    svsdp_real following_error_m;
    int move_finished;           /* the trajectory is at rest at its target */
    unsigned external_faults;    /* SVSDP_FAULT_* bits from the caller */
    unsigned control_faults;     /* SVSDP_FAULT_CONTROL_INVALID from the blocks */
    svsdp_real dt_s;
} svsdp_supervisor_inputs_t;

/* SVSDP_OK, SVSDP_E_NULL or SVSDP_E_PARAM; starts DISABLED, no faults. */
int svsdp_supervisor_init(const svsdp_supervisor_params_t *params, svsdp_supervisor_state_t *state);

/* Which fault conditions the measurements show now (not latched). */
unsigned svsdp_supervisor_check(const svsdp_supervisor_params_t *params, const svsdp_supervisor_state_t *state,
                                const svsdp_supervisor_inputs_t *in);

/* Apply a request (target only for MOVE) against the current state and
 * `present` (the conditions svsdp_supervisor_check reported this cycle).
 * Returns the refusal code; on SVSDP_REFUSAL_NONE the state has changed. */
svsdp_refusal_t svsdp_supervisor_request(const svsdp_supervisor_params_t *params, svsdp_supervisor_state_t *state,
                                         svsdp_request_t request, svsdp_real target_m, unsigned present);

/* Monitoring and automatic transitions for one cycle; `present` as above.
 * Returns the state after the cycle. */
svsdp_state_t svsdp_supervisor_step(const svsdp_supervisor_params_t *params, svsdp_supervisor_state_t *state,
                                    const svsdp_supervisor_inputs_t *in, unsigned present);

/* Name of a state, a request, a refusal (for logs); "?" when unknown. */
const char *svsdp_state_name(int state);
const char *svsdp_refusal_name(int refusal);

#endif /* SVSDP_SUPERVISOR_H */
