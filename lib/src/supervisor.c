/* The drive's state machine and monitoring (svsdp/supervisor.h). */
#include "svsdp/supervisor.h"

#include <stddef.h>

static int finite_all(const svsdp_real *v, int n) {
    for (int i = 0; i < n; ++i) {
        if (!svsdp_finite(v[i])) {
            return 0;
        }
    }
    return 1;
}

int svsdp_supervisor_init(const svsdp_supervisor_params_t *p, svsdp_supervisor_state_t *s) {
    if (p == NULL || s == NULL) {
        return SVSDP_E_NULL;
    }
    const svsdp_real all[] = {p->x_min_m, p->x_max_m, p->p_min_Pa, p->p_max_Pa, p->speed_max_radps,
                              p->position_rate_max_mps, p->pressure_rate_max_Paps, p->following_error_max_m,
                              p->pset_Pa, p->pressurize_timeout_s, p->target_min_m, p->target_max_m};
    if (!finite_all(all, (int)(sizeof all / sizeof all[0])) || !(p->x_min_m < p->x_max_m) ||
        !(p->p_min_Pa < p->p_max_Pa) || !(p->speed_max_radps > SVSDP_R(0.0)) ||
        !(p->position_rate_max_mps > SVSDP_R(0.0)) || !(p->pressure_rate_max_Paps > SVSDP_R(0.0)) ||
        !(p->following_error_max_m > SVSDP_R(0.0)) || !(p->pressurize_timeout_s > SVSDP_R(0.0)) ||
        !(p->target_min_m <= p->target_max_m) || p->target_min_m < p->x_min_m || p->target_max_m > p->x_max_m) {
        return SVSDP_E_PARAM;
    }
    s->state = SVSDP_STATE_DISABLED;
    s->faults = 0u;
    s->time_in_state_s = SVSDP_R(0.0);
    s->last_x_m = s->last_pA_Pa = s->last_pB_Pa = SVSDP_R(0.0);
    s->have_last = 0;
    return SVSDP_OK;
}

static int enabled(svsdp_state_t st) {
    return st == SVSDP_STATE_PRESSURIZING || st == SVSDP_STATE_READY || st == SVSDP_STATE_TRACKING ||
           st == SVSDP_STATE_HOLD;
}

unsigned svsdp_supervisor_check(const svsdp_supervisor_params_t *p, const svsdp_supervisor_state_t *s,
                                const svsdp_supervisor_inputs_t *in) {
    unsigned f = in->external_faults | in->control_faults;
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
        if (svsdp_fabs(in->x_m - s->last_x_m) > p->position_rate_max_mps * in->dt_s) {
            f |= SVSDP_FAULT_POSITION_RATE;
        }
        const svsdp_real dp_max = p->pressure_rate_max_Paps * in->dt_s;
        if (svsdp_fabs(in->pA_Pa - s->last_pA_Pa) > dp_max || svsdp_fabs(in->pB_Pa - s->last_pB_Pa) > dp_max) {
            f |= SVSDP_FAULT_PRESSURE_RATE;
        }
    }
    if (enabled(s->state) && s->state != SVSDP_STATE_PRESSURIZING &&
        !(svsdp_fabs(in->following_error_m) <= p->following_error_max_m)) {
        f |= SVSDP_FAULT_FOLLOWING_ERROR;
    }
    if (s->state == SVSDP_STATE_PRESSURIZING && s->time_in_state_s > p->pressurize_timeout_s) {
        f |= SVSDP_FAULT_PRESSURIZE_TIMEOUT;
    }
    return f;
}

static void enter(svsdp_supervisor_state_t *s, svsdp_state_t next) {
    if (s->state != next) {
        s->state = next;
        s->time_in_state_s = SVSDP_R(0.0);
    }
}

svsdp_refusal_t svsdp_supervisor_request(const svsdp_supervisor_params_t *p, svsdp_supervisor_state_t *s,
                                         svsdp_request_t request, svsdp_real target_m, unsigned present) {
    const svsdp_state_t st = s->state;
    if (request == SVSDP_REQUEST_NONE) {
        return SVSDP_REFUSAL_NONE;
    }
    if (st == SVSDP_STATE_FAULT && request != SVSDP_REQUEST_RESET_FAULT) {
        return (request >= SVSDP_REQUEST_ENABLE && request <= SVSDP_REQUEST_RESET_FAULT)
                   ? SVSDP_REFUSAL_IN_FAULT : SVSDP_REFUSAL_UNKNOWN_REQUEST;
    }
    switch (request) {
    case SVSDP_REQUEST_ENABLE:
        if (st != SVSDP_STATE_DISABLED) {
            return SVSDP_REFUSAL_NOT_IN_THIS_STATE;
        }
        if (present != 0u) {
            return SVSDP_REFUSAL_FAULT_PRESENT;
        }
        enter(s, SVSDP_STATE_PRESSURIZING);
        return SVSDP_REFUSAL_NONE;
    case SVSDP_REQUEST_DISABLE:
        enter(s, SVSDP_STATE_DISABLED);
        return SVSDP_REFUSAL_NONE;
    case SVSDP_REQUEST_MOVE:
        if (st != SVSDP_STATE_READY) {
            return SVSDP_REFUSAL_NOT_IN_THIS_STATE;
        }
        if (!svsdp_finite(target_m) || target_m < p->target_min_m || target_m > p->target_max_m) {
            return SVSDP_REFUSAL_TARGET_INVALID;
        }
        enter(s, SVSDP_STATE_TRACKING);
        return SVSDP_REFUSAL_NONE;
    case SVSDP_REQUEST_HOLD: /* stop a move, or hold the load at standstill */
        if (st != SVSDP_STATE_TRACKING && st != SVSDP_STATE_READY) {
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
    case SVSDP_REQUEST_RESET_FAULT:
        if (st != SVSDP_STATE_FAULT) {
            return SVSDP_REFUSAL_NOT_IN_THIS_STATE;
        }
        /* the following error and the timeout belong to the enabled states */
        if ((present & ~(unsigned)(SVSDP_FAULT_FOLLOWING_ERROR | SVSDP_FAULT_PRESSURIZE_TIMEOUT)) != 0u) {
            return SVSDP_REFUSAL_FAULT_PRESENT;
        }
        s->faults = 0u;
        enter(s, SVSDP_STATE_DISABLED);
        return SVSDP_REFUSAL_NONE;
    case SVSDP_REQUEST_NONE:
        break;
    }
    return SVSDP_REFUSAL_UNKNOWN_REQUEST;
}

svsdp_state_t svsdp_supervisor_step(const svsdp_supervisor_params_t *p, svsdp_supervisor_state_t *s,
                                    const svsdp_supervisor_inputs_t *in, unsigned present) {
    if (present != 0u && s->state != SVSDP_STATE_DISABLED) {
        s->faults |= present;
        enter(s, SVSDP_STATE_FAULT);
    } else if (s->state == SVSDP_STATE_PRESSURIZING && in->pA_Pa >= p->pset_Pa && in->pB_Pa >= p->pset_Pa) {
        enter(s, SVSDP_STATE_READY);
    } else if (s->state == SVSDP_STATE_TRACKING && in->move_finished) {
        enter(s, SVSDP_STATE_READY);
    }
    if (svsdp_finite(in->dt_s) && in->dt_s > SVSDP_R(0.0)) {
        s->time_in_state_s += in->dt_s;
    }
    const svsdp_real meas[] = {in->x_m, in->pA_Pa, in->pB_Pa};
    if (finite_all(meas, 3)) {
        s->last_x_m = in->x_m;
        s->last_pA_Pa = in->pA_Pa;
        s->last_pB_Pa = in->pB_Pa;
        s->have_last = 1;
    }
    return s->state;
}

const char *svsdp_state_name(int state) {
    static const char *const names[] = {"DISABLED", "PRESSURIZING", "READY", "TRACKING", "HOLD", "FAULT"};
    return (state >= 0 && state <= 5) ? names[state] : "?";
}

const char *svsdp_refusal_name(int refusal) {
    static const char *const names[] = {"NONE", "NOT_IN_THIS_STATE", "FAULT_PRESENT", "TARGET_INVALID",
                                        "UNKNOWN_REQUEST", "IN_FAULT"};
    return (refusal >= 0 && refusal <= 5) ? names[refusal] : "?";
}
