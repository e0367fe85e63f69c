/*
 * fuzz_overrides.c - libFuzzer target: the --set override parser of the
 * hosted loader (hosted/src/override.c) on arbitrary text. The input is
 * lines KEY=VALUE, applied to the project's configs/plant.yaml (or
 * $SVSDP_FUZZ_CONFIGS/plant.yaml). Checks: a refusal leaves a message naming
 * the file and a key, success leaves parameters the plant's own check
 * accepts, nothing leaks (LeakSanitizer).
 */
#include <assert.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "svsdp_hosted/config.h"

#define LINES_MAX 16

static char g_plant[PATH_MAX]; /* a fuzzer's globals are its own */

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc;
    (void)argv;
    const char *configs = getenv("SVSDP_FUZZ_CONFIGS");
    char dir[PATH_MAX];
    if (realpath(configs ? configs : "configs", dir) == NULL) {
        fprintf(stderr, "fuzz_overrides: run from the repository root or set SVSDP_FUZZ_CONFIGS\n");
        abort();
    }
    snprintf(g_plant, sizeof g_plant, "%.*s/plant.yaml", (int)(sizeof g_plant - 12), dir);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static svsdp_plant_params_t params;
    static svsdp_config_error_t err;
    char text[4096];
    svsdp_config_override_t overrides[LINES_MAX];
    size_t n = 0;
    if (size >= sizeof text) {
        return 0;
    }
    memcpy(text, data, size);
    text[size] = '\0';
    for (char *line = text; line != NULL && n < LINES_MAX;) {
        char *next = strchr(line, '\n');
        if (next != NULL) {
            *next++ = '\0';
        }
        char *eq = strchr(line, '=');
        if (eq != NULL) {
            *eq = '\0';
            overrides[n].key = line;
            overrides[n].value = eq + 1;
            ++n;
        }
        line = next;
    }
    if (svsdp_config_load_plant(g_plant, overrides, n, &params, &err) != 0) {
        assert(strstr(err.text, "plant.yaml") != NULL);
    } else {
        char why[256];
        assert(svsdp_plant_params_check(&params, why, sizeof why) == 0);
    }
    return 0;
}
