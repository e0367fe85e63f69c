/*
 * svsdp/valve.h - proportional valve flow-to-command inversion.
 *
 * The valve model is Q = Kv * a(u) * sqrt(p - pT) with the opening a(u) a
 * piecewise-linear table of SVSDP_VALVE_TABLE_POINTS points at the commands
 * 0, 0.1, ..., 1 (the data-sheet characteristic; configs/plant.yaml). The
 * inversion uses the measured pressure drop, taken at least dp_min_Pa so a
 * small drop cannot ask for an infinite opening. Cost: O(table points), one
 * sqrt, one division.
 */
#ifndef SVSDP_VALVE_H
#define SVSDP_VALVE_H

#include "svsdp/types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SVSDP_VALVE_TABLE_POINTS 11

typedef struct {
    svsdp_real flow_coefficient;   /* Kv, m^3/(s Pa^0.5), fully open */
    svsdp_real opening_at_command[SVSDP_VALVE_TABLE_POINTS]; /* 0 ... 1, strictly increasing */
    svsdp_real tank_pressure_Pa;   /* gauge */
    svsdp_real dp_min_Pa;          /* smallest pressure drop used, > 0 */
} svsdp_valve_params_t;

/* SVSDP_OK, SVSDP_E_NULL or SVSDP_E_PARAM (Kv or dp_min <= 0, a table that
 * does not start at 0, end at 1 and increase strictly, a non-finite value). */
int svsdp_valve_check(const svsdp_valve_params_t *params);

/* Command in [0, 1] that passes q_m3ps at upstream pressure p_Pa, returned
 * on every path. Flags (ORed into *flags, which the caller clears, so that
 * several calls collect theirs; may be NULL): SATURATED when q needs more
 * than fully open, INFEASIBLE when q < 0 (the valve can only bleed: command
 * 0), INPUT_INVALID (command 0: shut) for NaN/inf. */
svsdp_real svsdp_valve_command(const svsdp_valve_params_t *params, svsdp_real q_m3ps, svsdp_real p_Pa,
                               unsigned *flags);

/* The forward characteristic: flow at command u (clamped to [0, 1]) and
 * upstream pressure p_Pa (drop taken at least dp_min_Pa). */
svsdp_real svsdp_valve_flow(const svsdp_valve_params_t *params, svsdp_real u, svsdp_real p_Pa);

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_VALVE_H */
