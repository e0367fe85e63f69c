/* The blocks' steps without their input checks, for the controller, which
 * checks the inputs once for all of them (controller.c) and calls the
 * checked public step instead when a check fails, so that every input
 * behaves as with the public steps. Each public step is its input checks
 * and its core; a core keeps the checks of what it computes (overflow of
 * huge finite inputs). Private: not installed. */
#ifndef SVSDP_SRC_BLOCK_CORES_H
#define SVSDP_SRC_BLOCK_CORES_H

#include "svsdp/types.h"

/* Nonzero when a, b, c and d are all finite: v - v is 0 for a finite v and
 * NaN for inf or NaN, so one test instead of four. */
static inline int svsdp_finite4(svsdp_real a, svsdp_real b, svsdp_real c, svsdp_real d) {
    return (a - a) + (b - b) + (c - c) + (d - d) == SVSDP_R(0.0);
}

/* The cores, each in its file: svsdp_motion_core (motion_core.h),
 * svsdp_level_core (level_core.h), svsdp_w1_core (decoupler_core.h). */
#endif /* SVSDP_SRC_BLOCK_CORES_H */
