// The parameter error of svsdp_plant_create and svsdp_vcd_create: a message
// into the caller's buffer (NUL-terminated, truncated; err may be NULL).
#ifndef SVSDP_PLANT_PARAM_ERROR_HPP
#define SVSDP_PLANT_PARAM_ERROR_HPP

#include <cstdarg>
#include <cstddef>
#include <cstdio>

#include "svsdp_plant.h"

namespace svsdp {

inline int param_error(char *err, std::size_t n, const char *fmt, ...) {
    if (err && n) {
        va_list args;
        va_start(args, fmt);
        std::vsnprintf(err, n, fmt, args);
        va_end(args);
    }
    return SVSDP_PLANT_E_PARAM;
}

}  // namespace svsdp

#endif
