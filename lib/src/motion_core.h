/* The motion controller's step without its input checks (svsdp/motion.h),
 * inline for the controller, which checks the inputs once for all blocks
 * (a call cost the arguments' structs, the spills around it and its
 * prologue: 21 instructions per controller step). svsdp_motion_step is the
 * checks and svsdp_motion_core. Private: not installed. */
#ifndef SVSDP_SRC_MOTION_CORE_H
#define SVSDP_SRC_MOTION_CORE_H

#include "svsdp/motion.h"

#include "limit_core.h"
#include "minmax.h"
#include "pi_core.h"

/* The outputs of an invalid input (svsdp/motion.h); the state is not touched. */
static inline void svsdp_motion_invalid(const svsdp_motion_state_t *state, svsdp_motion_outputs_t *out) {
    out->ql_m3ps = state->ql_m3ps;
    out->error_m = SVSDP_R(0.0);
    out->kad_m3psPa = SVSDP_R(0.0);
    out->capacitance_m3pPa = SVSDP_R(0.0);
    out->pL_ff_Pa = SVSDP_R(0.0);
    out->pL_load_Pa = state->pL_load_Pa;
    out->correction_mps = state->pi.out;
    out->flags = SVSDP_FLAG_INPUT_INVALID;
}

/* svsdp_motion_step for inputs that are all finite, dt_s > 0 and g finite;
 * keeps the check of what it computes (overflow of huge finite inputs). */
static inline void svsdp_motion_core(const svsdp_motion_params_t *p, const svsdp_decoupler_params_t *dec,
                                     svsdp_motion_state_t *state, const svsdp_w2_t *g, const svsdp_motion_inputs_t *in,
                                     svsdp_motion_outputs_t *out) {
    /* (first: no other value is live across the libm call) */
    const svsdp_real th = svsdp_tanh(in->v_ref_mps / p->friction_velocity_mps);
    const svsdp_real ap = dec->area_a_m2;
    svsdp_real kad, cap;
    svsdp_motion_schedule(p, dec, g, &kad, &cap); /* a call: inline, 18 more instructions (spills) */

    /* Friction-and-inertia feed-forward and its rate (from the jerk). */
    const svsdp_real force = p->moving_mass_kg * in->a_ref_mps2 + p->viscous_friction_Nspm * in->v_ref_mps +
                             p->coulomb_friction_N * th;
    const svsdp_real force_rate = p->moving_mass_kg * in->j_ref_mps3 + p->viscous_friction_Nspm * in->a_ref_mps2 +
                                  p->coulomb_friction_N * (SVSDP_R(1.0) - th * th) * in->a_ref_mps2 /
                                      p->friction_velocity_mps;
    const svsdp_real pL_ff = force / ap;

    svsdp_pi_inputs_t pin;
    pin.error = in->x_ref_m - in->x_m;
    pin.dt_s = in->dt_s;
    pin.lo = in->pi_hold < 0 ? state->pi.out : p->position_pi.out_min;
    pin.hi = in->pi_hold > 0 ? state->pi.out : p->position_pi.out_max;
    pin.track = 0;
    pin.track_value = SVSDP_R(0.0);
    svsdp_pi_outputs_t pout;
    svsdp_pi_state_t pi = state->pi; /* committed below, with the rest of the state */
    /* the error and dt_s are checked above; the limits are the params'
     * (checked at init) or, held, the last output: finite when committed,
     * and when a caller wrote a NaN there the PI holds, as its own checks
     * had it */
    if (in->pi_hold == 0 || svsdp_finite(state->pi.out)) {
        svsdp_pi_core(&p->position_pi, &pi, &pin, &pout);
    } else {
        svsdp_pi_hold(&pi, &pout);
    }

    /* static load: the load pressure beyond the friction-and-inertia
     * feed-forward, low-passed with load_time_constant_s while the
     * reference moves, so that the damping acts on pL's transients only (a
     * high-pass of pL with that corner). Learnt while moving, where the
     * feed-forward knows the friction: a load that changes during a move is
     * followed (frozen, 0 -> 20 kN during a fig. 9 move gave 10 mm of
     * following error), and PRESSURIZING's strokes learn the load before
     * READY. At standstill stiction can hold anything within +-F_C/Ap of
     * the load, so the pressure tells the load only beyond that band: the
     * estimate is moved only as far as it must to lie within the band about
     * the pressure (learnt in full there, a 3.7 kN load was taken with the
     * stiction on top, and the breakaway after it missed by 1.4 mm). The first valid cycle sets it from the
     * measurement (enable under load without a bump): a pressure within
     * F_C/Ap is not taken for a load, one beyond twice that is the load in
     * full, with a linear blend between. */
    const svsdp_real pL_static = g->pL_Pa - pL_ff;
    const svsdp_real band = p->coulomb_friction_N / ap;
    const int standstill = in->v_ref_mps == SVSDP_R(0.0) && in->a_ref_mps2 == SVSDP_R(0.0);
    svsdp_real load = state->pL_load_Pa;
    svsdp_real target = pL_static;
    if (!state->load_known) {
        /* within the band not a load, beyond twice the band all of it */
        const svsdp_real weight =
            band > SVSDP_R(0.0)
                ? svsdp_fmin(svsdp_fmax((svsdp_fabs(pL_static) - band) / band, SVSDP_R(0.0)), SVSDP_R(1.0))
                : SVSDP_R(1.0);
        load = weight * pL_static;
    } else {
        if (standstill) {
            /* the load lies within the band about the pressure: move the
             * estimate only as far as it must to get there */
            target = svsdp_fmin(svsdp_fmax(load, pL_static - band), pL_static + band);
        }
        load += in->dt_s / (p->load_time_constant_s + in->dt_s) * (target - load);
    }

    const svsdp_real v_ff = in->v_ref_mps + p->drive_lag_s * in->a_ref_mps2;
    const svsdp_real ql = ap * (v_ff + pout.out) - kad * (pL_static - load) + cap * force_rate / ap;
    if (!svsdp_finite(ql) || !svsdp_finite(pin.error) || !svsdp_finite(kad) || !svsdp_finite(cap) ||
        !svsdp_finite(pL_ff) || !svsdp_finite(load) || (pout.flags & SVSDP_FLAG_INPUT_INVALID) != 0u) {
        svsdp_motion_invalid(state, out); /* overflow of huge finite inputs */
        return;
    }
    state->pi = pi;
    state->pL_load_Pa = load;
    state->load_known = 1;

    out->flags = pout.flags & SVSDP_FLAG_SATURATED;
    out->ql_m3ps = svsdp_saturate_inline(ql, -p->ql_max_m3ps, p->ql_max_m3ps, SVSDP_R(0.0), &out->flags);
    out->error_m = pin.error;
    out->kad_m3psPa = kad;
    out->capacitance_m3pPa = cap;
    out->pL_ff_Pa = pL_ff;
    out->pL_load_Pa = load;
    out->correction_mps = pout.out;
    state->ql_m3ps = out->ql_m3ps;
}

#endif /* SVSDP_SRC_MOTION_CORE_H */
