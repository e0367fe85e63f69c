/*
 * fuzz_config.c - libFuzzer target: the configuration loader
 * (rt_config_load: libcyaml against the schemas, the unit and range
 * tables, the checks across files) on arbitrary YAML. The first byte picks
 * the document the rest replaces: 0 runtime.yaml, 1 plant.yaml, 2
 * controller.yaml, 3 the program's scenario; the others are the project's
 * own (configs/, or $SVSDP_FUZZ_CONFIGS), linked into a scratch folder once. Checks: a
 * refusal leaves a message naming the file, success leaves a configuration
 * inside the documented ranges, nothing leaks (LeakSanitizer).
 */
#include <assert.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "rt_config.h"

static char g_dir[PATH_MAX];          /* the scratch folder (a fuzzer's globals are its own) */
static const char *const g_files[] = {"runtime.yaml", "plant.yaml", "controller.yaml",
                                      "scenarios/fig9-tracking.yaml"};
#define N_FILES 4

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc;
    (void)argv;
    const char *configs = getenv("SVSDP_FUZZ_CONFIGS");
    char src[PATH_MAX];
    if (realpath(configs ? configs : "configs", src) == NULL) {
        fprintf(stderr, "fuzz_config: run from the repository root or set SVSDP_FUZZ_CONFIGS\n");
        abort();
    }
    /* mkdtemp replaces the six X of the template with a unique name */
    const char *tmp = getenv("TMPDIR");
    snprintf(g_dir, sizeof g_dir, "%s/svsdp-fuzz-config-%s", tmp != NULL && tmp[0] != '\0' ? tmp : "/tmp",
             "XXXXXX");
    if (mkdtemp(g_dir) == NULL) {
        abort();
    }
    char scenarios[PATH_MAX + 16];
    snprintf(scenarios, sizeof scenarios, "%s/scenarios", g_dir);
    if (mkdir(scenarios, 0700) != 0) {
        abort();
    }
    const char *const linked[] = {"plant.yaml", "controller.yaml", "svsdp.dbc", "runtime.yaml",
                                  "scenarios/fig9-tracking.yaml"};
    for (size_t i = 0; i < sizeof linked / sizeof linked[0]; ++i) {
        char from[PATH_MAX * 2], to[PATH_MAX * 2];
        snprintf(from, sizeof from, "%s/%s", src, linked[i]);
        snprintf(to, sizeof to, "%s/%s.orig", g_dir, linked[i]);
        if (symlink(from, to) != 0) {
            abort();
        }
    }
    return 0;
}

/* dir/name: the fuzzed text, or a link to the original */
static void place(const char *name, const uint8_t *text, size_t n, int fuzzed) {
    char path[PATH_MAX * 2], orig[PATH_MAX * 2];
    snprintf(path, sizeof path, "%s/%s", g_dir, name);
    unlink(path);
    if (fuzzed) {
        FILE *f = fopen(path, "wb");
        if (f == NULL) {
            abort();
        }
        fwrite(text, 1, n, f);
        fclose(f);
    } else {
        const char *base = strrchr(name, '/');
        snprintf(orig, sizeof orig, "%s.orig", base != NULL ? base + 1 : name);
        if (symlink(orig, path) != 0) {
            abort();
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static rt_config_t cfg;
    if (size < 1) {
        return 0;
    }
    const int which = data[0] % N_FILES;
    for (int i = 0; i < N_FILES; ++i) {
        place(g_files[i], data + 1, size - 1, i == which);
    }
    char dbc[PATH_MAX * 2];
    snprintf(dbc, sizeof dbc, "%s/svsdp.dbc", g_dir);
    if (access(dbc, F_OK) != 0 && symlink("svsdp.dbc.orig", dbc) != 0) {
        abort();
    }
    char path[PATH_MAX * 2], err[512];
    snprintf(path, sizeof path, "%s/runtime.yaml", g_dir);
    if (rt_config_load(path, &cfg, err, sizeof err) != 0) {
        assert(strstr(err, g_dir) != NULL); /* the message names the file */
    } else {
        assert(cfg.period_s >= RT_PERIOD_MIN_S && cfg.period_s <= RT_PERIOD_MAX_S);
        assert(cfg.input_timeout_periods >= 1 && cfg.input_timeout_periods <= RT_INPUT_TIMEOUT_PERIODS_MAX);
        assert(isfinite(cfg.stop_time_s) && cfg.stop_time_s > 0.0);
        assert(cfg.program.length >= 0 && cfg.program.length <= SVSDP_PROGRAM_MAX);
    }
    return 0;
}
