/* Replays recorded controller inputs through svsdp_controller_step, or
 * through the PLCopen layer (svsdp/plcopen.h) over it.
 * Usage: controller_replay PARAMS.bin INPUTS.bin [REPEATS] [raw|plcopen]
 * PARAMS.bin is one svsdp_controller_params_t, INPUTS.bin an array of
 * svsdp_controller_inputs_t (bench/bench_controller.py writes both, from a
 * closed-loop fig. 9 run). `raw` (the default) steps the controller with the
 * recorded requests; `plcopen` turns them into what a PLC program does
 * instead (ENABLE: MC_Power.Enable TRUE; MOVE: a rising edge at
 * MC_MoveAbsolute.Execute with the target; MC_ReadStatus enabled) and runs
 * plc_cycle, the blocks and one svsdp_mc_axis_step, per cycle. Prints ns per
 * step, sizeof the state and a checksum of the speed commands (the same in
 * both modes when the layer issues the same requests). */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "svsdp/controller.h"
#include "svsdp/plcopen.h"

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

typedef struct {
    svsdp_mc_axis_t axis;
    svsdp_mc_power_t power;
    svsdp_mc_move_absolute_t move;
    svsdp_mc_read_status_t status;
} plc_t;

/* One PLC cycle: the blocks, then the axis step (callgrind counts this). */
__attribute__((noinline)) void plc_cycle(const svsdp_controller_params_t *params, plc_t *plc,
                                         svsdp_controller_inputs_t *in, svsdp_controller_outputs_t *out) {
    svsdp_mc_power(&plc->axis, &plc->power);
    svsdp_mc_move_absolute(&plc->axis, &plc->move);
    svsdp_mc_read_status(&plc->axis, &plc->status);
    svsdp_mc_axis_step(params, &plc->axis, in, out);
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: %s PARAMS.bin INPUTS.bin [REPEATS] [raw|plcopen]\n", argv[0]);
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
    const int plcopen = argc > 4 && strcmp(argv[4], "plcopen") == 0;
    if (argc > 4 && !plcopen && strcmp(argv[4], "raw") != 0) {
        fprintf(stderr, "mode %s: expected raw or plcopen\n", argv[4]);
        return 2;
    }
    static svsdp_controller_state_t state;
    static plc_t plc;
    svsdp_controller_outputs_t out;
    double checksum = 0.0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int r = 0; r < repeats; ++r) {
        const int rc = plcopen ? svsdp_mc_axis_init(&params, &plc.axis, inputs[0].x_m)
                               : svsdp_controller_init(&params, &state, inputs[0].x_m);
        if (rc != SVSDP_OK) {
            fprintf(stderr, "init refused the parameters\n");
            return 2;
        }
        memset(&plc.power, 0, sizeof plc.power);
        memset(&plc.move, 0, sizeof plc.move);
        memset(&plc.status, 0, sizeof plc.status);
        plc.move.velocity_mps = params.trajectory.v_max_mps;
        plc.status.enable = 1;
        for (long k = 0; k < n; ++k) {
            if (plcopen) {
                const int32_t request = inputs[k].request;
                plc.power.enable |= request == SVSDP_REQUEST_ENABLE;
                plc.move.execute = request == SVSDP_REQUEST_MOVE;
                if (plc.move.execute) {
                    plc.move.position_m = inputs[k].target_m;
                }
                svsdp_controller_inputs_t in = inputs[k]; /* the axis writes its request into it */
                plc_cycle(&params, &plc, &in, &out);
            } else {
                svsdp_controller_step(&params, &state, &inputs[k], &out);
            }
            checksum += out.wm_ref_radps;
        }
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    const double ns = ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec)) /
                      ((double)n * repeats);
    printf("steps %ld ns_per_step %.1f sizeof_state %zu sizeof_params %zu checksum %.17g\n", n * repeats, ns,
           plcopen ? sizeof plc : sizeof state, sizeof params, checksum);
    return 0;
}
