/* W2 and W1 inline (svsdp/decoupler.h), for the controller, which evaluates
 * them once or twice a cycle: a call costs more than the work (the live
 * floating-point registers are spilled). The public functions are these;
 * svsdp_w1_core is svsdp_decoupler_w1 without its input checks (the
 * controller checks them, lib/src/block_cores.h). Private: not installed. */
#ifndef SVSDP_SRC_DECOUPLER_CORE_H
#define SVSDP_SRC_DECOUPLER_CORE_H

#include "svsdp/decoupler.h"

#include "minmax.h"

static inline void svsdp_w2_inline(const svsdp_decoupler_params_t *p, svsdp_real x_m, svsdp_real pA_Pa,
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

static inline int svsdp_w2_finite_inline(const svsdp_w2_t *g) {
    /* v - v is 0 for a finite v and NaN for inf or NaN: one test for all
     * seven fields instead of seven branches */
    const svsdp_real z = (g->x_m - g->x_m) + (g->volume_a_m3 - g->volume_a_m3) + (g->volume_b_m3 - g->volume_b_m3) +
                         (g->alpha - g->alpha) + (g->h - g->h) + (g->pL_Pa - g->pL_Pa) + (g->pH_Pa - g->pH_Pa);
    return z == SVSDP_R(0.0);
}

/* Lambda and Delta for a direction (eq. 5 and 18). */
static inline void svsdp_w1_coefficients(const svsdp_decoupler_params_t *p, const svsdp_w2_t *g, int direction,
                                         svsdp_real *lambda, svsdp_real *delta) {
    const svsdp_real k12 = p->p1_displacement_m3prad + (direction > 0 ? p->p2_displacement_m3prad : SVSDP_R(0.0));
    *lambda = k12 + p->p3_displacement_m3prad / g->h;
    *delta = k12 - p->p3_displacement_m3prad / g->alpha;
}

/* Direction with hysteresis: switch only when the speed W1 would ask for in
 * the other direction is outside the band. Lambda > 0 in both directions, so
 * the sign of the speed is the sign of ql. */
static inline int svsdp_w1_direction(const svsdp_decoupler_params_t *p, svsdp_scm_state_t *scm, const svsdp_w2_t *g,
                                     svsdp_real ql) {
    svsdp_real lambda, delta;
    svsdp_w1_coefficients(p, g, -scm->direction, &lambda, &delta);
    const svsdp_real w_other = (g->alpha + g->h) / (g->h * lambda) * ql;
    if (scm->direction > 0 && w_other < -p->direction_hysteresis_radps) {
        scm->direction = -1;
    } else if (scm->direction < 0 && w_other > p->direction_hysteresis_radps) {
        scm->direction = 1;
    }
    return scm->direction;
}

/* no flags to raise: NaN outputs, which the callers check (svsdp/decoupler.h) */
static inline void svsdp_w1_invalid(svsdp_w1_t *out) {
    const svsdp_real nan = (svsdp_real)NAN;
    out->wm_radps = out->q_av_m3ps = out->q_bv_m3ps = nan;
    out->lambda_m3prad = out->delta_m3prad = out->qh_max_m3ps = nan;
}

static inline void svsdp_w1_with_qh_inline(const svsdp_w2_t *g, svsdp_real qh_m3ps, svsdp_w1_t *out) {
    if (!svsdp_finite(qh_m3ps)) {
        svsdp_w1_invalid(out);
        return;
    }
    /* eq. 20: QAV = alpha Delta/(H Lambda) QL - alpha/(alpha+H)^2 QH */
    const svsdp_real ah = g->alpha + g->h;
    out->q_av_m3ps = g->alpha / (ah * ah) * (out->qh_max_m3ps - qh_m3ps);
    out->q_bv_m3ps = g->h * out->q_av_m3ps;
}

/* svsdp_decoupler_w1 for g, ql_m3ps and qh_m3ps finite. */
static inline void svsdp_w1_core(const svsdp_decoupler_params_t *p, svsdp_scm_state_t *scm, const svsdp_w2_t *g,
                                 svsdp_real ql_m3ps, svsdp_real qh_m3ps, svsdp_w1_t *out) {
    const int direction = svsdp_w1_direction(p, scm, g, ql_m3ps);
    svsdp_real lambda, delta;
    svsdp_w1_coefficients(p, g, direction, &lambda, &delta);
    const svsdp_real ah = g->alpha + g->h;
    out->direction = direction;
    out->lambda_m3prad = lambda;
    out->delta_m3prad = delta;
    out->wm_radps = ah / (g->h * lambda) * ql_m3ps;
    out->qh_max_m3ps = svsdp_fmax(ah * delta * out->wm_radps, SVSDP_R(0.0));
    svsdp_w1_with_qh_inline(g, qh_m3ps, out);
}

#endif /* SVSDP_SRC_DECOUPLER_CORE_H */
