/*
 * svsdp_vcd.h - valve-controlled drive (VCD) baseline on the SvSDP cylinder
 * (C ABI): a constant-pressure supply and a critically centred proportional
 * 4/3 valve moving the same cylinder and load as the SvSDP (paper fig. 10).
 *
 * The cylinder, fluid and mechanics (areas, dead volumes, bulk modulus with
 * entrained air, friction, end stops, tank pressure, vapour floor, cylinder
 * leakage A -> B) come from an svsdp_plant_model_t made by
 * svsdp_plant_create from configs/plant.yaml, through the same component
 * laws (harness/plant/src/components.hpp); the pumps, check, relief and
 * 2/2 valves of that model are not used. The VCD's own parameters are in
 * svsdp_vcd_params_t (configs/vcd.yaml).
 *
 *   q_PA = K a sqrt_reg(ps - pA), q_BT = K a sqrt_reg(pB - pT)   a >= 0
 *   q_PB = K |a| sqrt_reg(ps - pB), q_AT = K |a| sqrt_reg(pA - pT)   a < 0
 *   a = clamp(y, -1, 1)   spool position y (1 = fully open P->A, B->T)
 *   y'' = wv^2 (u - y) - 2 zeta wv y'
 *   pA' = beta(pA)/VA(x) (q_PA - q_AT - q_LAB - Ap v)
 *   pB' = beta(pB)/VB(x) (q_PB - q_BT + q_LAB + Ar v)
 *   m v' = pA Ap - pB Ar - F_f(v) - F_load + F_stop
 *
 * The supply is ideal: exactly ps whatever the flow, delivering exactly the
 * flow drawn (a loss-free pressure-compensated pump, no relief valve
 * flow, no pump or motor loss). supply_power_W = ps q_supply is therefore a
 * lower bound on what a real VCD power unit draws: the comparison favours
 * the VCD.
 *
 * Same conventions and return codes as svsdp_plant.h (SVSDP_PLANT_OK,
 * SVSDP_PLANT_E_*): SI units, gauge pressures, caller-owned structs, no
 * allocation, no global state, all functions reentrant.
 */
#ifndef SVSDP_VCD_H
#define SVSDP_VCD_H

#include <stddef.h>

#include "svsdp_plant.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Raw VCD parameters, all doubles (addressed by offset from the table). */
typedef struct {
    double supply_pressure_Pa;             /* ps, gauge, constant */
    double valve_flow_coefficient;         /* K, m^3/(s Pa^0.5) per metering edge, fully open */
    double valve_laminar_pressure_Pa;      /* orifice law laminar below this dp */
    double valve_leakage_m3psPa;           /* internal leakage P -> T, laminar */
    double valve_natural_frequency_radps;  /* spool, second order */
    double valve_damping;                  /* spool, 1 */
    double integration_step_s;             /* the step the harness uses */
} svsdp_vcd_params_t;

/* Parameter table (same row type as the plant's): names match vcd.yaml. */
size_t svsdp_vcd_param_count(void);
const svsdp_config_key_t *svsdp_vcd_param_info(size_t i);

/* Constant model: validated parameters plus a copy of the cylinder model,
 * so the VCD model does not depend on the plant model's lifetime. */
typedef struct {
    svsdp_vcd_params_t p;
    svsdp_plant_model_t cyl;
} svsdp_vcd_model_t;

/* Inputs held over one step. */
typedef struct {
    double valve_cmd;      /* u, 1, [-1, 1] (clamped, flagged); > 0 extends */
    double load_force_N;   /* external force, positive against extension */
} svsdp_vcd_inputs_t;

/* Outputs, recomputed by reset and every successful step (at the state
 * after the step, with the inputs of that step). */
typedef struct {
    double t_s;
    double x_m, xdot_mps, xddot_mps2;
    double pA_Pa, pB_Pa;
    double spool_pos;                  /* y, 1 */
    double q_a_m3ps;                   /* into A through the valve: q_PA - q_AT */
    double q_b_m3ps;                   /* out of B through the valve: q_BT - q_PB */
    double q_supply_m3ps;              /* drawn from the supply: q_PA + q_PB + leakage */
    double q_tank_m3ps;                /* returned to tank: q_AT + q_BT + leakage */
    double q_leak_ab_m3ps;             /* cylinder leakage A -> B */
    double supply_power_W;             /* ps q_supply: the VCD's input power */
    double hydraulic_output_power_W;   /* xdot load_force */
    double throttling_loss_W;          /* sum of q dp over the four edges and the P->T leakage */
    double friction_force_N;
    double end_stop_force_N;
    double beta_a_Pa, beta_b_Pa;       /* effective bulk moduli */
    int valve_cmd_clamped;             /* 1 when u was outside [-1, 1] */
    int end_stop_contact;
} svsdp_vcd_outputs_t;

#define SVSDP_VCD_NSTATE 6
enum { SVSDP_VCD_X = 0, SVSDP_VCD_V, SVSDP_VCD_PA, SVSDP_VCD_PB, SVSDP_VCD_Y, SVSDP_VCD_Y_DOT };

typedef struct {
    double t_s;
    double s[SVSDP_VCD_NSTATE];   /* x, v, pA, pB, y, y' */
    long steps;
    long cavitation_events;       /* pressure raised to the vapour floor */
    svsdp_vcd_outputs_t out;
} svsdp_vcd_state_t;

/* Validate params against the table and the cylinder model (which must come
 * from svsdp_plant_create) and build the model. On SVSDP_PLANT_E_PARAM a
 * message naming the parameter, its value, the range and unit is written to
 * err (may be NULL). O(parameters). */
int svsdp_vcd_create(svsdp_vcd_model_t *model, const svsdp_plant_model_t *cylinder,
                     const svsdp_vcd_params_t *params, char *err, size_t err_size);

/* At rest at x_m (within the stroke), pressures pA_Pa, pB_Pa (gauge, above
 * the vapour floor), spool centred. SVSDP_PLANT_E_INPUT (state untouched)
 * when out of range. */
int svsdp_vcd_reset(const svsdp_vcd_model_t *model, svsdp_vcd_state_t *state,
                    double x_m, double pA_Pa, double pB_Pa);

/* Advance by dt_s (0 < dt_s <= SVSDP_VCD_MAX_STEP_S), inputs held: classical
 * RK4, then the vapour floor. Four derivative evaluations, no allocation.
 * State unchanged on error: SVSDP_PLANT_E_INPUT (NaN/inf input),
 * SVSDP_PLANT_E_STEP, SVSDP_PLANT_E_DIVERGED. */
int svsdp_vcd_step(const svsdp_vcd_model_t *model, svsdp_vcd_state_t *state,
                   const svsdp_vcd_inputs_t *inputs, double dt_s);

#define SVSDP_VCD_MAX_STEP_S 2.5e-4

#ifdef __cplusplus
}
#endif
#endif /* SVSDP_VCD_H */
