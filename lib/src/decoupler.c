/* Input/output decoupling W1, W2 and the switching compensation. */
#include "svsdp/decoupler.h"

#include <stddef.h>

#include "block_cores.h"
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
    /* clamped into the stroke; a NaN stays NaN (fmax would turn it into 0) */
    const svsdp_real x = isnan(x_m) ? x_m : svsdp_fmin(svsdp_fmax(x_m, SVSDP_R(0.0)), p->stroke_m);
    out->x_m = x;
    out->alpha = p->area_b_m2 / p->area_a_m2;
    out->volume_a_m3 = p->dead_volume_a_m3 + x * p->area_a_m2;
    out->volume_b_m3 = p->dead_volume_b_m3 + (p->stroke_m - x) * p->area_b_m2;
    out->h = out->volume_b_m3 / (out->alpha * out->volume_a_m3);
    out->pL_Pa = pA_Pa - out->alpha * pB_Pa;
    out->pH_Pa = pA_Pa + out->h * pB_Pa;
}

int svsdp_w2_finite(const svsdp_w2_t *g) {
    /* v - v is 0 for a finite v and NaN for inf or NaN: one test for all
     * seven fields instead of seven branches */
    const svsdp_real z = (g->x_m - g->x_m) + (g->volume_a_m3 - g->volume_a_m3) + (g->volume_b_m3 - g->volume_b_m3) +
                         (g->alpha - g->alpha) + (g->h - g->h) + (g->pL_Pa - g->pL_Pa) + (g->pH_Pa - g->pH_Pa);
    return z == SVSDP_R(0.0);
}

void svsdp_scm_init(svsdp_scm_state_t *state) { state->direction = 1; }

/* Lambda and Delta for a direction (eq. 5 and 18). */
static void coefficients(const svsdp_decoupler_params_t *p, const svsdp_w2_t *g, int direction,
                         svsdp_real *lambda, svsdp_real *delta) {
    const svsdp_real k12 = p->p1_displacement_m3prad + (direction > 0 ? p->p2_displacement_m3prad : SVSDP_R(0.0));
    *lambda = k12 + p->p3_displacement_m3prad / g->h;
    *delta = k12 - p->p3_displacement_m3prad / g->alpha;
}

/* Direction with hysteresis: switch only when the speed W1 would ask for in
 * the other direction is outside the band. Lambda > 0 in both directions, so
 * the sign of the speed is the sign of ql. */
static int choose_direction(const svsdp_decoupler_params_t *p, svsdp_scm_state_t *scm,
                            const svsdp_w2_t *g, svsdp_real ql) {
    svsdp_real lambda, delta;
    coefficients(p, g, -scm->direction, &lambda, &delta);
    const svsdp_real w_other = (g->alpha + g->h) / (g->h * lambda) * ql;
    if (scm->direction > 0 && w_other < -p->direction_hysteresis_radps) {
        scm->direction = -1;
    } else if (scm->direction < 0 && w_other > p->direction_hysteresis_radps) {
        scm->direction = 1;
    }
    return scm->direction;
}

svsdp_real svsdp_w1_qh_max(const svsdp_decoupler_params_t *p, svsdp_scm_state_t *scm,
                           const svsdp_w2_t *g, svsdp_real ql_m3ps) {
    if (!svsdp_w2_finite(g) || !svsdp_finite(ql_m3ps)) {
        return SVSDP_R(0.0);
    }
    svsdp_real lambda, delta;
    coefficients(p, g, choose_direction(p, scm, g, ql_m3ps), &lambda, &delta);
    const svsdp_real wm = (g->alpha + g->h) / (g->h * lambda) * ql_m3ps;
    /* >= 0 also inside the SCM band, where wm may have the other sign */
    return svsdp_fmax((g->alpha + g->h) * delta * wm, SVSDP_R(0.0));
}

/* no flags to raise: NaN outputs, which the callers check (svsdp/decoupler.h) */
static void w1_invalid(svsdp_w1_t *out) {
    const svsdp_real nan = (svsdp_real)NAN;
    out->wm_radps = out->q_av_m3ps = out->q_bv_m3ps = nan;
    out->lambda_m3prad = out->delta_m3prad = out->qh_max_m3ps = nan;
}

void svsdp_w1_with_qh(const svsdp_w2_t *g, svsdp_real qh_m3ps, svsdp_w1_t *out) {
    if (!svsdp_finite(qh_m3ps)) {
        w1_invalid(out);
        return;
    }
    /* eq. 20: QAV = alpha Delta/(H Lambda) QL - alpha/(alpha+H)^2 QH */
    const svsdp_real ah = g->alpha + g->h;
    out->q_av_m3ps = g->alpha / (ah * ah) * (out->qh_max_m3ps - qh_m3ps);
    out->q_bv_m3ps = g->h * out->q_av_m3ps;
}

void svsdp_decoupler_w1(const svsdp_decoupler_params_t *p, svsdp_scm_state_t *scm,
                        const svsdp_w2_t *g, svsdp_real ql_m3ps, svsdp_real qh_m3ps, svsdp_w1_t *out) {
    if (!svsdp_w2_finite(g) || !svsdp_finite(ql_m3ps) || !svsdp_finite(qh_m3ps)) {
        w1_invalid(out);
        out->direction = scm->direction;
        return;
    }
    svsdp_w1_core(p, scm, g, ql_m3ps, qh_m3ps, out);
}

void svsdp_w1_core(const svsdp_decoupler_params_t *p, svsdp_scm_state_t *scm, const svsdp_w2_t *g,
                   svsdp_real ql_m3ps, svsdp_real qh_m3ps, svsdp_w1_t *out) {
    const int direction = choose_direction(p, scm, g, ql_m3ps);
    svsdp_real lambda, delta;
    coefficients(p, g, direction, &lambda, &delta);
    const svsdp_real ah = g->alpha + g->h;
    out->direction = direction;
    out->lambda_m3prad = lambda;
    out->delta_m3prad = delta;
    out->wm_radps = ah / (g->h * lambda) * ql_m3ps;
    out->qh_max_m3ps = svsdp_fmax(ah * delta * out->wm_radps, SVSDP_R(0.0));
    svsdp_w1_with_qh(g, qh_m3ps, out);
}
