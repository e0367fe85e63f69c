/* rt_io_sim_load (rt_io.h): the sim driver and the C++ plant simulator are
 * a shared object of their own, so that the runtime links no simulator and
 * a real-I/O run cannot reach it. Loaded once at start-up (never in the
 * cycle) and kept for the life of the process. */
#include <dlfcn.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "rt_io.h"

const rt_io_driver_t *rt_io_sim_load(char *err, size_t n) {
    char path[PATH_MAX];
    const char *env = getenv("SVSDP_IO_SIM");
    if (env != NULL && env[0] != '\0') {
        snprintf(path, sizeof path, "%s", env);
    } else {
        char exe[PATH_MAX - 64];
        const ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
        if (len <= 0) {
            snprintf(err, n, "sim: cannot find the runtime's own path (/proc/self/exe) to load the sim driver; "
                     "set SVSDP_IO_SIM to %s", RT_IO_SIM_LIBRARY);
            return NULL;
        }
        exe[len] = '\0';
        char *slash = strrchr(exe, '/');
        *slash = '\0';
        if (snprintf(path, sizeof path, "%s/../lib/%s", exe, RT_IO_SIM_LIBRARY) >= (int)sizeof path) {
            snprintf(err, n, "sim: the runtime's path is too long; set SVSDP_IO_SIM");
            return NULL;
        }
    }
    void *handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (handle == NULL) {
        snprintf(err, n, "sim: cannot load the sim driver %s: %s", path, dlerror());
        return NULL;
    }
    const rt_io_driver_t *driver = dlsym(handle, "rt_io_sim");
    if (driver == NULL) {
        snprintf(err, n, "sim: %s has no rt_io_sim: %s", path, dlerror());
        dlclose(handle);
        return NULL;
    }
    return driver;
}
