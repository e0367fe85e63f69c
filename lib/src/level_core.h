/* The pressure level controller's step without its input checks
 * (svsdp/level.h), inline for the controller, which checks the inputs once
 * for all blocks (a call cost the arguments' structs, the spills around it
 * and its prologue: 23 instructions per controller step). svsdp_level_step
 * is the checks and svsdp_level_core; svsdp_level_reference is
 * svsdp_level_reference_inline. Private: not installed. */
#ifndef SVSDP_SRC_LEVEL_CORE_H
#define SVSDP_SRC_LEVEL_CORE_H

#include "svsdp/level.h"

#include "svsdp/limit.h"
#include "filter_core.h"
#include "minmax.h"
#include "pi_core.h"

/* svsdp_level_reference (svsdp/level.h). */
static inline svsdp_real svsdp_level_reference_inline(const svsdp_level_params_t *p, const svsdp_w2_t *g,
                                                      svsdp_real pL_spread_Pa) {
    const svsdp_real ah = g->alpha + g->h;
    const svsdp_real keep_b = g->pL_Pa + pL_spread_Pa + ah * p->pset_Pa;
    const svsdp_real keep_a = (ah * p->pset_Pa - g->h * (g->pL_Pa - pL_spread_Pa)) / g->alpha;
    return svsdp_fmax(keep_a, keep_b);
}

/* The outputs of an invalid input (svsdp/level.h); the state is not touched. */
static inline void svsdp_level_invalid(const svsdp_level_state_t *state, const svsdp_level_inputs_t *in,
                                       svsdp_level_outputs_t *out) {
    out->pH_ref_Pa = SVSDP_R(0.0);
    out->error_Pa = SVSDP_R(0.0);
    /* the last QH within this cycle's bounds; 0 when a bound is not finite */
    out->qh_m3ps = svsdp_saturate(state->pi.out, in->qh_min_m3ps, in->qh_max_m3ps, SVSDP_R(0.0), NULL);
    out->flags = SVSDP_FLAG_INPUT_INVALID;
}

/* svsdp_level_step for g finite, finite qh bounds, dt_s > 0 and a finite
 * pL_spread_Pa >= 0; keeps the check of what it computes (overflow of huge
 * finite inputs). */
static inline void svsdp_level_core(const svsdp_level_params_t *p, svsdp_level_state_t *state, const svsdp_w2_t *g,
                                    const svsdp_level_inputs_t *in, svsdp_level_outputs_t *out) {
    const svsdp_real pH_ref = svsdp_level_reference_inline(p, g, in->pL_spread_Pa);
    const svsdp_real error = pH_ref - g->pH_Pa;
    if (!svsdp_finite(error)) {
        svsdp_level_invalid(state, in, out); /* overflow of huge finite inputs */
        return;
    }
    out->flags = 0u;
    out->pH_ref_Pa = pH_ref;
    out->error_Pa = error;

    svsdp_lowpass2_inputs_t fin = {out->error_Pa, in->dt_s};
    svsdp_lowpass2_outputs_t fout;
    svsdp_lowpass2_core(&p->filter, &state->filter, &fin, &fout);

    /* gain scheduled with C_H(x): the same crossover at every position */
    const svsdp_real c_h = g->volume_a_m3 * (g->alpha + g->h) / p->bulk_modulus_Pa;
    svsdp_pi_inputs_t pin;
    pin.error = p->crossover_radps * c_h * fout.y;
    pin.dt_s = in->dt_s;
    pin.lo = in->qh_min_m3ps;
    pin.hi = in->qh_max_m3ps;
    pin.track = 0;
    pin.track_value = SVSDP_R(0.0);
    svsdp_pi_outputs_t pout;
    svsdp_pi_core(&p->pi, &state->pi, &pin, &pout);
    out->qh_m3ps = pout.out;
    out->flags |= pout.flags | (fout.flags & SVSDP_FLAG_INPUT_INVALID);
}

#endif /* SVSDP_SRC_LEVEL_CORE_H */
