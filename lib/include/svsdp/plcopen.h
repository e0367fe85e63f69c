/*
 * svsdp/plcopen.h - PLCopen Motion Control (Part 1) function blocks over the
 * drive controller (svsdp/controller.h): MC_Power, MC_Reset,
 * MC_MoveAbsolute, MC_MoveRelative, MC_Halt, MC_Stop, MC_ReadStatus,
 * MC_ReadActualPosition, MC_ReadAxisError; and the fluid-power blocks of
 * Part 6 over the controller's force control: MC_LoadControl, MC_LimitLoad.
 * docs/plc.md: calling them cycle by cycle, a worked example, the
 * Structured Text declarations, sources.
 *
 * The axis (svsdp_mc_axis_t, PLCopen's AXIS_REF) owns the controller's
 * state; the controller's params stay separate and constant. One PLC cycle:
 *   1. call the blocks, each `svsdp_mc_<name>(&axis, &fb)` with its inputs
 *      set; a block reads the axis (its state as of the last axis step and
 *      the commands posted before it in this cycle) and posts its command;
 *   2. svsdp_mc_axis_step: one controller step with the request the posted
 *      commands make (at most one per cycle: power off, then MC_Stop, then
 *      MC_Reset, then power on, then the motion command), then the PLCopen
 *      state and every posted command's progress are updated. A block sees
 *      that progress at its next call.
 *
 * Axis states (MC_ReadStatus) from the controller's (svsdp/supervisor.h):
 *   ErrorStop       the controller is in FAULT, or a fault reaction's stop
 *                   runs (a fault is latched): left only by MC_Reset;
 *   Disabled        MC_Power.Enable FALSE, or DISABLED, or PRESSURIZING
 *                   (powering a hydraulic axis includes bringing both
 *                   chambers to pset: MC_Power.Busy, Status FALSE);
 *   Stopping        from MC_Stop's rising edge until its stop has ended AND
 *                   its Execute is FALSE (motion commands are refused with
 *                   SVSDP_MC_ERR_STOPPING meanwhile);
 *   SynchronizedMotion  MC_LoadControl is posted or runs, or the controller
 *                   is in FORCE (Part 6's state diagram puts the load blocks
 *                   there: the position follows the load);
 *   DiscreteMotion  a move or MC_Halt is posted or runs (TRACKING, or the
 *                   STOP 2 ramp a halt or an aborting move uses);
 *   Standstill      READY (or HOLD) otherwise.
 * Homing and ContinuousMotion do not exist here.
 *
 * Commands (BufferMode Aborting only; any other mode is refused with
 * SVSDP_MC_ERR_BUFFER_MODE): a newer motion command aborts the one in
 * control, which shows CommandAborted; so does a command overwritten in the
 * slot by a later block in the same cycle. The controller plans rest-to-rest
 * moves, so a move that aborts a running one first stops the axis with the
 * configured limits (a STOP 2 ramp, the axis stays in DiscreteMotion and the
 * new block Busy and Active), then starts. MC_Halt is that ramp on its own:
 * Done at rest (then Standstill); a move may abort it. MC_Stop is a STOP 2
 * that locks the axis (above). MC_Power.Enable FALSE is a DISABLE (STOP 0)
 * that aborts every command (an axis whose MC_Power is never called stays
 * Disabled); TRUE issues ENABLE whenever the controller is DISABLED (again
 * after an MC_Reset), until it is accepted. A fault sets
 * Error on the command in control, with ErrorID SVSDP_MC_ERR_FAULT + the
 * latched fault mask.
 *
 * Dynamics: Velocity is > 0 and at most the configured speed limit
 * (params.trajectory.v_max_mps); Acceleration, Deceleration and Jerk are 0
 * (the configured limit, as TwinCAT's and CODESYS's blocks read 0) or
 * positive up to it. The profile is symmetric: after the 0 defaults
 * Deceleration must equal Acceleration. Stops (MC_Halt, MC_Stop) always run
 * with the configured limits: their Deceleration and Jerk must be 0 or
 * exactly the configured values. Anything else is refused with an ErrorID
 * naming the input; nothing is clamped.
 *
 * Fluid power (PLCopen Part 6, docs/plc.md "Fluid power"): MC_LoadControl
 * is a motion command like a move (Aborting): it issues FORCE with its Load
 * (bumpless from READY, TRACKING or another MC_LoadControl's FORCE, which
 * changes the setpoint); it stays Busy and Active (never Done) until another
 * motion command aborts it: a move (the controller switches to position
 * control from FORCE at the actual position), MC_Halt (RELEASE: READY
 * holding the actual position, the halt Done at once), MC_Stop (a STOP 2),
 * power off. InLoad: the last measured force within its window of Load.
 * The lost-contact monitor's stop is its Error, SVSDP_MC_ERR_CONTACT_LOST.
 * MC_LimitLoad (an Enable block) sets the controller's load limit while
 * Enable holds; a move that the limit holds stays Busy and Active, its
 * trajectory paused, and is Done when it arrives.
 *
 * Block rules (PLCopen's general rules): Execute blocks start on a rising
 * edge and read their inputs then; Busy, Done, Error and CommandAborted are
 * mutually exclusive, and so are Active, Done, Error and CommandAborted -
 * except MC_Stop, whose Done is TRUE with Busy and Active while its Execute
 * holds the axis. A result (Done, Error, CommandAborted) stays until
 * Execute is FALSE and is shown for at least one call when Execute fell
 * earlier; a rising edge while Busy is ignored. Enable blocks work while
 * Enable is TRUE (Valid; Busy for MC_Power while powering) and clear their
 * outputs when it is FALSE. A block instance starts zeroed (memset or
 * `= {0}`); one instance drives one axis.
 *
 * The axis copies the trajectory and target limits from the params at
 * init: init it again if the params change. Cost: every block O(1), 30 to
 * 50 instructions; the axis step is one controller step and about 65
 * instructions more (x86-64, gcc 12: MC_Power + MC_MoveAbsolute +
 * MC_ReadStatus + the axis step cost about 204 instructions per cycle over the
 * bare controller step, `make bench`). No heap, no globals.
 */
#ifndef SVSDP_PLCOPEN_H
#define SVSDP_PLCOPEN_H

#include "svsdp/controller.h"
#include "svsdp/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* PLCopen axis states (those this axis has). */
typedef enum {
    SVSDP_MC_STATE_DISABLED = 0,
    SVSDP_MC_STATE_STANDSTILL = 1,
    SVSDP_MC_STATE_DISCRETE_MOTION = 2,
    SVSDP_MC_STATE_STOPPING = 3,
    SVSDP_MC_STATE_ERRORSTOP = 4,
    SVSDP_MC_STATE_SYNCHRONIZED_MOTION = 5 /* force control (MC_LoadControl) */
} svsdp_mc_state_t;
#define SVSDP_MC_STATE_COUNT 6

/* MC_BufferMode, numbered as PLCopen's (and TwinCAT's, CODESYS's) enum. */
typedef enum {
    SVSDP_MC_ABORTING = 0,
    SVSDP_MC_BUFFERED = 1,
    SVSDP_MC_BLENDING_LOW = 2,
    SVSDP_MC_BLENDING_PREVIOUS = 3,
    SVSDP_MC_BLENDING_NEXT = 4,
    SVSDP_MC_BLENDING_HIGH = 5
} svsdp_mc_buffer_mode_t;

/* ErrorID: the layer's own codes (below 256), the controller's refusal of
 * the request a command made (SVSDP_MC_ERR_REFUSAL + svsdp_refusal_t), or
 * the faults that stopped it (SVSDP_MC_ERR_FAULT + the latched SVSDP_FAULT_*
 * mask, which MC_ReadAxisError returns on its own). */
enum {
    SVSDP_MC_ERR_NONE = 0,
    SVSDP_MC_ERR_BUFFER_MODE = 1,      /* BufferMode other than Aborting */
    SVSDP_MC_ERR_POSITION = 2,         /* Position or Distance NaN/inf (or the target is) */
    SVSDP_MC_ERR_VELOCITY = 3,         /* Velocity <= 0, NaN/inf or above the configured limit */
    SVSDP_MC_ERR_ACCELERATION = 4,     /* Acceleration < 0, NaN/inf or above the configured limit */
    SVSDP_MC_ERR_DECELERATION = 5,     /* Deceleration as Acceleration, or not equal to it (after the 0 defaults) */
    SVSDP_MC_ERR_JERK = 6,             /* Jerk < 0, NaN/inf or above the configured limit */
    SVSDP_MC_ERR_STOP_DYNAMICS = 7,    /* MC_Halt/MC_Stop Deceleration or Jerk neither 0 nor the configured value */
    SVSDP_MC_ERR_DISABLED = 8,         /* the axis is Disabled (not powered, or still pressurizing) */
    SVSDP_MC_ERR_STOPPING = 9,         /* MC_Stop locks the axis (Stopping) */
    SVSDP_MC_ERR_ERRORSTOP = 10,       /* the axis is in ErrorStop: MC_Reset first */
    SVSDP_MC_ERR_STOP_ACTIVE = 11,     /* another MC_Stop instance already locks the axis */
    SVSDP_MC_ERR_TARGET_BEYOND_LIMIT = 12, /* the target is outside the software end limits */
    SVSDP_MC_ERR_LOAD = 13,            /* MC_LoadControl Load NaN/inf or outside the force range (N) */
    SVSDP_MC_ERR_LOAD_RAMP = 14,       /* LoadRamp or LoadRampDerivative neither 0 nor the configured value */
    SVSDP_MC_ERR_LOAD_WINDOW = 15,     /* MC_LoadControl InLoad window < 0 or NaN/inf */
    SVSDP_MC_ERR_CONTACT_LOST = 16,    /* the lost-contact monitor stopped force control (a STOP 2, no fault) */
    SVSDP_MC_ERR_LOAD_LIMIT = 17       /* MC_LimitLoad Limit < 0 or NaN/inf (the axis then yields at 0 N) */
};
#define SVSDP_MC_ERR_REFUSAL 256
#define SVSDP_MC_ERR_FAULT 65536

/* What a posted command is (the axis's command slot). A new kind adds a
 * value here, its payload fields to svsdp_mc_command_t and its case in the
 * axis step (as LOAD did: fluid_request in plcopen.c); the other kinds do
 * not change. */
typedef enum {
    SVSDP_MC_CMD_NONE = 0,
    SVSDP_MC_CMD_MOVE = 1,   /* to position_m with the limits */
    SVSDP_MC_CMD_HALT = 2,   /* a STOP 2 ramp that leaves the axis free (RELEASE from FORCE) */
    SVSDP_MC_CMD_LOAD = 3    /* force control at force_N (MC_LoadControl) */
} svsdp_mc_command_kind_t;

/* Where the command in control of the motion is. */
typedef enum {
    SVSDP_MC_PHASE_NONE = 0,
    SVSDP_MC_PHASE_PREPARING = 1, /* stopping the previous motion first (rest-to-rest planner) */
    SVSDP_MC_PHASE_RUNNING = 2,   /* the controller accepted it */
    SVSDP_MC_PHASE_DONE = 3,
    SVSDP_MC_PHASE_ERROR = 4      /* refused or stopped by a fault: see error_id */
} svsdp_mc_phase_t;

/* A motion command: posted by a block, taken by the axis step. */
typedef struct {
    int32_t kind;                  /* svsdp_mc_command_kind_t; NONE: the slot is empty */
    unsigned id;                   /* the posting block's command number (never 0) */
    svsdp_real position_m;         /* MOVE: absolute target */
    svsdp_real v_max_mps;          /* MOVE: limits, 0: the configured ones */
    svsdp_real a_max_mps2;
    svsdp_real j_max_mps3;
    svsdp_real force_N;            /* LOAD: the setpoint, N, positive extending */
} svsdp_mc_command_t;

/* The axis (AXIS_REF): the controller's state and what the blocks share.
 * Written by svsdp_mc_axis_init, the axis step and the blocks only. */
typedef struct {
    svsdp_controller_state_t controller;
    svsdp_trajectory_params_t limits;   /* the configured trajectory limits (copied at init) */
    svsdp_real target_min_m, target_max_m; /* the software end limits (copied at init) */
    /* the last axis step */
    int32_t ctrl_state;                 /* svsdp_state_t */
    unsigned faults;                    /* latched SVSDP_FAULT_* */
    int drive_enabled;                  /* the drive's power stage was enabled */
    svsdp_real x_m;                     /* measured position */
    svsdp_real x_set_m;                 /* set (reference) position */
    /* the commands */
    unsigned next_id;                   /* the next command number */
    int power_enable;                   /* MC_Power.Enable at its last call */
    unsigned power_error_id;            /* the last ENABLE's refusal as an ErrorID, 0: none */
    svsdp_mc_command_t pending;         /* posted this cycle, not yet taken */
    svsdp_mc_command_t motion;          /* the command in control of the motion */
    int32_t motion_phase;               /* svsdp_mc_phase_t of `motion` */
    unsigned motion_error_id;
    unsigned stop_id;                   /* the MC_Stop command locking the axis, 0: none */
    int32_t stop_phase;                 /* svsdp_mc_phase_t: PREPARING posted, RUNNING issued, DONE at rest */
    unsigned stop_error_id;
    unsigned reset_id;                  /* the MC_Reset command posted, 0: none */
    int32_t reset_phase;                /* svsdp_mc_phase_t */
    unsigned reset_error_id;
    /* fluid power (Part 6) */
    svsdp_real force_min_N, force_max_N; /* the FORCE setpoint range (copied at init) */
    svsdp_real force_rate_Nps, force_rate_change_Nps2; /* the setpoint ramp's limits (copied at init) */
    svsdp_real force_N;                 /* the last step's piston force Ap pL, N */
    unsigned flags;                     /* the last step's SVSDP_FLAG_* */
    int load_limit_active;              /* MC_LimitLoad at its last call: passed to the controller */
    svsdp_real load_limit_N;            /* its limit, N (>= 0) */
} svsdp_mc_axis_t;

/* The state an Execute block keeps (zeroed: idle). */
typedef struct {
    int last_execute;   /* Execute at the last call */
    int32_t phase;      /* internal: idle, busy, or the result being shown */
    unsigned id;        /* the command it posted */
} svsdp_mc_exec_state_t;

typedef struct {
    int enable;                 /* in: TRUE: power the axis (level) */
    int status;                 /* out: the axis is powered: enabled and pressurized */
    int valid;                  /* out: Enable and no error */
    int busy;                   /* out: powering (DISABLED -> PRESSURIZING -> READY) */
    int error;                  /* out: the controller refused ENABLE (retried every cycle) */
    unsigned error_id;          /* out */
} svsdp_mc_power_t;

typedef struct {
    int execute;                /* in: rising edge: reset the axis's faults (ErrorStop ->) */
    int done, busy, error;      /* out */
    unsigned error_id;          /* out */
    svsdp_mc_exec_state_t st;
} svsdp_mc_reset_t;

typedef struct {
    int execute;                /* in: rising edge: start */
    svsdp_real position_m;      /* in: absolute target */
    svsdp_real velocity_mps;    /* in: > 0, <= the configured speed limit */
    svsdp_real acceleration_mps2; /* in: 0 (configured) or (0, configured] */
    svsdp_real deceleration_mps2; /* in: as acceleration; equal to it after the defaults */
    svsdp_real jerk_mps3;       /* in: 0 (configured) or (0, configured] */
    int32_t buffer_mode;        /* in: svsdp_mc_buffer_mode_t, Aborting only */
    int done, busy, active, command_aborted, error; /* out */
    unsigned error_id;          /* out */
    svsdp_mc_exec_state_t st;
} svsdp_mc_move_absolute_t;

typedef struct {
    int execute;                /* in: rising edge: start */
    svsdp_real distance_m;      /* in: from the set position at the rising edge */
    svsdp_real velocity_mps;    /* in: as svsdp_mc_move_absolute_t */
    svsdp_real acceleration_mps2;
    svsdp_real deceleration_mps2;
    svsdp_real jerk_mps3;
    int32_t buffer_mode;        /* in: svsdp_mc_buffer_mode_t, Aborting only */
    int done, busy, active, command_aborted, error; /* out */
    unsigned error_id;          /* out */
    svsdp_mc_exec_state_t st;
} svsdp_mc_move_relative_t;

typedef struct {
    int execute;                /* in: rising edge: stop, leaving the axis free */
    svsdp_real deceleration_mps2; /* in: 0 or the configured acceleration limit */
    svsdp_real jerk_mps3;       /* in: 0 or the configured jerk limit */
    int32_t buffer_mode;        /* in: svsdp_mc_buffer_mode_t, Aborting only */
    int done, busy, active, command_aborted, error; /* out */
    unsigned error_id;          /* out */
    svsdp_mc_exec_state_t st;
} svsdp_mc_halt_t;

typedef struct {
    int execute;                /* in: rising edge: stop and lock the axis while TRUE */
    svsdp_real deceleration_mps2; /* in: 0 or the configured acceleration limit */
    svsdp_real jerk_mps3;       /* in: 0 or the configured jerk limit */
    int done, busy, active, command_aborted, error; /* out */
    unsigned error_id;          /* out */
    svsdp_mc_exec_state_t st;
} svsdp_mc_stop_t;

typedef struct {
    int execute;                /* in: rising edge: force control at Load */
    svsdp_real load_N;          /* in: setpoint, N, positive extending, within the force range */
    svsdp_real load_ramp_Nps;   /* in: 0 or the configured setpoint rate limit (force.rate_max_Nps) */
    svsdp_real load_ramp_derivative_Nps2; /* in: 0 or the configured force.rate_change_Nps2 */
    svsdp_real in_load_window_N; /* in: InLoad when |force - Load| <= this; 0: 2 % of |Load|,
                                    at least 0.2 % of the force range's maximum */
    int32_t buffer_mode;        /* in: svsdp_mc_buffer_mode_t, Aborting only */
    int in_load, busy, active, command_aborted, error; /* out */
    unsigned error_id;          /* out */
    svsdp_real load_set_N, window_set_N; /* internal: Load and the window at the rising edge */
    svsdp_mc_exec_state_t st;
} svsdp_mc_load_control_t;

typedef struct {
    int enable;                 /* in: TRUE: limit |force| to limit_N during moves (level) */
    svsdp_real limit_N;         /* in: >= 0, N (read every call) */
    int busy;                   /* out: the limit is armed (Enable, no error) */
    int active;                 /* out: the limit holds the motion now (SVSDP_FLAG_LOAD_LIMITED) */
    int error;                  /* out: Limit invalid: the axis yields at 0 N meanwhile */
    unsigned error_id;          /* out */
} svsdp_mc_limit_load_t;

typedef struct {
    int enable;                 /* in */
    int valid, busy, error;     /* out */
    unsigned error_id;          /* out */
    int error_stop, disabled, stopping, homing, standstill; /* out: one TRUE while valid */
    int discrete_motion, continuous_motion, synchronized_motion;
} svsdp_mc_read_status_t;

typedef struct {
    int enable;                 /* in */
    int valid, busy, error;     /* out: error when the measured position is not finite */
    unsigned error_id;          /* out */
    svsdp_real position_m;      /* out: the measured position at the last axis step */
} svsdp_mc_read_actual_position_t;

typedef struct {
    int enable;                 /* in */
    int valid, busy, error;     /* out */
    unsigned error_id;          /* out */
    unsigned axis_error_id;     /* out: the latched SVSDP_FAULT_* mask, 0: none */
} svsdp_mc_read_axis_error_t;

/* Initialise the controller (svsdp_controller_init: DISABLED at x0_m) and
 * the axis. SVSDP_OK, SVSDP_E_NULL or SVSDP_E_PARAM. */
int svsdp_mc_axis_init(const svsdp_controller_params_t *params, svsdp_mc_axis_t *axis, svsdp_real x0_m);

/* One cycle after the blocks: one svsdp_controller_step with this cycle's
 * measurements from `in` and the arbitrated request; `out` gets the
 * controller's outputs (the actuator commands). `in` is in/out: the axis
 * writes its request, target_m and move limits into it (what it asked the
 * controller for this cycle: for logs), the rest it only reads. Never
 * fails. */
void svsdp_mc_axis_step(const svsdp_controller_params_t *params, svsdp_mc_axis_t *axis,
                        svsdp_controller_inputs_t *in, svsdp_controller_outputs_t *out);

/* The PLCopen state now (svsdp_mc_state_t), including this cycle's posts. */
int32_t svsdp_mc_axis_state(const svsdp_mc_axis_t *axis);

/* The blocks: one call per cycle each, before svsdp_mc_axis_step, on an
 * initialised axis; no pointer may be NULL (not checked, like the steps').
 * They cannot fail: a refused command is the block's Error and ErrorID. */
void svsdp_mc_power(svsdp_mc_axis_t *axis, svsdp_mc_power_t *fb);
void svsdp_mc_reset(svsdp_mc_axis_t *axis, svsdp_mc_reset_t *fb);
void svsdp_mc_move_absolute(svsdp_mc_axis_t *axis, svsdp_mc_move_absolute_t *fb);
void svsdp_mc_move_relative(svsdp_mc_axis_t *axis, svsdp_mc_move_relative_t *fb);
void svsdp_mc_halt(svsdp_mc_axis_t *axis, svsdp_mc_halt_t *fb);
void svsdp_mc_stop(svsdp_mc_axis_t *axis, svsdp_mc_stop_t *fb);
void svsdp_mc_read_status(const svsdp_mc_axis_t *axis, svsdp_mc_read_status_t *fb);
void svsdp_mc_read_actual_position(const svsdp_mc_axis_t *axis, svsdp_mc_read_actual_position_t *fb);
void svsdp_mc_read_axis_error(const svsdp_mc_axis_t *axis, svsdp_mc_read_axis_error_t *fb);
/* Fluid power (Part 6). MC_LimitLoad: one instance per axis (the last call
 * in a cycle sets the limit). Cost O(1), like the others. */
void svsdp_mc_load_control(svsdp_mc_axis_t *axis, svsdp_mc_load_control_t *fb);
void svsdp_mc_limit_load(svsdp_mc_axis_t *axis, svsdp_mc_limit_load_t *fb);

/* "Disabled", "Standstill", ... ("?" when unknown). */
const char *svsdp_mc_state_name(int state);

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_PLCOPEN_H */
