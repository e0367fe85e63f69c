/* A closed-loop run in C (svsdp_hosted/rollout.h). */
#include "svsdp_hosted/rollout.h"

#include <math.h>
#include <string.h>

#include "svsdp/supervisor.h"

int svsdp_rollout_init(const svsdp_rollout_model_t *model, svsdp_rollout_state_t *state) {
    if (model == NULL || state == NULL || model->plant == NULL || model->controller == NULL ||
        model->scenario == NULL) {
        return SVSDP_PLANT_E_NULL;
    }
    const double period = model->scenario->control_period_s;
    if (model->substeps < 1 || !(model->plant_step_s > 0.0) ||
        fabs((double)model->substeps * model->plant_step_s - period) > 1e-12) {
        return SVSDP_PLANT_E_STEP;
    }
    memset(state, 0, sizeof *state);
    const svsdp_scenario_t *s = model->scenario;
    const int rc = svsdp_plant_reset(model->plant, &state->plant, s->x0_m, s->pA0_Pa, s->pB0_Pa);
    if (rc != SVSDP_PLANT_OK) {
        return rc;
    }
    if (svsdp_controller_init(model->controller, &state->controller, (svsdp_real)s->x0_m) != SVSDP_OK) {
        return SVSDP_PLANT_E_PARAM;
    }
    svsdp_program_init(&state->program);
    svsdp_program_start(&state->program, 0);
    return SVSDP_PLANT_OK;
}

int svsdp_rollout_run(const svsdp_rollout_model_t *model, svsdp_rollout_state_t *state, const double *load_force_N,
                      long n_cycles, const svsdp_rollout_log_t *log, long *done) {
    const svsdp_scenario_t *s = model->scenario;
    const double period = s->control_period_s;
    svsdp_controller_inputs_t in;
    svsdp_plant_inputs_t held;
    if (done != NULL) {
        *done = 0;
    }
    memset(&in, 0, sizeof in);
    for (long k = 0; k < n_cycles; ++k) {
        const svsdp_plant_outputs_t *meas = &state->plant.out;
        const double t_s = (double)state->cycle * period;
        double target_m;
        const int request = svsdp_program_next(&state->program, s, t_s, state->out.state, &target_m);
        in.x_m = (svsdp_real)meas->x_m;
        in.pA_Pa = (svsdp_real)meas->pA_Pa;
        in.pB_Pa = (svsdp_real)meas->pB_Pa;
        in.wm_radps = (svsdp_real)meas->wm_radps;
        in.dt_s = (svsdp_real)period;
        in.request = (int32_t)request;
        in.target_m = (svsdp_real)target_m;
        in.force_N = (svsdp_real)svsdp_program_force_N(&state->program, s);
        in.drive_status = (state->out.drive_enable ? (unsigned)SVSDP_DRIVE_ENABLED : 0u) |
                          (meas->drive_limited ? (unsigned)SVSDP_DRIVE_LIMIT : 0u);
        if (log != NULL && log->plant != NULL) {
            log->plant[k] = *meas;
        }
        svsdp_controller_step(model->controller, &state->controller, &in, &state->out);
        if (log != NULL) {
            if (log->controller != NULL) {
                log->controller[k] = state->out;
            }
            if (log->request != NULL) {
                log->request[k] = request;
            }
            if (log->target_m != NULL) {
                log->target_m[k] = target_m;
            }
        }
        const svsdp_controller_outputs_t *out = &state->out;
        held.wm_ref_radps = out->drive_enable ? (double)out->wm_ref_radps : 0.0;
        held.valve_a_cmd = (double)out->valve_a_cmd;
        held.valve_b_cmd = (double)out->valve_b_cmd;
        held.load_force_N = load_force_N != NULL ? load_force_N[k] : 0.0;
        held.hold_valve_a_cmd = (double)out->hold_valve_a_cmd;
        held.hold_valve_b_cmd = (double)out->hold_valve_b_cmd;
        const int rc = svsdp_plant_advance(model->plant, &state->plant, &held, model->substeps, model->plant_step_s);
        if (rc != SVSDP_PLANT_OK) {
            return rc;
        }
        state->cycle++;
        if (done != NULL) {
            *done = k + 1;
        }
    }
    return SVSDP_PLANT_OK;
}
