/* The PI step without its input checks (svsdp/pi.h), inline for the motion
 * and level controllers, which have checked its inputs. Preconditions: dt_s
 * finite and > 0, lo and hi finite, track_value finite when track != 0; the
 * error may be anything (a non-finite one fails the overflow check below:
 * kp error is not finite). svsdp_pi_step is the input checks and this. */
#ifndef SVSDP_SRC_PI_CORE_H
#define SVSDP_SRC_PI_CORE_H

#include "svsdp/pi.h"

#include "minmax.h"

static inline svsdp_real svsdp_pi_clamp(svsdp_real v, svsdp_real lo, svsdp_real hi) {
    return svsdp_fmin(svsdp_fmax(v, lo), hi);
}

static inline void svsdp_pi_hold(const svsdp_pi_state_t *state, svsdp_pi_outputs_t *out) {
    out->out = state->out;
    out->p_part = SVSDP_R(0.0);
    out->i_part = state->integral;
    out->flags = SVSDP_FLAG_INPUT_INVALID;
}

static inline void svsdp_pi_core(const svsdp_pi_params_t *params, svsdp_pi_state_t *state,
                                 const svsdp_pi_inputs_t *in, svsdp_pi_outputs_t *out) {
    /* This cycle's limits: crossed ones collapse to their midpoint, and the
     * static range always wins (lo <= hi is kept by the monotone clamp). */
    svsdp_real lo = in->lo;
    svsdp_real hi = in->hi;
    if (lo > hi) {
        lo = hi = SVSDP_R(0.5) * (lo + hi);
    }
    lo = svsdp_pi_clamp(lo, params->out_min, params->out_max);
    hi = svsdp_pi_clamp(hi, params->out_min, params->out_max);

    const svsdp_real p = params->kp * in->error;
    const svsdp_real i_used = state->integral;
    const svsdp_real raw = in->track != 0 ? in->track_value : p + i_used;
    const svsdp_real y = svsdp_pi_clamp(raw, lo, hi);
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
        svsdp_pi_hold(state, out); /* overflow of huge finite inputs */
        return;
    }
    state->integral = i_next;
    state->out = y;
    out->out = y;
    out->p_part = p;
    out->i_part = in->track != 0 ? i_next : i_used;
    out->flags = (raw < lo || raw > hi) ? (unsigned)SVSDP_FLAG_SATURATED : 0u;
}

#endif /* SVSDP_SRC_PI_CORE_H */
