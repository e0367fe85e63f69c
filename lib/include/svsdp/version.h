/*
 * svsdp/version.h - the library's version: the one place it is written.
 *
 * The Makefile reads the three SVSDP_VERSION_* lines below for the
 * pkg-config files and the CMake package version file (`make install`);
 * nothing else holds the number.
 *
 * The library is versioned by itself, by semantic versioning of its API and
 * ABI (the functions and struct layouts of lib/include/svsdp): PATCH for a
 * fix, MINOR for an addition, MAJOR for a change that breaks a program built
 * against an older version. While MAJOR is 0 a MINOR step may break it too
 * (semver's 0.y rule), so the CMake package accepts a request for the same
 * MAJOR.MINOR while MAJOR is 0, for the same MAJOR from 1.0 on. The harness's
 * Python package (pyproject.toml) is another product with its own number;
 * both start at 0.1.0, the first release, and move independently.
 */
#ifndef SVSDP_VERSION_H
#define SVSDP_VERSION_H

#include <stdint.h>

#include "svsdp/types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SVSDP_VERSION_MAJOR 0
#define SVSDP_VERSION_MINOR 1
#define SVSDP_VERSION_PATCH 0

/* The version of these headers as one number, 0x00MMmmpp: MAJOR, MINOR and
 * PATCH one byte each (0.1.0 is 0x000100); later versions compare greater. */
#define SVSDP_VERSION ((uint32_t)SVSDP_VERSION_MAJOR << 16 | (uint32_t)SVSDP_VERSION_MINOR << 8 | (uint32_t)SVSDP_VERSION_PATCH)

/* The version of the archive linked, in the form of SVSDP_VERSION (it was
 * compiled with these headers' macros). Cost: O(1), returns a constant. */
uint32_t svsdp_version(void);

/* The same as "MAJOR.MINOR.PATCH", e.g. "0.1.0": a static string, never
 * NULL. Cost: O(1). */
const char *svsdp_version_string(void);

/* sizeof(svsdp_real) in the archive linked: 8 for libsvsdp_double, 4 for
 * libsvsdp_float. Cost: O(1), returns a constant. */
uint32_t svsdp_real_size(void);

/* Nonzero when the archive linked was built from the headers a program was
 * compiled with: the same version and the same svsdp_real (a program built
 * with -DSVSDP_REAL_FLOAT must link libsvsdp_float, one without it
 * libsvsdp_double: the other pairing links without an error and passes
 * every real with the wrong size). Check it once at start-up. */
#define SVSDP_LINKED_MATCHES_HEADERS() (svsdp_version() == SVSDP_VERSION && svsdp_real_size() == sizeof(svsdp_real))

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_VERSION_H */
