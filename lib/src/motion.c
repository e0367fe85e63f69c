/* Motion controller (svsdp/motion.h). */
#include "svsdp/motion.h"

#include <stddef.h>

#include "svsdp/limit.h"
#include "motion_core.h"

static int positive(svsdp_real v) { return svsdp_finite(v) && v > SVSDP_R(0.0); }
static int non_negative(svsdp_real v) { return svsdp_finite(v) && v >= SVSDP_R(0.0); }

int svsdp_motion_init(const svsdp_motion_params_t *p, svsdp_motion_state_t *state) {
    if (p == NULL || state == NULL) {
        return SVSDP_E_NULL;
    }
    if (!positive(p->bulk_modulus_Pa) || !positive(p->moving_mass_kg) || !non_negative(p->viscous_friction_Nspm) ||
        !non_negative(p->coulomb_friction_N) || !positive(p->friction_velocity_mps) ||
        !positive(p->damping_ratio) || p->damping_ratio > SVSDP_R(2.0) || !non_negative(p->drive_lag_s) ||
        !positive(p->ql_max_m3ps) || !positive(p->load_time_constant_s)) {
        return SVSDP_E_PARAM;
    }
    state->ql_m3ps = SVSDP_R(0.0);
    state->pL_load_Pa = SVSDP_R(0.0);
    state->load_known = 0;
    return svsdp_pi_init(&p->position_pi, &state->pi, SVSDP_R(0.0));
}

void svsdp_motion_schedule(const svsdp_motion_params_t *p, const svsdp_decoupler_params_t *dec,
                           const svsdp_w2_t *g, svsdp_real *kad, svsdp_real *cap) {
    const svsdp_real c = g->h * g->volume_a_m3 / (p->bulk_modulus_Pa * (g->alpha + g->h));
    const svsdp_real b = p->viscous_friction_Nspm / p->moving_mass_kg;
    const svsdp_real w2 = dec->area_a_m2 * dec->area_a_m2 / (p->moving_mass_kg * c);
    const svsdp_real z2 = SVSDP_R(4.0) * p->damping_ratio * p->damping_ratio;
    /* y = Kad/C_L solves (b + y)^2 = 4 zeta^2 (w^2 + b y): the characteristic
     * polynomial s^2 + (b + y) s + (w^2 + b y) of the load-pressure loop. */
    const svsdp_real lin = SVSDP_R(2.0) * b - z2 * b;
    const svsdp_real con = b * b - z2 * w2;
    const svsdp_real y = SVSDP_R(0.5) * (-lin + svsdp_sqrt(svsdp_fmax(lin * lin - SVSDP_R(4.0) * con, SVSDP_R(0.0))));
    *kad = svsdp_fmax(y, SVSDP_R(0.0)) * c;
    *cap = c;
}

void svsdp_motion_step(const svsdp_motion_params_t *p, const svsdp_decoupler_params_t *dec,
                       svsdp_motion_state_t *state, const svsdp_w2_t *g, const svsdp_motion_inputs_t *in,
                       svsdp_motion_outputs_t *out) {
    if (!svsdp_finite(in->x_ref_m) || !svsdp_finite(in->v_ref_mps) || !svsdp_finite(in->a_ref_mps2) ||
        !svsdp_finite(in->j_ref_mps3) || !svsdp_finite(in->x_m) || !svsdp_finite(in->dt_s) ||
        !(in->dt_s > SVSDP_R(0.0)) || !svsdp_w2_finite(g)) {
        svsdp_motion_invalid(state, out);
        return;
    }
    svsdp_motion_core(p, dec, state, g, in, out);
}
