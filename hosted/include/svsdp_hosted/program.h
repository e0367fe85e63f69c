/*
 * program.h - a scenario's program (the `sequence` of a file in configs/scenarios/)
 * and the sequencer that steps through it one control period at a time;
 * the runtime's built-in program is a scenario's, read with the same
 * loader.
 *
 * The scenario document's keys that belong to a run are loaded here
 * (scenario, description, mode, duration, log_period, control_period,
 * initial, sequence); `inputs` and `plant` are left to the harness, which
 * samples the input tables. Units and ranges: svsdp_config_table
 * (SVSDP_DOC_SCENARIO).
 */
#ifndef SVSDP_HOSTED_PROGRAM_H
#define SVSDP_HOSTED_PROGRAM_H

#include <stddef.h>
#include <stdint.h>

#include "svsdp_hosted/config.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SVSDP_PROGRAM_MAX 64

/* The kind of a step. */
enum {
    SVSDP_STEP_REQUEST = 0,    /* issue request (svsdp_request_t) with target_m for a move, force_N for force */
    SVSDP_STEP_WAIT = 1,       /* wait seconds from when the step is reached */
    SVSDP_STEP_WAIT_STATE = 2, /* wait until the controller state is `state` */
    SVSDP_STEP_WAIT_UNTIL = 3  /* wait until the run's time is seconds */
};

typedef struct {
    int32_t kind;    /* SVSDP_STEP_* */
    int32_t request; /* svsdp_request_t values, for SVSDP_STEP_REQUEST */
    int32_t state;   /* svsdp_state_t values, for SVSDP_STEP_WAIT_STATE */
    int32_t reserved;
    double target_m; /* for a move; NaN otherwise */
    double seconds;  /* for the waits, s */
    double force_N;  /* for a force request (setpoint, N, positive extending); NaN otherwise */
} svsdp_program_step_t;

/* The scenario's modes. */
enum { SVSDP_MODE_OPEN_LOOP = 0, SVSDP_MODE_CLOSED_LOOP = 1, SVSDP_MODE_LEVEL_ONLY = 2 };
#define SVSDP_MODE_COUNT 3

/* The word of mode m as a scenario's `mode` takes it ("open-loop",
 * "closed-loop", "level-only"); NULL beyond. O(1). */
const char *svsdp_scenario_mode_name(int mode);

typedef struct {
    char name[128];
    int32_t mode;             /* SVSDP_MODE_* */
    int32_t length;           /* steps used */
    double duration_s;        /* (0, 1e6] */
    double log_period_s;      /* default 1e-3 */
    double control_period_s;  /* default 1e-3 */
    double x0_m, pA0_Pa, pB0_Pa; /* initial position and gauge chamber pressures */
    svsdp_program_step_t steps[SVSDP_PROGRAM_MAX];
} svsdp_scenario_t;

/* The scenario document's quantities (SVSDP_DOC_SCENARIO). O(1). */
const svsdp_config_key_t *svsdp_scenario_table(size_t *count);

/* Load a scenario file, with overrides of its quantities (e.g.
 * "initial.position"). A sequence is allowed only in closed-loop mode; a
 * move needs a target, a force request a force (N, within +-1e6 N: the
 * controller refuses what its design does not allow), other requests
 * neither. 0, or -1 with err. */
int svsdp_scenario_load(const char *path, const svsdp_config_override_t *overrides, size_t n_overrides,
                        svsdp_scenario_t *scenario, svsdp_config_error_t *err);

/* Where a sequencer is in its program. */
typedef struct {
    int32_t index;        /* next step; -1 = not running */
    int32_t reserved;
    double wait_until_s;  /* deadline of a running wait, < 0 when none */
} svsdp_program_t;

/* Not running. */
void svsdp_program_init(svsdp_program_t *p);
/* Run from step `from`. */
void svsdp_program_start(svsdp_program_t *p, int from);
/* Index of the first move step, or 0. */
int svsdp_program_first_move(const svsdp_scenario_t *s);
/* The request step just returned is taken again by the next call. */
void svsdp_program_again(svsdp_program_t *p);
/* 1 while steps remain. */
int svsdp_program_running(const svsdp_program_t *p, const svsdp_scenario_t *s);
/* The request for this cycle (SVSDP_REQUEST_NONE = 0 for none) and its
 * target (NaN unless a move), given the run's time t_s and the controller
 * state. Steps whose condition holds are passed in the same call. O(steps)
 * at most, no allocation. */
int svsdp_program_next(svsdp_program_t *p, const svsdp_scenario_t *s, double t_s, int state, double *target_m);
/* The force setpoint (N) of the request svsdp_program_next returned last,
 * NaN unless it was a force request. O(1). */
double svsdp_program_force_N(const svsdp_program_t *p, const svsdp_scenario_t *s);

#ifdef __cplusplus
}
#endif
#endif
