/*
 * svsdp/limit.h - saturation and rate limiter.
 * Cost of every step: O(1), no loops, no allocation.
 */
#ifndef SVSDP_LIMIT_H
#define SVSDP_LIMIT_H

#include "svsdp/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Saturation: clamp u into [lo, hi] (lo <= hi; both may change every call).
 * *flags gets SVSDP_FLAG_SATURATED when clamping happened (ORed in: the
 * caller clears it, so that several calls can collect their flags; flags may
 * be NULL). A NaN/inf u or bound returns `fallback` (the caller's safe value)
 * and SVSDP_FLAG_INPUT_INVALID. lo > hi is treated as lo = hi = the
 * midpoint. */
svsdp_real svsdp_saturate(svsdp_real u, svsdp_real lo, svsdp_real hi, svsdp_real fallback,
                          unsigned *flags);

/* Rate limiter: the output follows the input with a slope in
 * [-fall_rate, +rise_rate] (units of u per second). */
typedef struct {
    svsdp_real rise_rate_ps;   /* > 0, max increase per second */
    svsdp_real fall_rate_ps;   /* > 0, max decrease per second */
} svsdp_rate_limiter_params_t;

typedef struct {
    svsdp_real out;            /* last output */
} svsdp_rate_limiter_state_t;

typedef struct {
    svsdp_real u;              /* target */
    svsdp_real dt_s;           /* time since the last call, > 0 */
} svsdp_rate_limiter_inputs_t;

typedef struct {
    svsdp_real out;
    unsigned flags;            /* RATE_LIMITED, INPUT_INVALID */
} svsdp_rate_limiter_outputs_t;

/* Check params and start at output `initial`. Returns SVSDP_OK,
 * SVSDP_E_NULL or SVSDP_E_PARAM (a rate <= 0 or not finite). */
int svsdp_rate_limiter_init(const svsdp_rate_limiter_params_t *params,
                            svsdp_rate_limiter_state_t *state, svsdp_real initial);

/* One cycle; both output fields are written on every path. A non-finite u
 * or dt_s, or dt_s <= 0: out = the last output, flags = INPUT_INVALID, the
 * state unchanged. */
void svsdp_rate_limiter_step(const svsdp_rate_limiter_params_t *params,
                             svsdp_rate_limiter_state_t *state,
                             const svsdp_rate_limiter_inputs_t *in,
                             svsdp_rate_limiter_outputs_t *out);

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_LIMIT_H */
