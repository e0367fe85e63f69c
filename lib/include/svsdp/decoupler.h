/*
 * svsdp/decoupler.h - input/output decoupling of the SvSDP drive (paper
 * section 6; docs/control.md has the equations worked out).
 *
 * W2 (output compensation, eq. 13-17): from the measured position and
 * chamber pressures to the load pressure pL = pA - alpha pB and the level
 * pressure pH = pA + H pB, with H = VB/(alpha VA) at the measured position.
 * W1 (input compensation, method 1 with Q0 = 0, eq. 20): from the load flow
 * QL and the level flow QH to the motor speed and the two valve flows. The
 * switching compensation (SCM) picks Lambda and Delta for the direction of
 * rotation with a hysteresis band so that it does not chatter near zero
 * speed. Gauge pressures, SI units. Cost: O(1), two divisions and no
 * transcendental functions per call.
 */
#ifndef SVSDP_DECOUPLER_H
#define SVSDP_DECOUPLER_H

#include "svsdp/types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    svsdp_real area_a_m2;           /* piston area Ap */
    svsdp_real area_b_m2;           /* annulus area Ar < Ap */
    svsdp_real dead_volume_a_m3;    /* VA at x = 0 */
    svsdp_real dead_volume_b_m3;    /* VB at x = stroke */
    svsdp_real stroke_m;
    svsdp_real p1_displacement_m3prad;  /* K1w: P1, into A */
    svsdp_real p2_displacement_m3prad;  /* K2w: P2, into A for w >= 0 */
    svsdp_real p3_displacement_m3prad;  /* K3w: P3, out of B for w > 0 */
    svsdp_real direction_hysteresis_radps; /* SCM band, >= 0 */
} svsdp_decoupler_params_t;

/* Geometry at one position and the virtual outputs of W2. */
typedef struct {
    svsdp_real x_m;        /* position used (clamped into the stroke) */
    svsdp_real volume_a_m3, volume_b_m3;
    svsdp_real alpha;      /* Ar/Ap */
    svsdp_real h;          /* H = VB/(alpha VA), 1 */
    svsdp_real pL_Pa;      /* load pressure */
    svsdp_real pH_Pa;      /* level pressure */
} svsdp_w2_t;

/* SCM memory: the direction currently assumed. */
typedef struct {
    int direction;         /* +1: P2 connected (w >= 0), -1: P2 idling */
} svsdp_scm_state_t;

typedef struct {
    svsdp_real wm_radps;     /* motor speed reference */
    svsdp_real q_av_m3ps;    /* valve A flow reference, >= 0 when feasible */
    svsdp_real q_bv_m3ps;    /* valve B flow reference, = H q_av */
    svsdp_real lambda_m3prad;  /* Lambda = K12w + K3w/H for the direction */
    svsdp_real delta_m3prad;   /* Delta  = K12w - K3w/alpha */
    svsdp_real qh_max_m3ps;    /* feasibility bound of QH (eq. 21) */
    int direction;
} svsdp_w1_t;

/* Check the parameters: every value finite, areas > 0 with Ar < Ap, volumes
 * and stroke > 0, displacements > 0, hysteresis >= 0, and the match
 * conditions (eq. 1-2: (K1w + K2w) alpha > K3w > K1w alpha) so that Delta
 * changes sign with the direction. SVSDP_OK, SVSDP_E_NULL or SVSDP_E_PARAM. */
int svsdp_decoupler_check(const svsdp_decoupler_params_t *params);

/* W2 at position x_m (clamped into [0, stroke]). Every field is written.
 * W2 and W1 are plain maps without flags: a NaN input gives NaN in the
 * fields computed from it (a NaN x_m: x_m, the volumes, h and pH_Pa; a NaN
 * pressure: pL_Pa and pH_Pa), never a number that looks valid; +-inf x_m is
 * clamped. */
void svsdp_decoupler_w2(const svsdp_decoupler_params_t *params, svsdp_real x_m,
                        svsdp_real pA_Pa, svsdp_real pB_Pa, svsdp_w2_t *out);

/* 1 when every field of g is finite (what the blocks taking a W2 check). */
int svsdp_w2_finite(const svsdp_w2_t *g);

/* Start the SCM in the positive direction. */
void svsdp_scm_init(svsdp_scm_state_t *state);

/* SCM + W1 for load flow ql and the geometry g: picks the direction from the
 * sign of the speed W1 asks for (with the hysteresis band), then computes
 * the speed, the valve flows and the feasibility bound for QH = qh. Valve
 * flows come out negative only when qh exceeds qh_max (the caller clamps qh
 * first; see svsdp_w1_qh_max). Every field is written: a non-finite ql, qh
 * or field of g makes every real field NaN and leaves the direction (and the
 * SCM) unchanged (the controller then faults: CONTROL_INVALID, zero speed,
 * valves shut by the inversion). */
void svsdp_decoupler_w1(const svsdp_decoupler_params_t *params, svsdp_scm_state_t *scm,
                        const svsdp_w2_t *g, svsdp_real ql_m3ps, svsdp_real qh_m3ps,
                        svsdp_w1_t *out);

/* W1 for another level flow: out, from svsdp_decoupler_w1 of g and some
 * load flow, becomes what that call gives with qh_m3ps (the valve flows of
 * eq. 20 recomputed; the SCM, the coefficients and the speed not again). A
 * non-finite qh_m3ps makes every real field NaN, as there. */
void svsdp_w1_with_qh(const svsdp_w2_t *g, svsdp_real qh_m3ps, svsdp_w1_t *out);

/* The feasibility bound QH <= (alpha + H) Delta wm of eq. 21 for load flow
 * ql, with the direction the SCM would choose (the SCM state is updated);
 * never below 0 (inside the SCM band wm may have the other sign than the
 * direction assumed); 0 when an input is not finite. */
svsdp_real svsdp_w1_qh_max(const svsdp_decoupler_params_t *params, svsdp_scm_state_t *scm,
                           const svsdp_w2_t *g, svsdp_real ql_m3ps);

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_DECOUPLER_H */
