/* Input/output decoupling W1, W2 and the switching compensation. */
#include "svsdp/decoupler.h"

#include <stddef.h>

#include "decoupler_core.h"
#include "minmax.h"

static int positive(svsdp_real v) { return svsdp_finite(v) && v > SVSDP_R(0.0); }

int svsdp_decoupler_check(const svsdp_decoupler_params_t *p) {
    if (p == NULL) {
        return SVSDP_E_NULL;
    }
    if (!positive(p->area_a_m2) || !positive(p->area_b_m2) || p->area_b_m2 >= p->area_a_m2 ||
        !positive(p->dead_volume_a_m3) || !positive(p->dead_volume_b_m3) || !positive(p->stroke_m) ||
        !positive(p->p1_displacement_m3prad) || !positive(p->p2_displacement_m3prad) ||
        !positive(p->p3_displacement_m3prad) || !svsdp_finite(p->direction_hysteresis_radps) ||
        p->direction_hysteresis_radps < SVSDP_R(0.0)) {
        return SVSDP_E_PARAM;
    }
    const svsdp_real alpha = p->area_b_m2 / p->area_a_m2;
    const svsdp_real k12 = p->p1_displacement_m3prad + p->p2_displacement_m3prad;
    if (!(k12 * alpha > p->p3_displacement_m3prad && p->p1_displacement_m3prad * alpha < p->p3_displacement_m3prad)) {
        return SVSDP_E_PARAM; /* match conditions violated: Delta would not switch sign */
    }
    return SVSDP_OK;
}

void svsdp_decoupler_w2(const svsdp_decoupler_params_t *p, svsdp_real x_m, svsdp_real pA_Pa,
                        svsdp_real pB_Pa, svsdp_w2_t *out) {
    svsdp_w2_inline(p, x_m, pA_Pa, pB_Pa, out);
}

int svsdp_w2_finite(const svsdp_w2_t *g) { return svsdp_w2_finite_inline(g); }

void svsdp_scm_init(svsdp_scm_state_t *state) { state->direction = 1; }

svsdp_real svsdp_w1_qh_max(const svsdp_decoupler_params_t *p, svsdp_scm_state_t *scm,
                           const svsdp_w2_t *g, svsdp_real ql_m3ps) {
    if (!svsdp_w2_finite_inline(g) || !svsdp_finite(ql_m3ps)) {
        return SVSDP_R(0.0);
    }
    svsdp_real lambda, delta;
    svsdp_w1_coefficients(p, g, svsdp_w1_direction(p, scm, g, ql_m3ps), &lambda, &delta);
    const svsdp_real wm = (g->alpha + g->h) / (g->h * lambda) * ql_m3ps;
    /* >= 0 also inside the SCM band, where wm may have the other sign */
    return svsdp_fmax((g->alpha + g->h) * delta * wm, SVSDP_R(0.0));
}

void svsdp_w1_with_qh(const svsdp_w2_t *g, svsdp_real qh_m3ps, svsdp_w1_t *out) {
    svsdp_w1_with_qh_inline(g, qh_m3ps, out);
}

void svsdp_decoupler_w1(const svsdp_decoupler_params_t *p, svsdp_scm_state_t *scm,
                        const svsdp_w2_t *g, svsdp_real ql_m3ps, svsdp_real qh_m3ps, svsdp_w1_t *out) {
    if (!svsdp_w2_finite_inline(g) || !svsdp_finite(ql_m3ps) || !svsdp_finite(qh_m3ps)) {
        svsdp_w1_invalid(out);
        out->direction = scm->direction;
        return;
    }
    svsdp_w1_core(p, scm, g, ql_m3ps, qh_m3ps, out);
}
