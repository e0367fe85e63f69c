/* The blocks' steps without their input checks, for the controller, which
 * checks the inputs once for all of them (controller.c) and calls the
 * checked public step instead when a check fails, so that every input
 * behaves as with the public steps. Each public step is its input checks
 * and its core; a core keeps the checks of what it computes (overflow of
 * huge finite inputs). Private: not installed; the archive exports the two
 * functions (svsdp_internal_*: no API, bindings/abi.py skips them). */
#ifndef SVSDP_SRC_BLOCK_CORES_H
#define SVSDP_SRC_BLOCK_CORES_H

#include "svsdp/decoupler.h"
#include "svsdp/level.h"
#include "svsdp/motion.h"

/* Nonzero when a, b, c and d are all finite: v - v is 0 for a finite v and
 * NaN for inf or NaN, so one test instead of four. */
static inline int svsdp_finite4(svsdp_real a, svsdp_real b, svsdp_real c, svsdp_real d) {
    return (a - a) + (b - b) + (c - c) + (d - d) == SVSDP_R(0.0);
}

/* svsdp_motion_step for inputs that are all finite, dt_s > 0 and g finite. */
void svsdp_internal_motion_core(const svsdp_motion_params_t *p, const svsdp_decoupler_params_t *dec,
                                svsdp_motion_state_t *state, const svsdp_w2_t *g, const svsdp_motion_inputs_t *in,
                                svsdp_motion_outputs_t *out);

/* svsdp_level_step for g finite, finite qh bounds, dt_s > 0 and a finite
 * pL_spread_Pa >= 0. */
void svsdp_internal_level_core(const svsdp_level_params_t *p, svsdp_level_state_t *state, const svsdp_w2_t *g,
                               const svsdp_level_inputs_t *in, svsdp_level_outputs_t *out);

/* svsdp_w1_core (svsdp_decoupler_w1 for g, ql and qh finite): lib/src/decoupler_core.h */
#endif /* SVSDP_SRC_BLOCK_CORES_H */
