/* Proportional valve flow-to-command inversion (svsdp/valve.h). */
#include "svsdp/valve.h"

#include <stddef.h>

#include "valve_core.h"

#define LAST SVSDP_VALVE_LAST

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

svsdp_real svsdp_valve_command(const svsdp_valve_params_t *p, svsdp_real q_m3ps, svsdp_real p_Pa,
                               unsigned *flags) {
    return svsdp_valve_command_inline(p, q_m3ps, p_Pa, flags);
}

svsdp_real svsdp_valve_flow(const svsdp_valve_params_t *p, svsdp_real u, svsdp_real p_Pa) {
    return svsdp_valve_flow_inline(p, u, p_Pa);
}
