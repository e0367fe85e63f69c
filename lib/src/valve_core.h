/* The valve's characteristic inline (svsdp/valve.h), for the controller,
 * which calls it four times a cycle: a call costs more than the
 * work (the live floating-point registers are spilled). svsdp_valve_command
 * and svsdp_valve_flow are these. Private: not installed. */
#ifndef SVSDP_SRC_VALVE_CORE_H
#define SVSDP_SRC_VALVE_CORE_H

#include "svsdp/valve.h"

#include <stddef.h>

#include "minmax.h"

#define SVSDP_VALVE_LAST (SVSDP_VALVE_TABLE_POINTS - 1)

static inline svsdp_real svsdp_valve_root_drop(const svsdp_valve_params_t *p, svsdp_real p_Pa) {
    return svsdp_sqrt(svsdp_fmax(p_Pa - p->tank_pressure_Pa, p->dp_min_Pa));
}

/* svsdp_valve_command with root = svsdp_valve_root_drop(p, p_Pa), which a
 * caller with two uses of one pressure computes once. */
static inline svsdp_real svsdp_valve_command_at(const svsdp_valve_params_t *p, svsdp_real q_m3ps, svsdp_real p_Pa,
                                                svsdp_real root, unsigned *flags) {
    unsigned f = 0u;
    svsdp_real u = SVSDP_R(0.0);
    if (!svsdp_finite(q_m3ps) || !svsdp_finite(p_Pa)) {
        f |= SVSDP_FLAG_INPUT_INVALID;
    } else if (q_m3ps < SVSDP_R(0.0)) {
        f |= SVSDP_FLAG_INFEASIBLE;
    } else {
        const svsdp_real a = q_m3ps / (p->flow_coefficient * root);
        if (a >= SVSDP_R(1.0)) {
            u = SVSDP_R(1.0);
            if (a > SVSDP_R(1.0)) {
                f |= SVSDP_FLAG_SATURATED;
            }
        } else {
            int i = 0;
            while (i < SVSDP_VALVE_LAST - 1 && a > p->opening_at_command[i + 1]) {
                ++i;
            }
            const svsdp_real lo = p->opening_at_command[i], hi = p->opening_at_command[i + 1];
            u = ((svsdp_real)i + (a - lo) / (hi - lo)) / (svsdp_real)SVSDP_VALVE_LAST;
        }
    }
    if (flags != NULL) {
        *flags |= f;
    }
    return u;
}

static inline svsdp_real svsdp_valve_command_inline(const svsdp_valve_params_t *p, svsdp_real q_m3ps, svsdp_real p_Pa,
                                                    unsigned *flags) {
    return svsdp_valve_command_at(p, q_m3ps, p_Pa, svsdp_valve_root_drop(p, p_Pa), flags);
}

/* svsdp_valve_flow with root = svsdp_valve_root_drop(p, p_Pa). */
static inline svsdp_real svsdp_valve_flow_at(const svsdp_valve_params_t *p, svsdp_real u, svsdp_real root) {
    const svsdp_real c = svsdp_fmin(svsdp_fmax(u, SVSDP_R(0.0)), SVSDP_R(1.0)) * (svsdp_real)SVSDP_VALVE_LAST;
    int i = (int)c;
    if (i >= SVSDP_VALVE_LAST) {
        i = SVSDP_VALVE_LAST - 1;
    }
    const svsdp_real f = c - (svsdp_real)i;
    const svsdp_real a = p->opening_at_command[i] + f * (p->opening_at_command[i + 1] - p->opening_at_command[i]);
    return p->flow_coefficient * a * root;
}

static inline svsdp_real svsdp_valve_flow_inline(const svsdp_valve_params_t *p, svsdp_real u, svsdp_real p_Pa) {
    return svsdp_valve_flow_at(p, u, svsdp_valve_root_drop(p, p_Pa));
}

#endif /* SVSDP_SRC_VALVE_CORE_H */
