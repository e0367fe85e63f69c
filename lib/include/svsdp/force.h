/*
 * svsdp/force.h - force (load-pressure) control: closed-loop control of the
 * piston force F = AA pA - AB pB = AA pL (pL = pA - alpha pB) through the
 * load flow QL, with the level loop unchanged (docs/control.md "Force
 * control"). PLCopen Part 6 MC_LoadControl is a thin wrapper over it.
 *
 *   C_eff(x) = C_L(x) + Ap^2 / k_c       the load-pressure capacitance plus
 *                                        the contact's compliance seen as flow
 *   QL = C_eff (dF_ref/dt / Ap + omega_c e) + I,    e = F_ref / Ap - pL
 *   dI/dt = C_eff omega_c / ti e         (I in m^3/s: it carries the leakage)
 *
 * so the loop QL -> pL ~ 1/(C_eff s) crosses over at omega_c at every
 * position (the gain is scheduled with C_eff(x), like the level loop's with
 * C_H). The setpoint F_ref ramps from the measured force at the switch to
 * the target with its rate limited to rate_max_Nps and the rate's change to
 * rate_change_Nps2 (it brakes in time to arrive at rest); its rate is the
 * feed-forward, so the ramp is followed without a lag and the command does
 * not jump at the switch (the rate starts at 0).
 * Bumpless entry: svsdp_force_start presets I with the load flow the motion
 * loop commanded last and starts the ramp at the measured force.
 *
 * Lost contact: the piston barely moves while it presses a workpiece (F/k_c,
 * 0.3 mm at 15 kN on 5e7 N/m); contact_lost is reported when it moves more
 * than window_m from where force control started or faster than
 * speed_max_mps (a first-order velocity estimate from the position).
 * Cost: O(1) per step, one sqrt while the setpoint moves. State: 7 reals.
 */
#ifndef SVSDP_FORCE_H
#define SVSDP_FORCE_H

#include "svsdp/types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    svsdp_real crossover_radps;        /* omega_c of the force loop, > 0 */
    svsdp_real ti_s;                   /* PI integral time, > 0 */
    svsdp_real contact_stiffness_Npm;  /* k_c the loop is designed for, > 0 */
    svsdp_real ql_max_m3ps;            /* |QL| limit, > 0 */
    svsdp_real rate_max_Nps;           /* setpoint ramp: |dF_ref/dt| limit, > 0 */
    svsdp_real rate_change_Nps2;       /* ... and of its change, > 0 */
    svsdp_real force_min_N, force_max_N; /* allowed setpoints, force_min_N < 0 < force_max_N */
    svsdp_real window_m;               /* lost contact: travel from the start beyond this, > 0 ... */
    svsdp_real speed_max_mps;          /* ... or |velocity| beyond this, > 0 */
    svsdp_real speed_filter_s;         /* time constant of the velocity estimate, > 0 */
} svsdp_force_params_t;

typedef struct {
    svsdp_real setpoint_N;             /* F_ref at this cycle's measurement time */
    svsdp_real rate_Nps;               /* its rate */
    svsdp_real target_N;               /* where it ramps to */
    svsdp_real integral_m3ps;          /* I */
    svsdp_real x_start_m;              /* position where force control started */
    svsdp_real last_x_m;
    svsdp_real v_est_mps;              /* velocity estimate */
} svsdp_force_state_t;

typedef struct {
    svsdp_real x_m;                    /* measured position */
    svsdp_real pL_Pa;                  /* load pressure (W2) */
    svsdp_real area_a_m2;              /* Ap */
    svsdp_real capacitance_m3pPa;      /* C_L(x) (svsdp_motion_schedule) */
    svsdp_real dt_s;                   /* > 0 */
    int hold;                          /* +1: a bound downstream holds QL up, the integral may not grow;
                                          -1: may not shrink; 0: free (the pressure limit's anti-windup) */
} svsdp_force_inputs_t;

typedef struct {
    svsdp_real ql_m3ps;                /* load flow command, |ql| <= ql_max */
    svsdp_real force_ref_N;            /* the ramp's setpoint */
    svsdp_real force_N;                /* measured: Ap pL */
    svsdp_real error_N;                /* force_ref - force */
    int contact_lost;                  /* 1: the window or the speed limit was exceeded */
    unsigned flags;                    /* SATURATED, INPUT_INVALID */
} svsdp_force_outputs_t;

/* SVSDP_OK, SVSDP_E_NULL or SVSDP_E_PARAM (a value out of its range). */
int svsdp_force_check(const svsdp_force_params_t *params);

/* Start force control bumplessly: the ramp at rest at the measured force
 * force_N (clamped into the allowed setpoints), the integral at ql_m3ps (the
 * load flow commanded last), the window about x_m. O(1). */
void svsdp_force_start(const svsdp_force_params_t *params, svsdp_force_state_t *state, svsdp_real x_m,
                       svsdp_real force_N, svsdp_real ql_m3ps);

/* A new target (N, within [force_min_N, force_max_N]: the caller checks);
 * the setpoint ramps to it from where it is, at its present rate. O(1). */
void svsdp_force_set(const svsdp_force_params_t *params, svsdp_force_state_t *state, svsdp_real target_N);

/* One cycle; every output field is written on every path. A NaN/inf input
 * or dt_s <= 0: flags = INPUT_INVALID, ql = the integral, force_ref = the
 * setpoint, force_N = error_N = 0, contact_lost = 0; the state is not
 * touched. */
void svsdp_force_step(const svsdp_force_params_t *params, svsdp_force_state_t *state,
                      const svsdp_force_inputs_t *in, svsdp_force_outputs_t *out);

#ifdef __cplusplus
}
#endif

#endif /* SVSDP_FORCE_H */
