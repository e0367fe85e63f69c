/* PLCopen Motion Control function blocks over the controller (svsdp/plcopen.h). */
#include "svsdp/plcopen.h"

#include <stddef.h>

/* An Execute block's phase (svsdp_mc_exec_state_t.phase). */
enum { FB_IDLE = 0, FB_BUSY = 1, FB_DONE = 2, FB_ABORTED = 3, FB_ERROR = 4, FB_HELD = 5 /* MC_Stop: done, locking */ };

static void clear_command(svsdp_mc_command_t *c) {
    c->kind = SVSDP_MC_CMD_NONE;
    c->id = 0u;
    c->position_m = c->v_max_mps = c->a_max_mps2 = c->j_max_mps3 = c->force_N = SVSDP_R(0.0);
}

static unsigned new_id(svsdp_mc_axis_t *ax) {
    const unsigned id = ax->next_id;
    ax->next_id = id + 1u == 0u ? 1u : id + 1u; /* 0 means "none" */
    return id;
}

int svsdp_mc_axis_init(const svsdp_controller_params_t *p, svsdp_mc_axis_t *ax, svsdp_real x0_m) {
    if (p == NULL || ax == NULL) {
        return SVSDP_E_NULL;
    }
    const int rc = svsdp_controller_init(p, &ax->controller, x0_m);
    if (rc != SVSDP_OK) {
        return rc;
    }
    ax->limits = p->trajectory;
    ax->target_min_m = p->supervisor.target_min_m;
    ax->target_max_m = p->supervisor.target_max_m;
    ax->ctrl_state = SVSDP_STATE_DISABLED;
    ax->faults = 0u;
    ax->drive_enabled = 0;
    ax->x_m = ax->x_set_m = ax->controller.hold_x_m;
    ax->next_id = 1u;
    ax->power_enable = 0;
    ax->power_error_id = 0u;
    clear_command(&ax->pending);
    clear_command(&ax->motion);
    ax->motion_phase = SVSDP_MC_PHASE_NONE;
    ax->motion_error_id = 0u;
    ax->stop_id = 0u;
    ax->stop_phase = SVSDP_MC_PHASE_NONE;
    ax->stop_error_id = 0u;
    ax->reset_id = 0u;
    ax->reset_phase = SVSDP_MC_PHASE_NONE;
    ax->reset_error_id = 0u;
    ax->force_min_N = p->force.force_min_N;
    ax->force_max_N = p->force.force_max_N;
    ax->force_rate_Nps = p->force.rate_max_Nps;
    ax->force_rate_change_Nps2 = p->force.rate_change_Nps2;
    ax->force_N = SVSDP_R(0.0);
    ax->flags = 0u;
    ax->load_limit_active = 0;
    ax->load_limit_N = SVSDP_R(0.0);
    return SVSDP_OK;
}

static int in_progress(int32_t phase) {
    return phase == SVSDP_MC_PHASE_PREPARING || phase == SVSDP_MC_PHASE_RUNNING;
}

/* (static: calls from this file inline it even in a -fPIC build) */
static int32_t axis_state(const svsdp_mc_axis_t *ax) {
    const int32_t st = ax->ctrl_state;
    if (st == SVSDP_STATE_FAULT || ax->faults != 0u) {
        return SVSDP_MC_STATE_ERRORSTOP;
    }
    if (!ax->power_enable || st == SVSDP_STATE_DISABLED || st == SVSDP_STATE_PRESSURIZING) {
        return SVSDP_MC_STATE_DISABLED;
    }
    if (ax->stop_id != 0u) {
        return SVSDP_MC_STATE_STOPPING;
    }
    /* the command that will run, else the one running, else the controller's
     * state; SynchronizedMotion for Part 6's load blocks and FORCE */
    if (ax->pending.kind != SVSDP_MC_CMD_NONE) {
        return ax->pending.kind == SVSDP_MC_CMD_LOAD ? SVSDP_MC_STATE_SYNCHRONIZED_MOTION
                                                     : SVSDP_MC_STATE_DISCRETE_MOTION;
    }
    if (st == SVSDP_STATE_FORCE) {
        return SVSDP_MC_STATE_SYNCHRONIZED_MOTION;
    }
    if (in_progress(ax->motion_phase)) {
        return ax->motion.kind == SVSDP_MC_CMD_LOAD ? SVSDP_MC_STATE_SYNCHRONIZED_MOTION
                                                    : SVSDP_MC_STATE_DISCRETE_MOTION;
    }
    return st == SVSDP_STATE_TRACKING || st == SVSDP_STATE_STOPPING ? SVSDP_MC_STATE_DISCRETE_MOTION
                                                                    : SVSDP_MC_STATE_STANDSTILL;
}

int32_t svsdp_mc_axis_state(const svsdp_mc_axis_t *ax) {
    return axis_state(ax);
}

/* Power off or MC_Stop: every motion command loses the axis (its block
 * sees CommandAborted). */
static void abort_motion(svsdp_mc_axis_t *ax) {
    clear_command(&ax->pending);
    if (in_progress(ax->motion_phase)) {
        ax->motion.id = 0u;
        ax->motion_phase = SVSDP_MC_PHASE_NONE;
    }
}

/* What the axis step asked the controller for, to route its refusal
 * (ISSUED_MOVE: the command in control's request: MOVE, FORCE or RELEASE). */
enum { ISSUED_NONE, ISSUED_ENABLE, ISSUED_RESET, ISSUED_MOVE };

/* Part 6: the request for the command in control while it prepares, when it
 * is MC_LoadControl's or the controller is in FORCE. FORCE is taken from
 * READY, TRACKING, HOLD and FORCE (bumpless, a new setpoint in FORCE); out
 * of FORCE a move switches straight to position control and MC_Halt is a
 * RELEASE (READY holding the actual position). While a stop runs
 * (STOPPING) the command waits. */
static int fluid_request(const svsdp_mc_axis_t *ax, int32_t st, svsdp_controller_inputs_t *in) {
    if (st == SVSDP_STATE_STOPPING) {
        return ISSUED_NONE;
    }
    switch (ax->motion.kind) {
    case SVSDP_MC_CMD_LOAD:
        in->request = SVSDP_REQUEST_FORCE;
        in->force_N = ax->motion.force_N;
        break;
    case SVSDP_MC_CMD_MOVE:
        in->request = SVSDP_REQUEST_MOVE;
        in->target_m = ax->motion.position_m;
        in->move_v_max_mps = ax->motion.v_max_mps;
        in->move_a_max_mps2 = ax->motion.a_max_mps2;
        in->move_j_max_mps3 = ax->motion.j_max_mps3;
        break;
    default:
        in->request = SVSDP_REQUEST_RELEASE;
        break;
    }
    return ISSUED_MOVE;
}

void svsdp_mc_axis_step(const svsdp_controller_params_t *p, svsdp_mc_axis_t *ax, svsdp_controller_inputs_t *in,
                        svsdp_controller_outputs_t *out) {
    /* the request fields are the axis's: written in place (a copy would cost more than the rest) */
    in->request = SVSDP_REQUEST_NONE;
    in->target_m = SVSDP_R(0.0);
    in->move_v_max_mps = in->move_a_max_mps2 = in->move_j_max_mps3 = SVSDP_R(0.0);
    in->force_N = SVSDP_R(0.0);
    in->load_limit_active = ax->load_limit_active;
    in->load_limit_N = ax->load_limit_N;
    const int32_t st = ax->ctrl_state;
    int issued = ISSUED_NONE;
    if (!ax->power_enable) {
        abort_motion(ax);
        ax->stop_id = 0u;
        ax->stop_phase = SVSDP_MC_PHASE_NONE;
        ax->power_error_id = 0u;
    }
    if (!ax->power_enable && st != SVSDP_STATE_DISABLED && (st != SVSDP_STATE_FAULT || ax->drive_enabled)) {
        in->request = SVSDP_REQUEST_DISABLE;
    } else if (ax->stop_phase == SVSDP_MC_PHASE_PREPARING) {
        in->request = SVSDP_REQUEST_STOP;
        ax->stop_phase = SVSDP_MC_PHASE_RUNNING;
    } else if (ax->reset_phase == SVSDP_MC_PHASE_PREPARING && st == SVSDP_STATE_FAULT) {
        in->request = SVSDP_REQUEST_RESET_FAULT; /* a fault reaction's stop finishes first */
        issued = ISSUED_RESET;
    } else if (ax->power_enable && st == SVSDP_STATE_DISABLED) {
        in->request = SVSDP_REQUEST_ENABLE;
        issued = ISSUED_ENABLE;
    } else if (ax->power_enable) {
        if (ax->pending.kind != SVSDP_MC_CMD_NONE) {
            ax->motion = ax->pending;
            ax->motion_phase = SVSDP_MC_PHASE_PREPARING;
            ax->motion_error_id = 0u;
            clear_command(&ax->pending);
        }
        if (ax->motion_phase == SVSDP_MC_PHASE_PREPARING) {
            if (ax->motion.kind == SVSDP_MC_CMD_LOAD || st == SVSDP_STATE_FORCE) {
                issued = fluid_request(ax, st, in);
            } else if (st == SVSDP_STATE_TRACKING) {
                in->request = SVSDP_REQUEST_STOP; /* rest-to-rest: stop the running move first */
            } else if (st == SVSDP_STATE_READY && ax->motion.kind == SVSDP_MC_CMD_MOVE) {
                in->request = SVSDP_REQUEST_MOVE;
                in->target_m = ax->motion.position_m;
                in->move_v_max_mps = ax->motion.v_max_mps;
                in->move_a_max_mps2 = ax->motion.a_max_mps2;
                in->move_j_max_mps3 = ax->motion.j_max_mps3;
                issued = ISSUED_MOVE;
            } else if (st == SVSDP_STATE_READY) {
                ax->motion_phase = SVSDP_MC_PHASE_DONE; /* a halt at rest */
            }
        }
    }

    svsdp_controller_step(p, &ax->controller, in, out);

    const int32_t now = out->state;
    const unsigned refused = out->refusal != SVSDP_REFUSAL_NONE ? (unsigned)SVSDP_MC_ERR_REFUSAL + (unsigned)out->refusal : 0u;
    switch (issued) {
    case ISSUED_ENABLE:
        ax->power_error_id = refused;
        break;
    case ISSUED_RESET:
        ax->reset_phase = refused != 0u ? SVSDP_MC_PHASE_ERROR : SVSDP_MC_PHASE_DONE;
        ax->reset_error_id = refused;
        if (refused == 0u) {
            ax->stop_id = 0u; /* a reset axis is not locked by a stop the fault ended */
        }
        break;
    case ISSUED_MOVE:
        ax->motion_phase = refused != 0u ? SVSDP_MC_PHASE_ERROR : SVSDP_MC_PHASE_RUNNING;
        ax->motion_error_id = refused;
        break;
    default:
        break;
    }
    if (ax->motion.kind == SVSDP_MC_CMD_LOAD && ax->motion_phase == SVSDP_MC_PHASE_RUNNING &&
        now != SVSDP_STATE_FORCE && out->faults == 0u) {
        ax->motion_phase = SVSDP_MC_PHASE_ERROR; /* the controller left FORCE itself: the lost-contact stop */
        ax->motion_error_id = SVSDP_MC_ERR_CONTACT_LOST;
    }
    if (ax->motion_phase == SVSDP_MC_PHASE_RUNNING && now == SVSDP_STATE_READY) {
        ax->motion_phase = SVSDP_MC_PHASE_DONE;
    }
    if (ax->stop_phase == SVSDP_MC_PHASE_RUNNING && now == SVSDP_STATE_READY) {
        ax->stop_phase = SVSDP_MC_PHASE_DONE;
    }
    if (now == SVSDP_STATE_FAULT || out->faults != 0u) {
        const unsigned id = (unsigned)SVSDP_MC_ERR_FAULT + out->faults; /* the mask has 16 bits */
        if (ax->pending.kind != SVSDP_MC_CMD_NONE) {
            ax->motion = ax->pending; /* posted before the fault showed */
            ax->motion_phase = SVSDP_MC_PHASE_PREPARING;
            clear_command(&ax->pending);
        }
        if (in_progress(ax->motion_phase)) {
            ax->motion_phase = SVSDP_MC_PHASE_ERROR;
            ax->motion_error_id = id;
        }
        if (in_progress(ax->stop_phase)) {
            ax->stop_phase = SVSDP_MC_PHASE_ERROR;
            ax->stop_error_id = id;
        }
    }
    ax->ctrl_state = now;
    ax->faults = out->faults;
    ax->drive_enabled = out->drive_enable;
    ax->x_m = in->x_m;
    ax->x_set_m = out->x_ref_m;
    ax->force_N = out->force_N;
    ax->flags = out->flags;
}

/* ---- Execute blocks ------------------------------------------------------ */

/* Start of a call: a result already shown goes once Execute is FALSE. */
static int exec_begin(svsdp_mc_exec_state_t *st, int execute) {
    if ((st->phase == FB_DONE || st->phase == FB_ABORTED || st->phase == FB_ERROR) && !execute) {
        st->phase = FB_IDLE;
    }
    const int rising = execute && !st->last_execute && st->phase != FB_BUSY && st->phase != FB_HELD;
    st->last_execute = execute != 0;
    return rising;
}

static void fail(svsdp_mc_exec_state_t *st, unsigned *error_id, unsigned id) {
    st->phase = FB_ERROR;
    *error_id = id;
}

/* Why a motion command cannot start in the axis's state now, or 0. */
static unsigned motion_refused(const svsdp_mc_axis_t *ax, int32_t buffer_mode) {
    if (buffer_mode != SVSDP_MC_ABORTING) {
        return SVSDP_MC_ERR_BUFFER_MODE;
    }
    switch (axis_state(ax)) {
    case SVSDP_MC_STATE_ERRORSTOP:
        return SVSDP_MC_ERR_ERRORSTOP;
    case SVSDP_MC_STATE_DISABLED:
        return SVSDP_MC_ERR_DISABLED;
    case SVSDP_MC_STATE_STOPPING:
        return SVSDP_MC_ERR_STOPPING;
    default:
        return 0u;
    }
}

/* 0 (the configured limit) or (0, limit]. */
static int limit_ok(svsdp_real v, svsdp_real limit) {
    return v >= SVSDP_R(0.0) && v <= limit;
}

/* A stop's Deceleration and Jerk: 0 or exactly the configured limits. */
static unsigned stop_dynamics_refused(const svsdp_mc_axis_t *ax, svsdp_real dec, svsdp_real jerk) {
    const int dec_ok = dec == SVSDP_R(0.0) || dec == ax->limits.a_max_mps2;
    const int jerk_ok = jerk == SVSDP_R(0.0) || jerk == ax->limits.j_max_mps3;
    return dec_ok && jerk_ok ? 0u : (unsigned)SVSDP_MC_ERR_STOP_DYNAMICS;
}

/* Check a move's inputs and post it; FB_BUSY or FB_ERROR. */
static void start_move(svsdp_mc_axis_t *ax, svsdp_mc_exec_state_t *st, unsigned *error_id, svsdp_real target_m,
                       svsdp_real v, svsdp_real a, svsdp_real d, svsdp_real j, int32_t buffer_mode) {
    const svsdp_trajectory_params_t *lim = &ax->limits;
    unsigned why = motion_refused(ax, buffer_mode);
    if (why == 0u) {
        const svsdp_real a_eff = a == SVSDP_R(0.0) ? lim->a_max_mps2 : a;
        const svsdp_real d_eff = d == SVSDP_R(0.0) ? lim->a_max_mps2 : d;
        if (!svsdp_finite(target_m)) {
            why = SVSDP_MC_ERR_POSITION;
        } else if (!(v > SVSDP_R(0.0) && v <= lim->v_max_mps)) {
            why = SVSDP_MC_ERR_VELOCITY;
        } else if (!limit_ok(a, lim->a_max_mps2)) {
            why = SVSDP_MC_ERR_ACCELERATION;
        } else if (!limit_ok(d, lim->a_max_mps2) || d_eff != a_eff) {
            why = SVSDP_MC_ERR_DECELERATION;
        } else if (!limit_ok(j, lim->j_max_mps3)) {
            why = SVSDP_MC_ERR_JERK;
        } else if (target_m < ax->target_min_m || target_m > ax->target_max_m) {
            why = SVSDP_MC_ERR_TARGET_BEYOND_LIMIT;
        }
    }
    if (why != 0u) {
        fail(st, error_id, why);
        return;
    }
    svsdp_mc_command_t *c = &ax->pending; /* a command posted earlier in this cycle is aborted */
    c->kind = SVSDP_MC_CMD_MOVE;
    c->id = st->id = new_id(ax);
    c->position_m = target_m;
    c->v_max_mps = v;
    c->a_max_mps2 = a;
    c->j_max_mps3 = j;
    st->phase = FB_BUSY;
}

/* A busy motion block's command: still posted, in control, finished, or gone. */
static void track_motion(const svsdp_mc_axis_t *ax, svsdp_mc_exec_state_t *st, unsigned *error_id) {
    if (st->phase != FB_BUSY || (ax->pending.kind != SVSDP_MC_CMD_NONE && ax->pending.id == st->id)) {
        return;
    }
    if (ax->motion.id != st->id) {
        st->phase = FB_ABORTED;
    } else if (ax->motion_phase == SVSDP_MC_PHASE_DONE) {
        st->phase = FB_DONE;
    } else if (ax->motion_phase == SVSDP_MC_PHASE_ERROR) {
        fail(st, error_id, ax->motion_error_id);
    }
}

/* The outputs of a motion block from its phase. */
#define MOTION_OUTPUTS(ax, fb)                                                             \
    do {                                                                                   \
        (fb)->busy = (fb)->st.phase == FB_BUSY;                                            \
        (fb)->active = (fb)->busy && (ax)->motion.id == (fb)->st.id;                       \
        (fb)->done = (fb)->st.phase == FB_DONE;                                            \
        (fb)->command_aborted = (fb)->st.phase == FB_ABORTED;                              \
        (fb)->error = (fb)->st.phase == FB_ERROR;                                          \
        if (!(fb)->error) {                                                                \
            (fb)->error_id = 0u;                                                           \
        }                                                                                  \
    } while (0)

void svsdp_mc_move_absolute(svsdp_mc_axis_t *ax, svsdp_mc_move_absolute_t *fb) {
    if (exec_begin(&fb->st, fb->execute)) {
        start_move(ax, &fb->st, &fb->error_id, fb->position_m, fb->velocity_mps, fb->acceleration_mps2,
                   fb->deceleration_mps2, fb->jerk_mps3, fb->buffer_mode);
    }
    track_motion(ax, &fb->st, &fb->error_id);
    MOTION_OUTPUTS(ax, fb);
}

void svsdp_mc_move_relative(svsdp_mc_axis_t *ax, svsdp_mc_move_relative_t *fb) {
    if (exec_begin(&fb->st, fb->execute)) {
        start_move(ax, &fb->st, &fb->error_id, ax->x_set_m + fb->distance_m, fb->velocity_mps,
                   fb->acceleration_mps2, fb->deceleration_mps2, fb->jerk_mps3, fb->buffer_mode);
    }
    track_motion(ax, &fb->st, &fb->error_id);
    MOTION_OUTPUTS(ax, fb);
}

void svsdp_mc_halt(svsdp_mc_axis_t *ax, svsdp_mc_halt_t *fb) {
    if (exec_begin(&fb->st, fb->execute)) {
        unsigned why = motion_refused(ax, fb->buffer_mode);
        if (why == 0u) {
            why = stop_dynamics_refused(ax, fb->deceleration_mps2, fb->jerk_mps3);
        }
        if (why != 0u) {
            fail(&fb->st, &fb->error_id, why);
        } else {
            clear_command(&ax->pending);
            ax->pending.kind = SVSDP_MC_CMD_HALT;
            ax->pending.id = fb->st.id = new_id(ax);
            fb->st.phase = FB_BUSY;
        }
    }
    track_motion(ax, &fb->st, &fb->error_id);
    MOTION_OUTPUTS(ax, fb);
}

void svsdp_mc_stop(svsdp_mc_axis_t *ax, svsdp_mc_stop_t *fb) {
    svsdp_mc_exec_state_t *st = &fb->st;
    if (st->phase == FB_HELD && (!fb->execute || ax->stop_id != st->id)) {
        if (ax->stop_id == st->id) {
            ax->stop_id = 0u; /* Done and Execute FALSE: Stopping -> Standstill */
        }
        st->phase = fb->execute ? FB_DONE : FB_IDLE;
    }
    if (exec_begin(st, fb->execute)) {
        const int32_t state = axis_state(ax);
        unsigned why = state == SVSDP_MC_STATE_ERRORSTOP  ? (unsigned)SVSDP_MC_ERR_ERRORSTOP
                       : state == SVSDP_MC_STATE_DISABLED ? (unsigned)SVSDP_MC_ERR_DISABLED
                       : ax->stop_id != 0u                ? (unsigned)SVSDP_MC_ERR_STOP_ACTIVE
                                                          : 0u;
        if (why == 0u) {
            why = stop_dynamics_refused(ax, fb->deceleration_mps2, fb->jerk_mps3);
        }
        if (why != 0u) {
            fail(st, &fb->error_id, why);
        } else {
            abort_motion(ax);
            ax->stop_id = st->id = new_id(ax);
            ax->stop_phase = SVSDP_MC_PHASE_PREPARING;
            ax->stop_error_id = 0u;
            st->phase = FB_BUSY;
        }
    }
    if (st->phase == FB_BUSY) {
        if (ax->stop_id != st->id) {
            st->phase = FB_ABORTED; /* power off */
        } else if (ax->stop_phase == SVSDP_MC_PHASE_DONE) {
            st->phase = fb->execute ? FB_HELD : FB_DONE;
            if (!fb->execute) {
                ax->stop_id = 0u; /* Execute fell while stopping: Done once, the axis is free */
            }
        } else if (ax->stop_phase == SVSDP_MC_PHASE_ERROR) {
            fail(st, &fb->error_id, ax->stop_error_id);
            ax->stop_id = 0u;
        }
    }
    fb->busy = st->phase == FB_BUSY || st->phase == FB_HELD; /* PLCopen's exception: the axis is locked */
    fb->active = fb->busy;
    fb->done = st->phase == FB_DONE || st->phase == FB_HELD;
    fb->command_aborted = st->phase == FB_ABORTED;
    fb->error = st->phase == FB_ERROR;
    if (!fb->error) {
        fb->error_id = 0u;
    }
}

void svsdp_mc_reset(svsdp_mc_axis_t *ax, svsdp_mc_reset_t *fb) {
    svsdp_mc_exec_state_t *st = &fb->st;
    if (exec_begin(st, fb->execute)) {
        if (axis_state(ax) != SVSDP_MC_STATE_ERRORSTOP) {
            st->phase = FB_DONE; /* nothing to reset */
        } else {
            ax->reset_id = st->id = new_id(ax);
            ax->reset_phase = SVSDP_MC_PHASE_PREPARING;
            ax->reset_error_id = 0u;
            st->phase = FB_BUSY;
        }
    }
    if (st->phase == FB_BUSY) {
        if (ax->reset_id != st->id) { /* another MC_Reset instance took over: its outcome */
            if (axis_state(ax) == SVSDP_MC_STATE_ERRORSTOP) {
                fail(st, &fb->error_id, SVSDP_MC_ERR_ERRORSTOP);
            } else {
                st->phase = FB_DONE;
            }
        } else if (ax->reset_phase == SVSDP_MC_PHASE_DONE) {
            st->phase = FB_DONE;
        } else if (ax->reset_phase == SVSDP_MC_PHASE_ERROR) {
            fail(st, &fb->error_id, ax->reset_error_id);
        }
    }
    fb->busy = st->phase == FB_BUSY;
    fb->done = st->phase == FB_DONE;
    fb->error = st->phase == FB_ERROR;
    if (!fb->error) {
        fb->error_id = 0u;
    }
}

/* ---- Enable blocks -------------------------------------------------------- */

void svsdp_mc_power(svsdp_mc_axis_t *ax, svsdp_mc_power_t *fb) {
    const int enable = fb->enable != 0;
    ax->power_enable = enable;
    const int32_t st = ax->ctrl_state;
    fb->status = ax->drive_enabled && st != SVSDP_STATE_PRESSURIZING;
    fb->error = enable && ax->power_error_id != 0u;
    fb->error_id = fb->error ? ax->power_error_id : 0u;
    fb->valid = enable && !fb->error;
    fb->busy = fb->valid && !fb->status && (st == SVSDP_STATE_DISABLED || st == SVSDP_STATE_PRESSURIZING);
}

void svsdp_mc_read_status(const svsdp_mc_axis_t *ax, svsdp_mc_read_status_t *fb) {
    const int on = fb->enable != 0;
    const int32_t s = on ? axis_state(ax) : -1;
    fb->valid = fb->busy = on;
    fb->error = 0;
    fb->error_id = 0u;
    fb->error_stop = s == SVSDP_MC_STATE_ERRORSTOP;
    fb->disabled = s == SVSDP_MC_STATE_DISABLED;
    fb->stopping = s == SVSDP_MC_STATE_STOPPING;
    fb->standstill = s == SVSDP_MC_STATE_STANDSTILL;
    fb->discrete_motion = s == SVSDP_MC_STATE_DISCRETE_MOTION;
    fb->synchronized_motion = s == SVSDP_MC_STATE_SYNCHRONIZED_MOTION;
    fb->homing = fb->continuous_motion = 0;
}

void svsdp_mc_read_actual_position(const svsdp_mc_axis_t *ax, svsdp_mc_read_actual_position_t *fb) {
    const int on = fb->enable != 0;
    const int ok = svsdp_finite(ax->x_m);
    fb->busy = on;
    fb->valid = on && ok;
    fb->error = on && !ok;
    fb->error_id = fb->error ? (unsigned)SVSDP_MC_ERR_POSITION : 0u;
    fb->position_m = fb->valid ? ax->x_m : SVSDP_R(0.0);
}

void svsdp_mc_read_axis_error(const svsdp_mc_axis_t *ax, svsdp_mc_read_axis_error_t *fb) {
    const int on = fb->enable != 0;
    fb->valid = fb->busy = on;
    fb->error = 0;
    fb->error_id = 0u;
    fb->axis_error_id = on ? ax->faults : 0u;
}

const char *svsdp_mc_state_name(int state) {
    static const char *const names[SVSDP_MC_STATE_COUNT] = {"Disabled", "Standstill", "DiscreteMotion", "Stopping",
                                                            "ErrorStop", "SynchronizedMotion"};
    return (state >= 0 && state < SVSDP_MC_STATE_COUNT) ? names[state] : "?";
}

/* ---- Fluid power (PLCopen Part 6) ----------------------------------------- */

/* A ramp input: 0 (the configured value) or exactly it (the controller's
 * setpoint ramp has one rate and one rate-change limit). */
static int ramp_ok(svsdp_real v, svsdp_real configured) {
    return v == SVSDP_R(0.0) || v == configured;
}

/* Check MC_LoadControl's inputs and post its command; FB_BUSY or FB_ERROR. */
static void start_load(svsdp_mc_axis_t *ax, svsdp_mc_load_control_t *fb) {
    const svsdp_real load = fb->load_N, window = fb->in_load_window_N;
    unsigned why = motion_refused(ax, fb->buffer_mode);
    if (why == 0u) {
        if (!svsdp_finite(load) || load < ax->force_min_N || load > ax->force_max_N) {
            why = SVSDP_MC_ERR_LOAD;
        } else if (!ramp_ok(fb->load_ramp_Nps, ax->force_rate_Nps) ||
                   !ramp_ok(fb->load_ramp_derivative_Nps2, ax->force_rate_change_Nps2)) {
            why = SVSDP_MC_ERR_LOAD_RAMP;
        } else if (!svsdp_finite(window) || window < SVSDP_R(0.0)) {
            why = SVSDP_MC_ERR_LOAD_WINDOW;
        }
    }
    if (why != 0u) {
        fail(&fb->st, &fb->error_id, why);
        return;
    }
    const svsdp_real fraction = SVSDP_R(0.02) * (load < SVSDP_R(0.0) ? -load : load);
    const svsdp_real floor_N = SVSDP_R(0.002) * ax->force_max_N;
    fb->load_set_N = load;
    fb->window_set_N = window > SVSDP_R(0.0) ? window : (fraction > floor_N ? fraction : floor_N);
    svsdp_mc_command_t *c = &ax->pending; /* a command posted earlier in this cycle is aborted */
    clear_command(c);
    c->kind = SVSDP_MC_CMD_LOAD;
    c->id = fb->st.id = new_id(ax);
    c->force_N = load;
    fb->st.phase = FB_BUSY;
}

void svsdp_mc_load_control(svsdp_mc_axis_t *ax, svsdp_mc_load_control_t *fb) {
    if (exec_begin(&fb->st, fb->execute)) {
        start_load(ax, fb);
    }
    track_motion(ax, &fb->st, &fb->error_id); /* never Done: it holds the force until aborted */
    fb->busy = fb->st.phase == FB_BUSY;
    fb->active = fb->busy && ax->motion.id == fb->st.id;
    fb->command_aborted = fb->st.phase == FB_ABORTED;
    fb->error = fb->st.phase == FB_ERROR;
    if (!fb->error) {
        fb->error_id = 0u;
    }
    const svsdp_real e = ax->force_N - fb->load_set_N;
    fb->in_load = fb->active && ax->motion_phase == SVSDP_MC_PHASE_RUNNING && e <= fb->window_set_N &&
                  -e <= fb->window_set_N;
}

void svsdp_mc_limit_load(svsdp_mc_axis_t *ax, svsdp_mc_limit_load_t *fb) {
    const int on = fb->enable != 0;
    const int ok = svsdp_finite(fb->limit_N) && fb->limit_N >= SVSDP_R(0.0);
    ax->load_limit_active = on;
    ax->load_limit_N = ok ? fb->limit_N : SVSDP_R(0.0); /* invalid: the safe side, the motion yields to any load */
    fb->error = on && !ok;
    fb->error_id = fb->error ? (unsigned)SVSDP_MC_ERR_LOAD_LIMIT : 0u;
    fb->busy = on && ok;
    fb->active = fb->busy && (ax->flags & (unsigned)SVSDP_FLAG_LOAD_LIMITED) != 0u;
}
