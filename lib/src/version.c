/* The library's version (svsdp/version.h). */
#include "svsdp/version.h"

#define SVSDP_STR_(x) #x
#define SVSDP_STR(x) SVSDP_STR_(x)

uint32_t svsdp_version(void) {
    return SVSDP_VERSION;
}

const char *svsdp_version_string(void) {
    return SVSDP_STR(SVSDP_VERSION_MAJOR) "." SVSDP_STR(SVSDP_VERSION_MINOR) "." SVSDP_STR(SVSDP_VERSION_PATCH);
}

uint32_t svsdp_real_size(void) {
    return (uint32_t)sizeof(svsdp_real);
}
