/*
 * svsdp/svsdp.h - the whole control library in one include: every public
 * header of svsdp/ (tests/test_install.py fails when one is missing here).
 * Build with -DSVSDP_REAL_FLOAT and link libsvsdp_float for the float
 * build, without it and libsvsdp_double for the double build (the
 * pkg-config files and the CMake targets carry the pairing;
 * SVSDP_LINKED_MATCHES_HEADERS() checks it at run time).
 */
#ifndef SVSDP_SVSDP_H
#define SVSDP_SVSDP_H

#include "svsdp/types.h"
#include "svsdp/version.h"

#include "svsdp/controller.h"
#include "svsdp/decoupler.h"
#include "svsdp/design.h"
#include "svsdp/filter.h"
#include "svsdp/force.h"
#include "svsdp/level.h"
#include "svsdp/limit.h"
#include "svsdp/motion.h"
#include "svsdp/pi.h"
#include "svsdp/plcopen.h"
#include "svsdp/supervisor.h"
#include "svsdp/trajectory.h"
#include "svsdp/valve.h"

#endif /* SVSDP_SVSDP_H */
