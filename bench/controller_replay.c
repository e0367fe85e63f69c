/* Replays recorded controller inputs through svsdp_controller_step.
 * Usage: controller_replay PARAMS.bin INPUTS.bin [REPEATS]
 * PARAMS.bin is one svsdp_controller_params_t, INPUTS.bin an array of
 * svsdp_controller_inputs_t (bench/bench_controller.py writes both, from a
 * closed-loop fig. 9 run). Prints ns per step and sizeof the state. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "svsdp/controller.h"

static long read_all(const char *path, void *dst, long max_bytes) {
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        perror(path);
        exit(2);
    }
    const long n = (long)fread(dst, 1, (size_t)max_bytes, f);
    fclose(f);
    return n;
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: %s PARAMS.bin INPUTS.bin [REPEATS]\n", argv[0]);
        return 2;
    }
    static svsdp_controller_params_t params;
    static svsdp_controller_inputs_t inputs[40000];
    if (read_all(argv[1], &params, (long)sizeof params) != (long)sizeof params) {
        fprintf(stderr, "%s: not one svsdp_controller_params_t\n", argv[1]);
        return 2;
    }
    const long n = read_all(argv[2], inputs, (long)sizeof inputs) / (long)sizeof inputs[0];
    const int repeats = argc > 3 ? atoi(argv[3]) : 1;
    svsdp_controller_state_t state;
    svsdp_controller_outputs_t out;
    double checksum = 0.0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int r = 0; r < repeats; ++r) {
        if (svsdp_controller_init(&params, &state, inputs[0].x_m) != SVSDP_OK) {
            fprintf(stderr, "svsdp_controller_init refused the parameters\n");
            return 2;
        }
        for (long k = 0; k < n; ++k) {
            svsdp_controller_step(&params, &state, &inputs[k], &out);
            checksum += out.wm_ref_radps;
        }
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    const double ns = ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec)) /
                      ((double)n * repeats);
    printf("steps %ld ns_per_step %.1f sizeof_state %zu sizeof_params %zu checksum %.6g\n", n * repeats, ns,
           sizeof state, sizeof params, checksum);
    return 0;
}
