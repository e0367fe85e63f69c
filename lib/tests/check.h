/* Shared helpers of the library's cmocka unit tests. */
#ifndef SVSDP_TEST_CHECK_H
#define SVSDP_TEST_CHECK_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "svsdp/types.h"

/* Relative precision of the build's real type, for tolerances. */
#ifdef SVSDP_REAL_FLOAT
#define CHECK_EPS 1.2e-7
#else
#define CHECK_EPS 2.3e-16
#endif

static inline void check_close_(double a, double b, double tol, const char *ea, const char *eb,
                                const char *file, int line) {
    if (!(fabs(a - b) <= tol)) {
        print_error("%s = %.10g, %s = %.10g, |diff| = %.3g > %.3g\n", ea, a, eb, b, fabs(a - b), tol);
        _fail(file, line);
    }
}

/* Fails (with both values) unless |a - b| <= tol. */
#define assert_close(a, b, tol) \
    check_close_((double)(a), (double)(b), (double)(tol), #a, #b, __FILE__, __LINE__)

#endif
