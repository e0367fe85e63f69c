/* The drive's state machine, monitoring and fault reactions (svsdp/supervisor.h). */
#include "svsdp/supervisor.h"

#include <stddef.h>

#include "minmax.h"
#include "supervisor_core.h"

/* C99 static assertion: the number in the header is the set it names */
typedef char svsdp_stop0_only_is_the_named_set
    [(SVSDP_FAULTS_STOP0_ONLY ==
      (SVSDP_FAULT_SENSOR_INVALID | SVSDP_FAULT_POSITION_RANGE | SVSDP_FAULT_SPEED_RANGE | SVSDP_FAULT_POSITION_RATE |
       SVSDP_FAULT_PRESSURE_RATE | SVSDP_FAULT_CONTROL_INVALID | SVSDP_FAULT_STALE_INPUT | SVSDP_FAULT_DRIVE_FAULT |
       SVSDP_FAULT_DRIVE_NOT_READY | SVSDP_FAULT_POSITION_FROZEN | SVSDP_FAULT_SPEED_DEVIATION |
       SVSDP_FAULT_SENSOR_STUCK)) ? 1 : -1];

/* Conditions that exist only while the drive runs: they do not block a
 * RESET_FAULT (the drive is stopped or disabled by then). */
#define FAULTS_OF_OPERATION                                                                                  \
    ((unsigned)(SVSDP_FAULT_FOLLOWING_ERROR | SVSDP_FAULT_PRESSURIZE_TIMEOUT | SVSDP_FAULT_DRIVE_NOT_READY | \
                SVSDP_FAULT_POSITION_FROZEN | SVSDP_FAULT_SPEED_DEVIATION))

/* v - v is 0 for a finite v and NaN for inf or NaN: one test for all */
static int finite_all(const svsdp_real *v, int n) {
    svsdp_real z = SVSDP_R(0.0);
    for (int i = 0; i < n; ++i) {
        z += v[i] - v[i];
    }
    return z == SVSDP_R(0.0);
}

static void reset_monitors(svsdp_supervisor_state_t *s) {
    s->drive_wait_s = SVSDP_R(0.0);
    s->drive_was_ready = 0;
    s->wm_model_radps = SVSDP_R(0.0);
    s->deviation_s = SVSDP_R(0.0);
    s->window_open = 0;
    s->window_x0_m = s->window_pump_m = s->window_compression_m = SVSDP_R(0.0);
    s->window_pA_min_Pa = SVSDP_R(0.0);
}

int svsdp_supervisor_init(const svsdp_supervisor_params_t *p, svsdp_supervisor_state_t *s) {
    if (p == NULL || s == NULL) {
        return SVSDP_E_NULL;
    }
    const svsdp_real all[] = {p->x_min_m, p->x_max_m, p->p_min_Pa, p->p_max_Pa, p->speed_max_radps,
                              p->position_rate_max_mps, p->pressure_rate_max_Paps, p->following_error_max_m,
                              p->pset_Pa, p->pressurize_timeout_s, p->target_min_m, p->target_max_m,
                              p->drive_enable_timeout_s, p->drive_lag_s, p->speed_deviation_radps,
                              p->speed_deviation_time_s, p->crosscheck_speed_min_radps,
                              p->crosscheck_displacement_m, p->crosscheck_ratio_min, p->crosscheck_ratio_max,
                              p->crosscheck_pressure_min_Pa, p->position_stuck_time_s, p->pressure_stuck_time_s};
    const svsdp_real positive[] = {p->speed_max_radps, p->position_rate_max_mps, p->pressure_rate_max_Paps,
                                   p->following_error_max_m, p->pressurize_timeout_s, p->drive_enable_timeout_s,
                                   p->drive_lag_s, p->speed_deviation_radps, p->speed_deviation_time_s,
                                   p->crosscheck_speed_min_radps, p->crosscheck_displacement_m};
    if (!finite_all(all, (int)(sizeof all / sizeof all[0]))) {
        return SVSDP_E_PARAM;
    }
    for (size_t i = 0; i < sizeof positive / sizeof positive[0]; ++i) {
        if (!(positive[i] > SVSDP_R(0.0))) {
            return SVSDP_E_PARAM;
        }
    }
    const unsigned all_faults = (1u << SVSDP_FAULT_COUNT) - 1u;
    if (!(p->x_min_m < p->x_max_m) || !(p->p_min_Pa < p->p_max_Pa) || !(p->target_min_m <= p->target_max_m) ||
        p->target_min_m < p->x_min_m || p->target_max_m > p->x_max_m || !(p->crosscheck_ratio_min > SVSDP_R(0.0)) ||
        !(p->crosscheck_ratio_min < SVSDP_R(1.0)) || !(p->crosscheck_ratio_max > SVSDP_R(1.0)) ||
        p->position_stuck_time_s < SVSDP_R(0.0) || p->pressure_stuck_time_s < SVSDP_R(0.0) ||
        (p->stop1_faults & p->stop2_faults) != 0u || ((p->stop1_faults | p->stop2_faults) & ~all_faults) != 0u ||
        ((p->stop1_faults | p->stop2_faults) & (unsigned)SVSDP_FAULTS_STOP0_ONLY) != 0u ||
        !svsdp_finite(p->force_min_N) || !svsdp_finite(p->force_max_N) || !(p->force_min_N < SVSDP_R(0.0)) ||
        !(p->force_max_N > SVSDP_R(0.0))) {
        return SVSDP_E_PARAM;
    }
    s->state = SVSDP_STATE_DISABLED;
    s->force_end = SVSDP_FORCE_END_NONE;
    s->pset_reached = 0;
    s->faults = 0u;
    s->time_in_state_s = SVSDP_R(0.0);
    s->last_x_m = s->last_pA_Pa = s->last_pB_Pa = SVSDP_R(0.0);
    s->last_x_age_s = s->last_p_age_s = SVSDP_R(0.0);
    s->have_last = 0;
    s->stop_category = SVSDP_STOP_0;
    s->stop_for_fault = 0;
    s->fault_holding = 0;
    s->stuck_s[0] = s->stuck_s[1] = s->stuck_s[2] = SVSDP_R(0.0);
    reset_monitors(s);
    return SVSDP_OK;
}

int svsdp_supervisor_drive_enabled(const svsdp_supervisor_state_t *s) { return svsdp_drive_enabled_inline(s); }

svsdp_stop_category_t svsdp_supervisor_reaction(const svsdp_supervisor_params_t *p, unsigned faults) {
    if ((faults & ~(p->stop1_faults | p->stop2_faults)) != 0u) {
        return SVSDP_STOP_0;
    }
    return (faults & p->stop1_faults) != 0u ? SVSDP_STOP_1 : SVSDP_STOP_2;
}

/* The monitors with memory (drive power stage, speed model, position
 * cross-check, stuck sensors): advance them by this cycle's sample in s and
 * return the conditions they show. Used on a copy by check and on the state
 * by step, so that both see the same. (inline: no call in the check, whose
 * caller's live registers a call would spill) */
static inline unsigned advance_monitors(const svsdp_supervisor_params_t *p, svsdp_supervisor_state_t *s,
                                        const svsdp_supervisor_inputs_t *in) {
    unsigned f = 0u;
    const svsdp_real dt = (svsdp_finite(in->dt_s) && in->dt_s > SVSDP_R(0.0)) ? in->dt_s : SVSDP_R(0.0);
    const int drive_fresh = (in->stale & SVSDP_STALE_DRIVE) == 0u && svsdp_finite(in->wm_radps);

    /* the power stage must report enabled in time and stay enabled */
    if (svsdp_supervisor_drive_enabled(s)) {
        if (drive_fresh && (in->drive_status & SVSDP_DRIVE_ENABLED) != 0u) {
            if (!s->drive_was_ready) {
                s->wm_model_radps = in->wm_radps; /* the speed model starts from the drive */
            }
            s->drive_was_ready = 1;
            s->drive_wait_s = SVSDP_R(0.0);
        } else {
            s->drive_wait_s += dt;
            if ((s->drive_was_ready && drive_fresh) || s->drive_wait_s > p->drive_enable_timeout_s) {
                f |= SVSDP_FAULT_DRIVE_NOT_READY;
            }
        }
    } else {
        s->drive_was_ready = 0;
        s->drive_wait_s = SVSDP_R(0.0);
    }

    /* the drive's speed against a first-order model of its speed loop */
    const int running = s->drive_was_ready && drive_fresh && svsdp_finite(in->wm_ref_radps);
    if (running) {
        const svsdp_real deviation = svsdp_fabs(in->wm_radps - s->wm_model_radps);
        const int limited = (in->drive_status & SVSDP_DRIVE_LIMIT) != 0u;
        s->deviation_s = deviation > p->speed_deviation_radps && !limited ? s->deviation_s + dt : SVSDP_R(0.0);
        if (s->deviation_s > p->speed_deviation_time_s) {
            f |= SVSDP_FAULT_SPEED_DEVIATION;
        }
        s->wm_model_radps += dt / (p->drive_lag_s + dt) * (in->wm_ref_radps - s->wm_model_radps);
    } else {
        s->deviation_s = SVSDP_R(0.0);
    }

    /* the position against the displacement the pump flow implies: over a
     * window of crosscheck_displacement of pump travel, the measured travel
     * must be within the ratio bounds of the implied one (pump less
     * compression); a window in which the flow mostly compresses the oil
     * (a blocked piston, an obstacle) tells nothing and is skipped, and so
     * does one in which A came near tank pressure (the anti-cavitation
     * valve feeds A from tank, which the pump flow does not see: a piston
     * at rest from tank pressure or under a pulling load) */
    if (running && (in->stale & SVSDP_STALE_POSITION) == 0u && svsdp_finite(in->x_m) &&
        svsdp_finite(in->pump_velocity_mps) && svsdp_finite(in->compression_velocity_mps) &&
        svsdp_fabs(in->wm_radps) >= p->crosscheck_speed_min_radps) {
        if (!s->window_open) {
            s->window_open = 1;
            s->window_x0_m = in->x_m;
            s->window_pump_m = s->window_compression_m = SVSDP_R(0.0);
            s->window_pA_min_Pa = in->pA_Pa;
        } else if (svsdp_fabs(s->window_pump_m) >= p->crosscheck_displacement_m &&
                   (in->held & SVSDP_STALE_POSITION) == 0u) { /* compare with a fresh position only */
            const svsdp_real implied = s->window_pump_m - s->window_compression_m;
            /* the compression is estimated with the oil's beta; with air in
             * it the oil is up to four times softer at low pressure (air x3
             * at 5 bar), so even four times the estimate must stay below
             * half the pump's travel */
            const int conclusive = SVSDP_R(4.0) * svsdp_fabs(s->window_compression_m) <=
                                       SVSDP_R(0.5) * svsdp_fabs(s->window_pump_m) &&
                                   s->window_pA_min_Pa >= p->crosscheck_pressure_min_Pa;
            const svsdp_real ratio = (in->x_m - s->window_x0_m) / implied;
            if (conclusive && !(ratio >= p->crosscheck_ratio_min && ratio <= p->crosscheck_ratio_max)) {
                f |= SVSDP_FAULT_POSITION_FROZEN;
            }
            s->window_x0_m = in->x_m;
            s->window_pump_m = s->window_compression_m = SVSDP_R(0.0);
            s->window_pA_min_Pa = in->pA_Pa;
        }
        s->window_pA_min_Pa = svsdp_fmin(s->window_pA_min_Pa, in->pA_Pa);
        s->window_pump_m += in->pump_velocity_mps * dt;
        s->window_compression_m += in->compression_velocity_mps * dt;
    } else {
        s->window_open = 0;
    }

    /* a noisy sensor is never bit-identical for long */
    const svsdp_real value[3] = {in->x_m, in->pA_Pa, in->pB_Pa};
    const svsdp_real last[3] = {s->last_x_m, s->last_pA_Pa, s->last_pB_Pa};
    const svsdp_real limit[3] = {p->position_stuck_time_s, p->pressure_stuck_time_s, p->pressure_stuck_time_s};
    const unsigned stale_bit[3] = {SVSDP_STALE_POSITION, SVSDP_STALE_PRESSURES, SVSDP_STALE_PRESSURES};
    for (int i = 0; i < 3; ++i) {
        if ((in->held & stale_bit[i]) != 0u) {
            continue; /* the same frame as before: bit-identical by construction */
        }
        if (limit[i] > SVSDP_R(0.0) && s->have_last && (in->stale & stale_bit[i]) == 0u && value[i] == last[i]) {
            s->stuck_s[i] += dt;
            if (s->stuck_s[i] > limit[i]) {
                f |= SVSDP_FAULT_SENSOR_STUCK;
            }
        } else {
            s->stuck_s[i] = SVSDP_R(0.0);
        }
    }
    return f;
}

unsigned svsdp_supervisor_check(const svsdp_supervisor_params_t *p, const svsdp_supervisor_state_t *s,
                                const svsdp_supervisor_inputs_t *in) {
    svsdp_supervisor_state_t advanced;
    return svsdp_supervisor_check_advance(p, s, in, &advanced);
}

unsigned svsdp_supervisor_check_advance(const svsdp_supervisor_params_t *p, const svsdp_supervisor_state_t *s,
                                        const svsdp_supervisor_inputs_t *in, svsdp_supervisor_state_t *advanced) {
    if (advanced != s) {
        *advanced = *s;
    }
    unsigned f = in->external_faults | in->control_faults;
    if (in->stale != 0u) {
        f |= SVSDP_FAULT_STALE_INPUT;
    }
    if ((in->stale & SVSDP_STALE_DRIVE) == 0u && (in->drive_status & SVSDP_DRIVE_FAULT) != 0u) {
        f |= SVSDP_FAULT_DRIVE_FAULT;
    }
    const svsdp_real meas[] = {in->x_m, in->pA_Pa, in->pB_Pa, in->wm_radps};
    if (!finite_all(meas, 4)) {
        return f | SVSDP_FAULT_SENSOR_INVALID;
    }
    if (in->x_m < p->x_min_m || in->x_m > p->x_max_m) {
        f |= SVSDP_FAULT_POSITION_RANGE;
    }
    if (in->pA_Pa < p->p_min_Pa || in->pA_Pa > p->p_max_Pa || in->pB_Pa < p->p_min_Pa || in->pB_Pa > p->p_max_Pa) {
        f |= SVSDP_FAULT_PRESSURE_RANGE;
    }
    if (svsdp_fabs(in->wm_radps) > p->speed_max_radps) {
        f |= SVSDP_FAULT_SPEED_RANGE;
    }
    if (s->have_last && svsdp_finite(in->dt_s) && in->dt_s > SVSDP_R(0.0)) {
        /* over the time since the last refreshed sample (a late frame
         * carries the travel of the cycles it missed) */
        if ((in->held & SVSDP_STALE_POSITION) == 0u &&
            svsdp_fabs(in->x_m - s->last_x_m) > p->position_rate_max_mps * (s->last_x_age_s + in->dt_s)) {
            f |= SVSDP_FAULT_POSITION_RATE;
        }
        const svsdp_real dp_max = p->pressure_rate_max_Paps * (s->last_p_age_s + in->dt_s);
        if ((in->held & SVSDP_STALE_PRESSURES) == 0u &&
            (svsdp_fabs(in->pA_Pa - s->last_pA_Pa) > dp_max || svsdp_fabs(in->pB_Pa - s->last_pB_Pa) > dp_max)) {
            f |= SVSDP_FAULT_PRESSURE_RATE;
        }
    }
    /* in FORCE the position is the contact's, not a reference's: the force
     * window watches it instead */
    if (svsdp_supervisor_drive_enabled(s) && s->state != SVSDP_STATE_PRESSURIZING &&
        s->state != SVSDP_STATE_FORCE && !in->following_suspended &&
        !(svsdp_fabs(in->following_error_m) <= p->following_error_max_m)) {
        f |= SVSDP_FAULT_FOLLOWING_ERROR;
    }
    if (s->state == SVSDP_STATE_PRESSURIZING && s->time_in_state_s > p->pressurize_timeout_s) {
        f |= SVSDP_FAULT_PRESSURIZE_TIMEOUT;
    }
    /* last: s is read above before the monitors change it (advanced may be s) */
    return f | advance_monitors(p, advanced, in);
}

static void enter(svsdp_supervisor_state_t *s, int32_t next) {
    if (s->state != next) {
        s->state = next;
        s->time_in_state_s = SVSDP_R(0.0);
        s->pset_reached = 0;
    }
}

/* A controlled stop of category cat (1 or 2); a running stop keeps the
 * stronger category and becomes a fault stop when a fault asks. */
static void begin_stop(svsdp_supervisor_state_t *s, svsdp_stop_category_t cat, int for_fault) {
    if (s->state == SVSDP_STATE_STOPPING) {
        if ((int32_t)cat < s->stop_category) {
            s->stop_category = (int32_t)cat;
        }
        s->stop_for_fault |= for_fault;
        return;
    }
    enter(s, SVSDP_STATE_STOPPING);
    s->stop_category = (int32_t)cat;
    s->stop_for_fault = for_fault;
}

static svsdp_refusal_t stop_request(svsdp_supervisor_state_t *s, int32_t request) {
    const int32_t st = s->state;
    switch (request) {
    case SVSDP_REQUEST_DISABLE:
        if (st == SVSDP_STATE_FAULT) {
            s->fault_holding = 0; /* the fault stays latched */
        } else {
            enter(s, SVSDP_STATE_DISABLED);
        }
        break;
    case SVSDP_REQUEST_QUICK_STOP:
        if (st == SVSDP_STATE_FAULT) {
            s->fault_holding = 0;
        } else if (svsdp_state_enabled(st)) {
            begin_stop(s, SVSDP_STOP_1, 0);
        }
        break;
    case SVSDP_REQUEST_STOP: /* HOLD is stopped already; PRESSURIZING does not move the axis */
        if (st == SVSDP_STATE_READY || st == SVSDP_STATE_TRACKING || st == SVSDP_STATE_STOPPING ||
            st == SVSDP_STATE_FORCE) {
            begin_stop(s, SVSDP_STOP_2, 0);
        }
        break;
    default:
        break;
    }
    return SVSDP_REFUSAL_NONE;
}

svsdp_refusal_t svsdp_supervisor_request(const svsdp_supervisor_params_t *p, svsdp_supervisor_state_t *s,
                                         int32_t request, svsdp_real target_m, unsigned stale,
                                         unsigned present) {
    const int32_t st = s->state;
    if (request == SVSDP_REQUEST_NONE) {
        return SVSDP_REFUSAL_NONE;
    }
    if (request == SVSDP_REQUEST_DISABLE || request == SVSDP_REQUEST_QUICK_STOP || request == SVSDP_REQUEST_STOP) {
        return stop_request(s, request);
    }
    if (st == SVSDP_STATE_FAULT && request != SVSDP_REQUEST_RESET_FAULT) {
        return (unsigned)request < (unsigned)SVSDP_REQUEST_COUNT ? SVSDP_REFUSAL_IN_FAULT
                                                                          : SVSDP_REFUSAL_UNKNOWN_REQUEST;
    }
    switch (request) {
    case SVSDP_REQUEST_ENABLE:
        if (st != SVSDP_STATE_DISABLED) {
            return SVSDP_REFUSAL_NOT_IN_THIS_STATE;
        }
        if (stale != 0u) {
            return SVSDP_REFUSAL_INPUTS_NOT_READY;
        }
        if (present != 0u) {
            return SVSDP_REFUSAL_FAULT_PRESENT;
        }
        reset_monitors(s);
        s->force_end = SVSDP_FORCE_END_NONE;
        enter(s, SVSDP_STATE_PRESSURIZING);
        return SVSDP_REFUSAL_NONE;
    case SVSDP_REQUEST_MOVE:
        if (st != SVSDP_STATE_READY && st != SVSDP_STATE_FORCE) {
            return SVSDP_REFUSAL_NOT_IN_THIS_STATE;
        }
        if (!svsdp_finite(target_m)) {
            return SVSDP_REFUSAL_TARGET_INVALID;
        }
        if (target_m < p->target_min_m || target_m > p->target_max_m) {
            return SVSDP_REFUSAL_TARGET_BEYOND_LIMIT;
        }
        enter(s, SVSDP_STATE_TRACKING);
        return SVSDP_REFUSAL_NONE;
    case SVSDP_REQUEST_HOLD: /* stop a move, or hold the load at standstill */
        if (st != SVSDP_STATE_TRACKING && st != SVSDP_STATE_READY && st != SVSDP_STATE_FORCE) {
            return SVSDP_REFUSAL_NOT_IN_THIS_STATE;
        }
        enter(s, SVSDP_STATE_HOLD);
        return SVSDP_REFUSAL_NONE;
    case SVSDP_REQUEST_RESUME:
        if (st != SVSDP_STATE_HOLD) {
            return SVSDP_REFUSAL_NOT_IN_THIS_STATE;
        }
        enter(s, SVSDP_STATE_TRACKING);
        return SVSDP_REFUSAL_NONE;
    case SVSDP_REQUEST_FORCE: /* a new setpoint in FORCE, or a switch from position control */
        if (st != SVSDP_STATE_READY && st != SVSDP_STATE_TRACKING && st != SVSDP_STATE_HOLD &&
            st != SVSDP_STATE_FORCE) {
            return SVSDP_REFUSAL_NOT_IN_THIS_STATE;
        }
        if (!svsdp_finite(target_m)) {
            return SVSDP_REFUSAL_TARGET_INVALID;
        }
        if (target_m < p->force_min_N || target_m > p->force_max_N) {
            return SVSDP_REFUSAL_TARGET_BEYOND_LIMIT;
        }
        s->force_end = SVSDP_FORCE_END_NONE;
        enter(s, SVSDP_STATE_FORCE);
        return SVSDP_REFUSAL_NONE;
    case SVSDP_REQUEST_RELEASE:
        if (st != SVSDP_STATE_FORCE) {
            return SVSDP_REFUSAL_NOT_IN_THIS_STATE;
        }
        enter(s, SVSDP_STATE_READY);
        return SVSDP_REFUSAL_NONE;
    case SVSDP_REQUEST_RESET_FAULT:
        if (st != SVSDP_STATE_FAULT) {
            return SVSDP_REFUSAL_NOT_IN_THIS_STATE;
        }
        if (stale != 0u) {
            return SVSDP_REFUSAL_INPUTS_NOT_READY;
        }
        if ((present & ~FAULTS_OF_OPERATION) != 0u) {
            return SVSDP_REFUSAL_FAULT_PRESENT;
        }
        s->faults = 0u;
        s->stop_category = SVSDP_STOP_0;
        s->stop_for_fault = 0;
        if (s->fault_holding) {
            s->fault_holding = 0;
            enter(s, SVSDP_STATE_READY); /* PLCopen: ErrorStop -> Standstill with power on */
        } else {
            reset_monitors(s);
            enter(s, SVSDP_STATE_DISABLED);
        }
        return SVSDP_REFUSAL_NONE;
    default:
        break;
    }
    return SVSDP_REFUSAL_UNKNOWN_REQUEST;
}

/* Latch `present` and react to the faults that are new this cycle. */
static void react(const svsdp_supervisor_params_t *p, svsdp_supervisor_state_t *s, unsigned present) {
    const unsigned fresh = present & ~s->faults;
    s->faults |= present;
    if (fresh == 0u) {
        return;
    }
    const svsdp_stop_category_t cat = svsdp_supervisor_reaction(p, fresh);
    if (s->state == SVSDP_STATE_FAULT) {
        if (cat != SVSDP_STOP_2) {
            s->fault_holding = 0;
        }
    } else if (cat == SVSDP_STOP_0) {
        enter(s, SVSDP_STATE_FAULT);
        s->stop_category = SVSDP_STOP_0;
        s->fault_holding = 0;
    } else {
        begin_stop(s, cat, 1);
    }
}

/* The step; with `advanced` (the check's, the state unchanged since) the
 * monitors are taken from it instead of advanced again. */
static svsdp_state_t step(const svsdp_supervisor_params_t *p, svsdp_supervisor_state_t *s,
                          const svsdp_supervisor_state_t *advanced, const svsdp_supervisor_inputs_t *in,
                          unsigned present) {
    const svsdp_real meas[] = {in->x_m, in->pA_Pa, in->pB_Pa, in->wm_radps};
    if (advanced != NULL) {
        if (advanced != s) {
            *s = *advanced;
        }
    } else if (finite_all(meas, 4)) {
        (void)advance_monitors(p, s, in);
    }
    if (s->state != SVSDP_STATE_DISABLED && present != 0u) {
        react(p, s, present);
    }
    if (s->state == SVSDP_STATE_PRESSURIZING && in->pA_Pa >= p->pset_Pa && in->pB_Pa >= p->pset_Pa) {
        s->pset_reached = 1;
    }
    if (s->state == SVSDP_STATE_PRESSURIZING && s->pset_reached && in->stopped) {
        enter(s, SVSDP_STATE_READY);
    } else if (s->state == SVSDP_STATE_FORCE && in->contact_lost) {
        s->force_end = SVSDP_FORCE_END_CONTACT_LOST;
        begin_stop(s, SVSDP_STOP_2, 0);
    } else if (s->state == SVSDP_STATE_TRACKING && in->move_finished) {
        enter(s, SVSDP_STATE_READY);
    } else if (s->state == SVSDP_STATE_STOPPING && in->stopped) {
        if (s->stop_for_fault) {
            s->fault_holding = s->stop_category == SVSDP_STOP_2;
            enter(s, SVSDP_STATE_FAULT);
        } else {
            enter(s, s->stop_category == SVSDP_STOP_2 ? SVSDP_STATE_READY : SVSDP_STATE_DISABLED);
        }
    }
    if (svsdp_finite(in->dt_s) && in->dt_s > SVSDP_R(0.0)) {
        s->time_in_state_s += in->dt_s;
    }
    if (finite_all(meas, 3)) {
        const svsdp_real dt = (svsdp_finite(in->dt_s) && in->dt_s > SVSDP_R(0.0)) ? in->dt_s : SVSDP_R(0.0);
        if ((in->held & SVSDP_STALE_POSITION) == 0u) {
            s->last_x_m = in->x_m;
            s->last_x_age_s = SVSDP_R(0.0);
        } else {
            s->last_x_age_s += dt;
        }
        if ((in->held & SVSDP_STALE_PRESSURES) == 0u) {
            s->last_pA_Pa = in->pA_Pa;
            s->last_pB_Pa = in->pB_Pa;
            s->last_p_age_s = SVSDP_R(0.0);
        } else {
            s->last_p_age_s += dt;
        }
        /* a rate needs two fresh samples: none across a gap in the inputs */
        s->have_last = in->stale == 0u;
    }
    return (svsdp_state_t)s->state;
}

svsdp_state_t svsdp_supervisor_step(const svsdp_supervisor_params_t *p, svsdp_supervisor_state_t *s,
                                    const svsdp_supervisor_inputs_t *in, unsigned present) {
    return step(p, s, NULL, in, present);
}

svsdp_state_t svsdp_supervisor_step_advanced(const svsdp_supervisor_params_t *p, svsdp_supervisor_state_t *s,
                                             const svsdp_supervisor_state_t *advanced,
                                             const svsdp_supervisor_inputs_t *in, unsigned present) {
    return step(p, s, advanced, in, present);
}

const char *svsdp_state_name(int state) {
    static const char *const names[SVSDP_STATE_COUNT] = {"DISABLED", "PRESSURIZING", "READY", "TRACKING",
                                                         "HOLD",     "FAULT",        "STOPPING", "FORCE"};
    return (state >= 0 && state < SVSDP_STATE_COUNT) ? names[state] : "?";
}

const char *svsdp_request_name(int request) {
    static const char *const names[SVSDP_REQUEST_COUNT] = {"none",   "enable",      "disable",
                                                           "move",   "hold",        "resume",
                                                           "reset_fault", "stop",   "quick_stop",
                                                           "force",  "release"};
    return (request >= 0 && request < SVSDP_REQUEST_COUNT) ? names[request] : "?";
}

const char *svsdp_refusal_name(int refusal) {
    static const char *const names[SVSDP_REFUSAL_COUNT] = {
        "NONE",     "NOT_IN_THIS_STATE", "FAULT_PRESENT",    "TARGET_INVALID",
        "UNKNOWN_REQUEST", "IN_FAULT",   "INPUTS_NOT_READY", "TARGET_BEYOND_LIMIT",
        "MOVE_LIMIT_INVALID"};
    return (refusal >= 0 && refusal < SVSDP_REFUSAL_COUNT) ? names[refusal] : "?";
}

const char *svsdp_fault_name(int bit) {
    static const char *const names[SVSDP_FAULT_COUNT] = {
        "SENSOR_INVALID",  "POSITION_RANGE",  "PRESSURE_RANGE",     "SPEED_RANGE",
        "POSITION_RATE",   "PRESSURE_RATE",   "FOLLOWING_ERROR",    "PRESSURIZE_TIMEOUT",
        "EXTERNAL",        "CONTROL_INVALID", "STALE_INPUT",        "DRIVE_FAULT",
        "DRIVE_NOT_READY", "POSITION_FROZEN", "SPEED_DEVIATION",    "SENSOR_STUCK"};
    return (bit >= 0 && bit < SVSDP_FAULT_COUNT) ? names[bit] : "?";
}
