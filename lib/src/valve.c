/* Proportional valve flow-to-command inversion (svsdp/valve.h). */
#include "svsdp/valve.h"

#include <stddef.h>

#include "minmax.h"

#define LAST (SVSDP_VALVE_TABLE_POINTS - 1)

int svsdp_valve_check(const svsdp_valve_params_t *p) {
    if (p == NULL) {
        return SVSDP_E_NULL;
    }
    if (!svsdp_finite(p->flow_coefficient) || !(p->flow_coefficient > SVSDP_R(0.0)) ||
        !svsdp_finite(p->dp_min_Pa) || !(p->dp_min_Pa > SVSDP_R(0.0)) || !svsdp_finite(p->tank_pressure_Pa)) {
        return SVSDP_E_PARAM;
    }
    if (!(p->opening_at_command[0] == SVSDP_R(0.0)) || !(p->opening_at_command[LAST] == SVSDP_R(1.0))) {
        return SVSDP_E_PARAM;
    }
    for (int i = 1; i <= LAST; ++i) {
        if (!(p->opening_at_command[i] > p->opening_at_command[i - 1])) {
            return SVSDP_E_PARAM;
        }
    }
    return SVSDP_OK;
}

static svsdp_real root_drop(const svsdp_valve_params_t *p, svsdp_real p_Pa) {
    return svsdp_sqrt(svsdp_fmax(p_Pa - p->tank_pressure_Pa, p->dp_min_Pa));
}

svsdp_real svsdp_valve_command(const svsdp_valve_params_t *p, svsdp_real q_m3ps, svsdp_real p_Pa,
                               unsigned *flags) {
    unsigned f = 0u;
    svsdp_real u = SVSDP_R(0.0);
    if (!svsdp_finite(q_m3ps) || !svsdp_finite(p_Pa)) {
        f |= SVSDP_FLAG_INPUT_INVALID;
    } else if (q_m3ps < SVSDP_R(0.0)) {
        f |= SVSDP_FLAG_INFEASIBLE;
    } else {
        const svsdp_real a = q_m3ps / (p->flow_coefficient * root_drop(p, p_Pa));
        if (a >= SVSDP_R(1.0)) {
            u = SVSDP_R(1.0);
            if (a > SVSDP_R(1.0)) {
                f |= SVSDP_FLAG_SATURATED;
            }
        } else {
            int i = 0;
            while (i < LAST - 1 && a > p->opening_at_command[i + 1]) {
                ++i;
            }
            const svsdp_real lo = p->opening_at_command[i], hi = p->opening_at_command[i + 1];
            u = ((svsdp_real)i + (a - lo) / (hi - lo)) / (svsdp_real)LAST;
        }
    }
    if (flags != NULL) {
        *flags |= f;
    }
    return u;
}

svsdp_real svsdp_valve_flow(const svsdp_valve_params_t *p, svsdp_real u, svsdp_real p_Pa) {
    const svsdp_real c = svsdp_fmin(svsdp_fmax(u, SVSDP_R(0.0)), SVSDP_R(1.0)) * (svsdp_real)LAST;
    int i = (int)c;
    if (i >= LAST) {
        i = LAST - 1;
    }
    const svsdp_real f = c - (svsdp_real)i;
    const svsdp_real a = p->opening_at_command[i] + f * (p->opening_at_command[i + 1] - p->opening_at_command[i]);
    return p->flow_coefficient * a * root_drop(p, p_Pa);
}
