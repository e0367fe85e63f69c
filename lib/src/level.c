/* Pressure level control (svsdp/level.h). */
#include "svsdp/level.h"

#include <stddef.h>

#include "level_core.h"

int svsdp_level_init(const svsdp_level_params_t *p, svsdp_level_state_t *state) {
    if (p == NULL || state == NULL) {
        return SVSDP_E_NULL;
    }
    if (!svsdp_finite(p->pset_Pa) || !(p->pset_Pa > SVSDP_R(0.0)) || !svsdp_finite(p->bulk_modulus_Pa) ||
        !(p->bulk_modulus_Pa > SVSDP_R(0.0)) || !svsdp_finite(p->crossover_radps) ||
        !(p->crossover_radps > SVSDP_R(0.0))) {
        return SVSDP_E_PARAM;
    }
    const int rc = svsdp_pi_init(&p->pi, &state->pi, SVSDP_R(0.0));
    if (rc != SVSDP_OK) {
        return rc;
    }
    return svsdp_lowpass2_init(&p->filter, &state->filter, SVSDP_R(0.0));
}

svsdp_real svsdp_level_reference(const svsdp_level_params_t *p, const svsdp_w2_t *g, svsdp_real pL_spread_Pa) {
    return svsdp_level_reference_inline(p, g, pL_spread_Pa);
}

void svsdp_level_step(const svsdp_level_params_t *p, svsdp_level_state_t *state, const svsdp_w2_t *g,
                      const svsdp_level_inputs_t *in, svsdp_level_outputs_t *out) {
    if (!svsdp_w2_finite(g) || !svsdp_finite(in->qh_min_m3ps) || !svsdp_finite(in->qh_max_m3ps) ||
        !svsdp_finite(in->dt_s) || !(in->dt_s > SVSDP_R(0.0)) || !svsdp_finite(in->pL_spread_Pa) || in->pL_spread_Pa < SVSDP_R(0.0)) {
        svsdp_level_invalid(state, in, out);
        return;
    }
    svsdp_level_core(p, state, g, in, out);
}
