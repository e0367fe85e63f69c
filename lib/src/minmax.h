/* svsdp_fmin / svsdp_fmax for the library's own code: inline, without a
 * libm call. On x86-64 gcc does not inline fmin/fmax (it may not, for the
 * NaN rule) and every call spills the live floating-point registers; on the
 * Cortex-M4F they are library calls too. Same results as C99 fmin/fmax
 * (glibc's minsd/maxsd and newlib's): a NaN argument yields the other one;
 * of two equal values (+0 and -0) the second. Private: the public
 * svsdp/types.h keeps naming libm's functions. */
#ifndef SVSDP_SRC_MINMAX_H
#define SVSDP_SRC_MINMAX_H

#include "svsdp/types.h"

static inline svsdp_real svsdp_min_inline(svsdp_real a, svsdp_real b) { return (a < b || isnan(b)) ? a : b; }
static inline svsdp_real svsdp_max_inline(svsdp_real a, svsdp_real b) { return (a > b || isnan(b)) ? a : b; }

#undef svsdp_fmin
#undef svsdp_fmax
#define svsdp_fmin svsdp_min_inline
#define svsdp_fmax svsdp_max_inline

#endif /* SVSDP_SRC_MINMAX_H */
