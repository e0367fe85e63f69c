/* The sim driver: the plant simulator in-process (no hardware needed). The
 * plant advances by one period in write_outputs, so read_inputs of the next
 * cycle sees the result, as a real rig would one period later. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "rt_io.h"
#include "svsdp_plant.h"

typedef struct {
    svsdp_plant_model_t model;
    svsdp_plant_state_t state;
    int substeps;
    double step_s;
    double load_force_N;
    int enabled;                 /* the last enable command: the simulated power stage follows it */
    rt_io_counters_t counters;
} sim_t;

static int sim_open(void **ctx, const rt_config_t *cfg, const char *device, char *err, size_t n) {
    (void)device;
    sim_t *s = calloc(1, sizeof *s);
    if (s == NULL) {
        snprintf(err, n, "sim: out of memory");
        return -1;
    }
    char perr[256];
    if (svsdp_plant_create(&s->model, &cfg->plant, perr, sizeof perr) != SVSDP_PLANT_OK) {
        snprintf(err, n, "sim: %s", perr);
        free(s);
        return -1;
    }
    const double step = cfg->plant.integration_step_s;
    s->substeps = (int)lround(cfg->period_s / step);
    if (s->substeps < 1 || fabs(s->substeps * step - cfg->period_s) > 1e-9 * cfg->period_s) {
        snprintf(err, n, "%s: cycle.period: value %.10g s: expected a multiple of integration.step %.10g s of %s "
                 "(--io sim steps the plant a whole number of times per cycle)",
                 cfg->source_path, cfg->period_s, step, cfg->sim_plant_path);
        free(s);
        return -1;
    }
    s->step_s = step;
    s->load_force_N = cfg->sim_load_force_N;
    if (svsdp_plant_reset(&s->model, &s->state, cfg->sim_x0_m, cfg->sim_pA0_Pa, cfg->sim_pB0_Pa) != SVSDP_PLANT_OK) {
        snprintf(err, n, "sim: initial state out of range (x %g m, pA %g Pa, pB %g Pa)", cfg->sim_x0_m,
                 cfg->sim_pA0_Pa, cfg->sim_pB0_Pa);
        free(s);
        return -1;
    }
    *ctx = s;
    return 0;
}

static void sim_read(void *ctx, int64_t now_ns, rt_inputs_t *in) {
    (void)now_ns;
    const sim_t *s = ctx;
    in->x_m = s->state.out.x_m;
    in->pA_Pa = s->state.out.pA_Pa;
    in->pB_Pa = s->state.out.pB_Pa;
    in->wm_radps = s->state.out.wm_radps;
    in->torque_Nm = s->state.out.motor_torque_Nm;
    /* the simulated drive: the power stage follows the enable at once; it
     * reports its torque or acceleration limit as a real one does */
    in->drive_status = (s->enabled ? (unsigned)SVSDP_DRIVE_ENABLED : 0u) |
                       (s->state.out.drive_limited ? (unsigned)SVSDP_DRIVE_LIMIT : 0u);
    in->stale = 0u;
    in->held = 0u;
}

static void sim_write(void *ctx, int64_t now_ns, const rt_outputs_t *out) {
    (void)now_ns;
    sim_t *s = ctx;
    s->enabled = out->enable != 0;
    const svsdp_plant_inputs_t u = {out->enable ? out->wm_ref_radps : 0.0, out->valve_a_cmd, out->valve_b_cmd,
                                    s->load_force_N, out->hold_valve_a_cmd, out->hold_valve_b_cmd};
    /* one period of plant steps, its outputs computed after the last */
    if (svsdp_plant_advance(&s->model, &s->state, &u, s->substeps, s->step_s) != SVSDP_PLANT_OK) {
        s->counters.tx_errors++;
    }
    s->counters.tx_frames++;
    s->counters.rx_frames++;
}

static void sim_counters(void *ctx, rt_io_counters_t *out) { *out = ((const sim_t *)ctx)->counters; }

static void sim_close(void *ctx) { free(ctx); }

const rt_io_driver_t rt_io_sim = {"sim", sim_open, sim_read, sim_write, sim_counters, sim_close, NULL};
