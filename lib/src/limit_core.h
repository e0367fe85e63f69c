/* svsdp_saturate inline (svsdp/limit.h), for the motion controller and the
 * controller: a call costs more than the test (the live floating-point
 * registers are spilled). svsdp_saturate is this. Private: not installed. */
#ifndef SVSDP_SRC_LIMIT_CORE_H
#define SVSDP_SRC_LIMIT_CORE_H

#include "svsdp/limit.h"

#include <stddef.h>

static inline svsdp_real svsdp_saturate_inline(svsdp_real u, svsdp_real lo, svsdp_real hi, svsdp_real fallback,
                                               unsigned *flags) {
    unsigned f = 0u;
    svsdp_real y = u;
    if (!svsdp_finite(u) || !svsdp_finite(lo) || !svsdp_finite(hi)) {
        y = fallback;
        f |= SVSDP_FLAG_INPUT_INVALID;
    } else {
        if (lo > hi) {
            lo = hi = SVSDP_R(0.5) * (lo + hi);
        }
        if (u < lo) {
            y = lo;
            f |= SVSDP_FLAG_SATURATED;
        } else if (u > hi) {
            y = hi;
            f |= SVSDP_FLAG_SATURATED;
        }
    }
    if (flags != NULL) {
        *flags |= f;
    }
    return y;
}

#endif /* SVSDP_SRC_LIMIT_CORE_H */
