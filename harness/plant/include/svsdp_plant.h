/*
 * svsdp_plant.h - non-linear simulator of the SvSDP cylinder drive (C ABI).
 *
 * The equations are in docs/plant-model.md. The split follows MuJoCo:
 *   svsdp_plant_params_t  raw parameters (SI units, gauge pressures), filled
 *                         by the caller, e.g. from configs/plant.yaml;
 *   svsdp_plant_model_t   constant model: validated parameters plus derived
 *                         constants, made once by svsdp_plant_create();
 *   svsdp_plant_state_t   mutable state plus the outputs of the last step.
 * The caller owns all three (fixed layout, no allocation anywhere), so one
 * model can drive any number of states.
 *
 * Return codes: SVSDP_PLANT_OK (0) or a negative SVSDP_PLANT_E_* value.
 * Nothing here keeps global state; all functions are reentrant.
 */
#ifndef SVSDP_PLANT_H
#define SVSDP_PLANT_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

enum {
    SVSDP_PLANT_OK = 0,
    SVSDP_PLANT_E_NULL = -2,      /* a required pointer was NULL */
    SVSDP_PLANT_E_PARAM = -3,     /* a parameter is out of range (see err) */
    SVSDP_PLANT_E_INPUT = -4,     /* an input is NaN/inf or out of range */
    SVSDP_PLANT_E_STEP = -5,      /* dt_s <= 0, non-finite or > max step */
    SVSDP_PLANT_E_DIVERGED = -6   /* the step produced a non-finite state */
};

#include "svsdp_hosted/plant_params.h"

/* Constant model: the validated parameters plus derived constants. */
typedef struct {
    svsdp_plant_params_t p;
    double area_a_m2;              /* Ap */
    double area_b_m2;              /* Ar, annulus */
    double area_ratio;             /* alpha = Ar/Ap */
    double oil_air_ratio;          /* (1 - eps)/eps, 1 */
    double inv_polytropic_index;   /* 1/kappa, 1 */
} svsdp_plant_model_t;

/* Inputs held over one step. */
typedef struct {
    double wm_ref_radps;   /* drive speed reference, clamped to the limit */
    double valve_a_cmd;    /* AV command, 1, [0, 1] (clamped, flagged) */
    double valve_b_cmd;    /* BV command, 1, [0, 1] (clamped, flagged) */
    double load_force_N;   /* external force, positive against extension */
    double hold_valve_a_cmd; /* PVLH valve A opening command, 1, [0, 1]
                                (clamped, flagged); ignored unless PVLH */
    double hold_valve_b_cmd; /* PVLH valve B, as A */
} svsdp_plant_inputs_t;

/* Outputs, recomputed by reset and by every successful step. Flows in m^3/s
 * with the sign of the arrow in docs/plant-model.md. */
typedef struct {
    double t_s;
    double x_m, xdot_mps, xddot_mps2;
    double pA_Pa, pB_Pa, pm2_Pa;
    double wm_radps, wm_dot_radps2;
    double q_p1_m3ps;        /* P1 into A */
    double q_p2_m3ps;        /* P2 into m2 */
    double q_p3_m3ps;        /* P3 out of B */
    double q_cvap21_m3ps;    /* m2 -> A (P2 delivering) */
    double q_cvt2_m3ps;      /* T -> m2 (P2 idling) */
    double q_acva_m3ps;      /* anti-cavitation T -> A */
    double q_acvb_m3ps;      /* anti-cavitation T -> B */
    double q_rva_m3ps;       /* relief A -> T */
    double q_rvb_m3ps;       /* relief B -> T */
    double q_av_m3ps;        /* proportional valve A -> T */
    double q_bv_m3ps;        /* proportional valve B -> T */
    double q_leak_ab_m3ps;   /* cylinder leakage A -> B */
    double valve_a_opening;  /* 1, after the characteristic table */
    double valve_b_opening;
    double friction_force_N;
    double pump_torque_Nm;   /* T_p, eq. 28-29 */
    double motor_torque_Nm;  /* J w' + T_p */
    double copper_loss_W;    /* eq. 30-31: 3 R_w (T_m / k_t)^2 */
    double pump_power_W;     /* eq. 32: T_p w */
    double electrical_power_W; /* input estimate: T_m w + copper loss */
    double load_force_N;     /* the external force held over the step */
    double hydraulic_output_power_W; /* xdot * load force */
    double p_line_a_Pa, p_line_b_Pa; /* manifold side of the load-hold
                                        valves (= pA, pB without them) */
    double q_hold_a_m3ps;    /* line A -> chamber A through its hold valve */
    double q_hold_b_m3ps;    /* line B -> chamber B */
    double hold_a_opening, hold_b_opening; /* 1 (1 without hold valves) */
    double p_pilot_a_Pa, p_pilot_b_Pa; /* POCV: pilot pressure on valve A (the
                                        lagged line B) and on B; 0 otherwise */
    double beta_a_Pa, beta_b_Pa; /* effective bulk moduli */
    double contact_force_N;  /* the workpiece's push back on the piston (>= 0; params contact.*) */
    /* flags of the last step: 1 when the condition occurred */
    int speed_ref_clamped;
    int valve_cmd_clamped;
    int drive_limited;       /* acceleration or torque bound active */
    int end_stop_contact;
} svsdp_plant_outputs_t;

#define SVSDP_PLANT_NSTATE 15

/* Mutable state. Section "integrated": the ODE state; "counters": totals
 * since reset; "out": computed from the state by reset/step. */
typedef struct {
    double t_s;
    /* integrated: x, v, pA, pB, pm2, yA, yA', yB, yB', w, a, then the
     * load-hold line pressures pLA, pLB (algebraic: solved, stored) and
     * the hold valves' states hA, hB (PVLH: spool, 1; POCV: pilot, Pa) */
    double s[SVSDP_PLANT_NSTATE];
    /* counters */
    long steps;
    long cavitation_events;  /* pressure raised to the vapour floor */
    svsdp_plant_outputs_t out;
} svsdp_plant_state_t;

/* Index of each integrated state in svsdp_plant_state_t.s */
enum {
    SVSDP_PLANT_X = 0, SVSDP_PLANT_V, SVSDP_PLANT_PA, SVSDP_PLANT_PB,
    SVSDP_PLANT_PM2, SVSDP_PLANT_YA, SVSDP_PLANT_YA_DOT, SVSDP_PLANT_YB,
    SVSDP_PLANT_YB_DOT, SVSDP_PLANT_W, SVSDP_PLANT_A, SVSDP_PLANT_PLA,
    SVSDP_PLANT_PLB, SVSDP_PLANT_HA, SVSDP_PLANT_HB
};

/* Validate params and build the model. On SVSDP_PLANT_E_PARAM a message
 * naming the parameter, its value and the expected range and unit is written
 * to err (NUL-terminated, truncated to err_size; err may be NULL).
 * Cost: O(parameters). */
int svsdp_plant_create(svsdp_plant_model_t *model,
                       const svsdp_plant_params_t *params,
                       char *err, size_t err_size);

/* Put the plant at rest at x_m (within the stroke) with chamber pressures
 * pA_Pa, pB_Pa (gauge, above the vapour floor); see docs "Reset".
 * Returns SVSDP_PLANT_E_INPUT (state untouched) when out of range. */
int svsdp_plant_reset(const svsdp_plant_model_t *model,
                      svsdp_plant_state_t *state,
                      double x_m, double pA_Pa, double pB_Pa);

/* Advance by dt_s (0 < dt_s <= SVSDP_PLANT_MAX_STEP_S) with inputs held constant.
 * Cost: one manifold Newton solve (typ. 3-6 iterations) plus four RK4
 * derivative evaluations; with load-hold valves also Newton solves of the
 * two line nodes (docs "Integration", "Line nodes": 10-12 samples of
 * their flow balances per step); no allocation. On any error the state is left
 * unchanged: SVSDP_PLANT_E_INPUT for a NaN/inf input, SVSDP_PLANT_E_STEP for a
 * bad dt_s, SVSDP_PLANT_E_DIVERGED if the result is not finite. */
int svsdp_plant_step(const svsdp_plant_model_t *model,
                     svsdp_plant_state_t *state,
                     const svsdp_plant_inputs_t *inputs, double dt_s);

/* Run n_steps steps of dt_s, step k with inputs[k]; after every
 * log_every-th step the outputs are copied to log[k / log_every] (log may be
 * NULL; it must hold n_steps / log_every entries). state->out is computed
 * only for the logged steps and the last one, which makes a rollout about a
 * fifth cheaper per step than svsdp_plant_step. Stops at the first error
 * and returns it; *done_steps (may be NULL) says how many steps succeeded. */
int svsdp_plant_rollout(const svsdp_plant_model_t *model, svsdp_plant_state_t *state,
                        const svsdp_plant_inputs_t *inputs, long n_steps, double dt_s,
                        svsdp_plant_outputs_t *log, long log_every, long *done_steps);

/* n_steps steps of dt_s with inputs held constant (one control period):
 * state->out is computed after the last step only, as svsdp_plant_rollout
 * does, which makes it cheaper than n_steps calls of svsdp_plant_step with
 * the same state. Stops at the first error and returns it (the state is
 * then the last good one). */
int svsdp_plant_advance(const svsdp_plant_model_t *model, svsdp_plant_state_t *state,
                        const svsdp_plant_inputs_t *inputs, long n_steps, double dt_s);

/* Linear model of docs/plant-model.md "Linearisation".
 * States [x, v, pA, pB, w, a, QAV, QAV', QBV, QBV'], inputs [w_ref, QAV_ref,
 * QBV_ref], outputs [x, pA, pB]; row-major. */
#define SVSDP_PLANT_LIN_NX 10
#define SVSDP_PLANT_LIN_NU 3
#define SVSDP_PLANT_LIN_NY 3
typedef struct {
    double A[SVSDP_PLANT_LIN_NX][SVSDP_PLANT_LIN_NX];
    double B[SVSDP_PLANT_LIN_NX][SVSDP_PLANT_LIN_NU];
    double C[SVSDP_PLANT_LIN_NY][SVSDP_PLANT_LIN_NX];
    double D[SVSDP_PLANT_LIN_NY][SVSDP_PLANT_LIN_NU];
    double beta_Pa;              /* bulk modulus used, beta(p0) */
    double volume_a_m3, volume_b_m3;
    double natural_frequency_Hz; /* sqrt(beta/m (Ap^2/VA + Ar^2/VB))/(2 pi) */
} svsdp_plant_linear_t;

/* Linearise at position x_m (within the stroke), both chambers at p0_Pa
 * (gauge, above the vapour floor), direction +1 (P2 on, w >= 0) or -1.
 * Returns SVSDP_PLANT_E_INPUT for an operating point out of range. O(1). */
int svsdp_plant_linearize(const svsdp_plant_model_t *model, double x_m,
                          double p0_Pa, int direction,
                          svsdp_plant_linear_t *lin);

/* Effective bulk modulus at gauge pressure p_Pa (docs: beta(p)). O(1). */
double svsdp_plant_bulk_modulus(const svsdp_plant_model_t *model, double p_Pa);

#ifdef __cplusplus
}
#endif
#endif /* SVSDP_PLANT_H */
