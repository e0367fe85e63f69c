/*
 * rt_program.h - steps through the configured program (requests and waits)
 * one cycle at a time, the C twin of the harness's scenario sequencer.
 */
#ifndef SVSDP_RT_PROGRAM_H
#define SVSDP_RT_PROGRAM_H

#include "rt_config.h"

typedef struct {
    int index;            /* next step; -1 = not running */
    double wait_until_s;  /* deadline of a running wait, < 0 when none */
} rt_program_t;

/* Not running. */
void rt_program_init(rt_program_t *p);
/* Run from step `from`. */
void rt_program_start(rt_program_t *p, int from);
/* Index of the first MOVE step, or 0. */
int rt_program_first_move(const rt_config_t *cfg);
/* The request step just returned is taken again by the next call. */
void rt_program_again(rt_program_t *p);
/* 1 while steps remain. */
int rt_program_running(const rt_program_t *p, const rt_config_t *cfg);
/* The request for this cycle (0 = none) and its target, given the time and
 * the controller state. O(steps) at most, no allocation. */
int rt_program_next(rt_program_t *p, const rt_config_t *cfg, double t_s, int state, double *target_m);

#endif
