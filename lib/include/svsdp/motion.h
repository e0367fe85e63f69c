/*
 * svsdp/motion.h - motion controller (paper section 7.2, fig. 8) with a
 * load-pressure feed-forward (docs/control.md).
 *
 *   QL = Ap (v_ref + tau a_ref + PI(x_ref - x))             velocity feed-forward + position PI
 *        - Kad(x) (pL - pL_ff - pL_load) + C_L(x) d(pL_ff)/dt   damping, load feed-forward
 *   pL_ff = (m a_ref + Bv v_ref + F_C tanh(v_ref / v_eps)) / Ap
 *   pL_load: estimate of the static load pressure (an external force such
 *            as a 20 kN weight): pL - pL_ff once it is beyond what Coulomb
 *            friction can hold (none within F_C/Ap, all beyond 2 F_C/Ap,
 *            blended between) at the first measurement; then low-passed
 *            with time constant tau_load while the reference moves (where
 *            the feed-forward knows the friction); while it stands still,
 *            moved only as far as needed to lie within F_C/Ap of pL - pL_ff
 *            (stiction hides the load within that band).
 *
 * Kad(x) gives the load-pressure loop the damping ratio zeta at the measured
 * position (scheduled, since the hydraulic stiffness triples from mid stroke
 * to the short-stroke end); C_L(x) = H VA / (beta (alpha + H)) is the
 * load-pressure capacitance. tau advances the feed-forward by the drive's
 * lag. The PI output is a velocity correction (m/s); its integrator carries
 * the leakage and is never reset by the controller. Without pL_load the
 * damping term would ask Kad pL for a static load (1.3e-3 m^3/s at 20 kN,
 * more than the pumps deliver): the damping is meant for the load-pressure
 * dynamics only, so it acts on the deviation from the static load.
 * Cost: O(1), one sqrt and one tanh per step.
 */
#ifndef SVSDP_MOTION_H
#define SVSDP_MOTION_H

#include "svsdp/decoupler.h"
#include "svsdp/pi.h"
#include "svsdp/types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    svsdp_real bulk_modulus_Pa;      /* design beta for C_L and Kad */
    svsdp_real moving_mass_kg;       /* estimate for the feed-forward and Kad */
    svsdp_real viscous_friction_Nspm;  /* estimate, >= 0 */
    svsdp_real coulomb_friction_N;   /* estimate, >= 0 */
    svsdp_real friction_velocity_mps;  /* v_eps of the tanh, > 0 */
    svsdp_real damping_ratio;        /* zeta of the load-pressure loop, (0, 2] */
    svsdp_real drive_lag_s;          /* tau, >= 0 */
    svsdp_real ql_max_m3ps;          /* |QL| limit (the speed limit as flow), > 0 */
    svsdp_real load_time_constant_s; /* tau_load of the static load estimate, > 0 */
    svsdp_pi_params_t position_pi;   /* kp in 1/s, ti_s, limits in m/s */
} svsdp_motion_params_t;

typedef struct {
    svsdp_pi_state_t pi;
    svsdp_real ql_m3ps;              /* last output, held on invalid input */
    svsdp_real pL_load_Pa;           /* static load pressure estimate */
    int load_known;                  /* 0 until the first valid step */
} svsdp_motion_state_t;

typedef struct {
    svsdp_real x_ref_m, v_ref_mps, a_ref_mps2, j_ref_mps3;  /* reference and its derivatives */
    svsdp_real x_m;                  /* measured position */
    svsdp_real dt_s;
    int pi_hold;                     /* +1: a bound downstream holds QL up, so the PI output may not
                                        grow; -1: may not shrink; 0: free (anti-windup of a limit
                                        applied after this block, e.g. the pressure limit) */
} svsdp_motion_inputs_t;

typedef struct {
    svsdp_real ql_m3ps;              /* load flow command, |ql| <= ql_max */
    svsdp_real error_m;              /* x_ref - x */
    svsdp_real kad_m3psPa;           /* scheduled Kad */
    svsdp_real capacitance_m3pPa;    /* C_L at x */
    svsdp_real pL_ff_Pa;             /* load-pressure feed-forward */
    svsdp_real pL_load_Pa;           /* static load pressure estimate */
    svsdp_real correction_mps;       /* PI output */
    unsigned flags;                  /* SATURATED (ql or PI), INPUT_INVALID */
} svsdp_motion_outputs_t;

/* SVSDP_OK, SVSDP_E_NULL, SVSDP_E_PARAM (any value out of its range). The
 * integrator starts at 0. */
int svsdp_motion_init(const svsdp_motion_params_t *params, svsdp_motion_state_t *state);

/* Kad and C_L at geometry g (exposed for the design and the analysis). */
void svsdp_motion_schedule(const svsdp_motion_params_t *params, const svsdp_decoupler_params_t *dec,
                           const svsdp_w2_t *g, svsdp_real *kad_m3psPa, svsdp_real *capacitance_m3pPa);

/* One cycle with the geometry and load pressure of W2; every output field
 * is written on every path. On a NaN/inf input (a real field of in or any
 * field of g; dt_s <= 0), or a result that overflows: flags = INPUT_INVALID,
 * ql_m3ps = the last flow, correction_mps = the last PI output, pL_load_Pa =
 * the estimate, error_m = kad_m3psPa = capacitance_m3pPa = pL_ff_Pa = 0; the
 * state is not touched. */
void svsdp_motion_step(const svsdp_motion_params_t *params, const svsdp_decoupler_params_t *dec,
                       svsdp_motion_state_t *state, const svsdp_w2_t *g,
                       const svsdp_motion_inputs_t *in, svsdp_motion_outputs_t *out);

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_MOTION_H */
