/* PI controller (svsdp/pi.h). */
#include "svsdp/pi.h"

#include <stddef.h>

#include "minmax.h"

static svsdp_real clamp(svsdp_real v, svsdp_real lo, svsdp_real hi) {
    return svsdp_fmin(svsdp_fmax(v, lo), hi);
}

int svsdp_pi_init(const svsdp_pi_params_t *params, svsdp_pi_state_t *state,
                  svsdp_real initial_out) {
    if (params == NULL || state == NULL) {
        return SVSDP_E_NULL;
    }
    if (!svsdp_finite(params->kp) || !svsdp_finite(params->ti_s) ||
        !svsdp_finite(params->out_min) || !svsdp_finite(params->out_max) ||
        !svsdp_finite(initial_out) || !(params->kp >= SVSDP_R(0.0)) ||
        !(params->ti_s > SVSDP_R(0.0)) || !(params->out_min < params->out_max)) {
        return SVSDP_E_PARAM;
    }
    state->out = clamp(initial_out, params->out_min, params->out_max);
    state->integral = state->out;
    return SVSDP_OK;
}

int svsdp_pi_set_integral(svsdp_pi_state_t *state, svsdp_real value) {
    if (state == NULL) {
        return SVSDP_E_NULL;
    }
    if (!svsdp_finite(value)) {
        return SVSDP_E_PARAM;
    }
    state->integral = value;
    return SVSDP_OK;
}

static void hold(const svsdp_pi_state_t *state, svsdp_pi_outputs_t *out) {
    out->out = state->out;
    out->p_part = SVSDP_R(0.0);
    out->i_part = state->integral;
    out->flags = SVSDP_FLAG_INPUT_INVALID;
}

void svsdp_pi_step(const svsdp_pi_params_t *params, svsdp_pi_state_t *state,
                   const svsdp_pi_inputs_t *in, svsdp_pi_outputs_t *out) {
    if (!svsdp_finite(in->error) || !svsdp_finite(in->dt_s) || !(in->dt_s > SVSDP_R(0.0)) ||
        !svsdp_finite(in->lo) || !svsdp_finite(in->hi) ||
        (in->track != 0 && !svsdp_finite(in->track_value))) {
        hold(state, out);
        return;
    }
    /* This cycle's limits: crossed ones collapse to their midpoint, and the
     * static range always wins (lo <= hi is kept by the monotone clamp). */
    svsdp_real lo = in->lo;
    svsdp_real hi = in->hi;
    if (lo > hi) {
        lo = hi = SVSDP_R(0.5) * (lo + hi);
    }
    lo = clamp(lo, params->out_min, params->out_max);
    hi = clamp(hi, params->out_min, params->out_max);

    const svsdp_real p = params->kp * in->error;
    const svsdp_real i_used = state->integral;
    const svsdp_real raw = in->track != 0 ? in->track_value : p + i_used;
    const svsdp_real y = clamp(raw, lo, hi);
    svsdp_real i_next;
    if (in->track != 0) {
        /* Bumpless: the next automatic p + I equals y at unchanged error. */
        i_next = y - p;
    } else {
        const svsdp_real di = p * in->dt_s / params->ti_s;
        const int sat_hi = raw > hi;
        const int sat_lo = raw < lo;
        i_next = i_used;
        if (!(sat_hi && di > SVSDP_R(0.0)) && !(sat_lo && di < SVSDP_R(0.0))) {
            i_next += di;
        }
        /* A saturated output never sits on an integral beyond its limit,
         * also when the limit just shrank: no unwinding time. */
        if (sat_hi) {
            i_next = svsdp_fmin(i_next, hi);
        } else if (sat_lo) {
            i_next = svsdp_fmax(i_next, lo);
        }
    }
    if (!svsdp_finite(p) || !svsdp_finite(raw) || !svsdp_finite(i_next)) {
        hold(state, out); /* overflow of huge finite inputs */
        return;
    }
    state->integral = i_next;
    state->out = y;
    out->out = y;
    out->p_part = p;
    out->i_part = in->track != 0 ? i_next : i_used;
    out->flags = (raw < lo || raw > hi) ? (unsigned)SVSDP_FLAG_SATURATED : 0u;
}
