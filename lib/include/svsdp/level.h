/*
 * svsdp/level.h - pressure level control (paper section 7.1, fig. 6).
 *
 * Reference generator: the lower chamber stays at or above pset. With
 * pA = (H pL + alpha pH)/(alpha + H) and pB = (pH - pL)/(alpha + H),
 *   pH_ref = max(pL + (alpha + H) pset, ((alpha + H) pset - H pL) / alpha).
 * Controller Gc,H: second-order low-pass on eH = pH_ref - pH, then a PI
 * whose gain is scheduled with the level capacitance C_H(x) = VA (alpha + H)
 * / beta so that the loop crosses over at the same frequency at every
 * position; output QH, clamped to [qh_min, qh_max] (the feasibility bound of
 * eq. 21 and the valve capacity) with anti-windup.
 * Cost: O(1); the filter's tan() only when dt_s changes.
 */
#ifndef SVSDP_LEVEL_H
#define SVSDP_LEVEL_H

#include "svsdp/decoupler.h"
#include "svsdp/filter.h"
#include "svsdp/pi.h"
#include "svsdp/types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    svsdp_real pset_Pa;            /* minimum chamber pressure, gauge, > 0 */
    svsdp_real bulk_modulus_Pa;    /* design beta for C_H */
    svsdp_real crossover_radps;    /* loop crossover, > 0 */
    svsdp_pi_params_t pi;          /* kp = 1 (the schedule carries the gain), ti_s, limits in m^3/s */
    svsdp_lowpass2_params_t filter; /* on the error */
} svsdp_level_params_t;

typedef struct {
    svsdp_pi_state_t pi;
    svsdp_lowpass2_state_t filter;
} svsdp_level_state_t;

typedef struct {
    svsdp_real qh_min_m3ps, qh_max_m3ps; /* this cycle's bounds */
    svsdp_real dt_s;
    svsdp_real pL_spread_Pa;             /* >= 0: keep both chambers up for any pL within this of
                                            the measured one (PRESSURIZING: the strokes' friction swing) */
} svsdp_level_inputs_t;

typedef struct {
    svsdp_real pH_ref_Pa;
    svsdp_real error_Pa;           /* pH_ref - pH, before the filter */
    svsdp_real qh_m3ps;
    unsigned flags;                /* SATURATED, INPUT_INVALID */
} svsdp_level_outputs_t;

/* SVSDP_OK, SVSDP_E_NULL or SVSDP_E_PARAM. */
int svsdp_level_init(const svsdp_level_params_t *params, svsdp_level_state_t *state);

/* The level pressure reference for geometry and pressures g that keeps the
 * lower chamber at pset for any load pressure in [pL - pL_spread_Pa,
 * pL + pL_spread_Pa]. */
svsdp_real svsdp_level_reference(const svsdp_level_params_t *params, const svsdp_w2_t *g, svsdp_real pL_spread_Pa);

/* One cycle; every output field is written on every path. A NaN/inf input
 * (a field of g or in; dt_s <= 0), or a reference that overflows: flags =
 * INPUT_INVALID, pH_ref_Pa = error_Pa = 0, qh_m3ps = the last QH clamped
 * into [qh_min, qh_max] (0 when a bound is not finite); the state is not
 * touched. */
void svsdp_level_step(const svsdp_level_params_t *params, svsdp_level_state_t *state, const svsdp_w2_t *g,
                      const svsdp_level_inputs_t *in, svsdp_level_outputs_t *out);

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_LEVEL_H */
