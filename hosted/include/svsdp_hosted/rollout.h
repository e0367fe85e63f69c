/*
 * rollout.h - a closed-loop run in C: the controller (svsdp_controller, the
 * double build) on the simulated plant (svsdp_plant), stepped over a whole
 * scenario, its program driving the requests, into a log the caller owns.
 * The same cycle as the harness's per-cycle path and the runtime's sim I/O:
 * read the plant's outputs, step the controller, hold its commands over the
 * control period's plant steps. A simulated drive: its power stage follows
 * the enable at once and reports its limit (SVSDP_DRIVE_LIMIT) when the
 * plant's drive is limited.
 *
 * Cost: per cycle one controller step plus `substeps` plant steps; no
 * allocation. Links the C++ plant: for simulation only (not the runtime).
 */
#ifndef SVSDP_HOSTED_ROLLOUT_H
#define SVSDP_HOSTED_ROLLOUT_H

#include <stdint.h>

#include "svsdp/controller.h"
#include "svsdp_hosted/program.h"
#include "svsdp_plant.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What stays constant over a run. */
typedef struct {
    const svsdp_plant_model_t *plant;
    const svsdp_controller_params_t *controller;
    const svsdp_scenario_t *scenario; /* its program and control period */
    double plant_step_s;              /* the plant's integration step */
    long substeps;                    /* plant steps per control period */
} svsdp_rollout_model_t;

/* What a run changes. */
typedef struct {
    svsdp_plant_state_t plant;
    svsdp_controller_state_t controller;
    svsdp_controller_outputs_t out; /* the last cycle's outputs */
    svsdp_program_t program;
    long cycle;                     /* cycles run */
} svsdp_rollout_state_t;

/* One row per cycle k; every pointer may be NULL (not logged). */
typedef struct {
    svsdp_plant_outputs_t *plant;           /* the measurement the controller read */
    svsdp_controller_outputs_t *controller; /* what it made of it */
    int32_t *request;                       /* the request it was given, SVSDP_REQUEST_NONE mostly */
    double *target_m;                       /* its target (NaN unless a move) */
} svsdp_rollout_log_t;

/* Check the model (the control period a whole number of plant steps, as
 * substeps says) and start a run at the scenario's initial state, the
 * program at its first step. SVSDP_PLANT_OK, or SVSDP_PLANT_E_NULL,
 * SVSDP_PLANT_E_STEP (period and steps do not match), SVSDP_PLANT_E_INPUT
 * (initial state refused by the plant) or SVSDP_PLANT_E_PARAM (the
 * controller's parameters refused). */
int svsdp_rollout_init(const svsdp_rollout_model_t *model, svsdp_rollout_state_t *state);

/* Run n_cycles cycles; cycle k of this call applies load_force_N[k] (N,
 * positive against extension, held over the cycle; NULL: none) and writes
 * row k of the log arrays. Stops at
 * the first plant error and returns it; *done (may be NULL) says how many
 * cycles of this call completed. Call again to continue (e.g. to show
 * progress): the log pointers then point at the next rows. */
int svsdp_rollout_run(const svsdp_rollout_model_t *model, svsdp_rollout_state_t *state, const double *load_force_N,
                      long n_cycles, const svsdp_rollout_log_t *log, long *done);

#ifdef __cplusplus
}
#endif
#endif
