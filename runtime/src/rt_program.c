/* The built-in program (rt_program.h). */
#include "rt_program.h"

#include <math.h>

void rt_program_init(rt_program_t *p) {
    p->index = -1;
    p->wait_until_s = -1.0;
}

void rt_program_start(rt_program_t *p, int from) {
    p->index = from;
    p->wait_until_s = -1.0;
}

int rt_program_first_move(const rt_config_t *cfg) {
    for (int i = 0; i < cfg->program_length; ++i) {
        if (cfg->program[i].kind == RT_STEP_REQUEST && cfg->program[i].request == 3 /* MOVE */) {
            return i;
        }
    }
    return 0;
}

void rt_program_again(rt_program_t *p) {
    if (p->index > 0) {
        p->index--;
    }
}

int rt_program_running(const rt_program_t *p, const rt_config_t *cfg) {
    return p->index >= 0 && p->index < cfg->program_length;
}

int rt_program_next(rt_program_t *p, const rt_config_t *cfg, double t_s, int state, double *target_m) {
    *target_m = NAN;
    while (rt_program_running(p, cfg)) {
        const rt_program_step_t *step = &cfg->program[p->index];
        if (step->kind == RT_STEP_REQUEST) {
            p->index++;
            *target_m = step->target_m;
            return step->request;
        }
        if (step->kind == RT_STEP_WAIT_STATE) {
            if (state != step->state) {
                return 0;
            }
        } else {
            if (p->wait_until_s < 0.0) {
                p->wait_until_s = t_s + step->seconds;
            }
            if (t_s + 1e-12 < p->wait_until_s) {
                return 0;
            }
            p->wait_until_s = -1.0;
        }
        p->index++;
    }
    return 0;
}
