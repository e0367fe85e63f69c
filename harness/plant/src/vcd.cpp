// Valve-controlled drive baseline (svsdp_vcd.h): parameter table, create,
// reset, step. The cylinder laws are the plant's (components.hpp).
//
// Step size. The default is 250 us, as for the SvSDP plant, so that four
// steps make the 1 ms control period. Classical RK4 is stable for
// |lambda dt| < 2.78 on the real axis; the fastest modes here are
//   - the regularised Coulomb friction at standstill, k_t F_S / m
//     = 1700 * 1791 / 658, about 4600 1/s: 1.16 at 250 us;
//   - a chamber behind an open edge with a small pressure drop, where the
//     orifice is laminar: beta/V * K / sqrt(dp_t) = 7.5e8 / 0.36e-3 *
//     2.5e-7 / sqrt(2e4), about 3700 1/s at the smallest volume (x = 0):
//     0.92 (0.75 at the scenarios' x >= 0.05 m);
//   - the spool (80 Hz, zeta 0.7: 503 rad/s, 0.13) and the hydraulic
//     mode (100-200 rad/s over the stroke, < 0.05).
// So 250 us keeps a factor of more than two from the stability bound, which
// is why SVSDP_VCD_MAX_STEP_S is 250 us; accuracy is shown by the
// step-halving test (tests/test_vcd.py), not assumed.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>

#include "components.hpp"
#include "param_error.hpp"
#include "svsdp_vcd.h"

namespace {

#define ROW(name, unit, lo, hi, field) \
    {name, unit, lo, hi, 0, SVSDP_STORE_DOUBLE, offsetof(svsdp_vcd_params_t, field), 1, nullptr, 0}

// Plausibility bounds for a drive of this class; they catch unit slips.
const svsdp_config_key_t kTable[] = {
    ROW("supply.pressure", "Pa", 1e6, 4e7, supply_pressure_Pa),
    ROW("valve.flow_coefficient", "m^3/(s*Pa^0.5)", 1e-10, 1e-4, valve_flow_coefficient),
    ROW("valve.laminar_pressure", "Pa", 1.0, 1e6, valve_laminar_pressure_Pa),
    ROW("valve.leakage", "m^3/(s*Pa)", 0.0, 1e-10, valve_leakage_m3psPa),
    ROW("valve.natural_frequency", "rad/s", 1.0, 1e4, valve_natural_frequency_radps),
    ROW("valve.damping", "1", 0.1, 5.0, valve_damping),
    ROW("integration.step", "s", 1e-7, SVSDP_VCD_MAX_STEP_S, integration_step_s),
};
#undef ROW
constexpr size_t kCount = sizeof(kTable) / sizeof(kTable[0]);


using State = Eigen::Matrix<double, SVSDP_VCD_NSTATE, 1>;

struct Held {
    double u, f_ext;
    bool clamped;
};

// Edge flows of the 4/3 valve for spool position y; every flow is counted
// in the direction of its arrow (P->A, A->T, P->B, B->T) and reverses with
// its pressure drop, as a real orifice does.
struct Edges {
    double pa, at, pb, bt, leak;
};

Edges edges(const svsdp_vcd_model_t &m, double y, double pA, double pB) {
    const svsdp_vcd_params_t &p = m.p;
    const double ps = p.supply_pressure_Pa, pT = m.cyl.p.tank_pressure_Pa;
    const double a = std::clamp(y, -1.0, 1.0);   // the spool's stroke ends the opening
    const double K = p.valve_flow_coefficient, dpt = p.valve_laminar_pressure_Pa;
    Edges e{0.0, 0.0, 0.0, 0.0, p.valve_leakage_m3psPa * (ps - pT)};
    if (a > 0.0) {
        e.pa = K * a * svsdp::sqrt_reg(ps - pA, dpt);
        e.bt = K * a * svsdp::sqrt_reg(pB - pT, dpt);
    } else if (a < 0.0) {
        e.pb = -K * a * svsdp::sqrt_reg(ps - pB, dpt);
        e.at = -K * a * svsdp::sqrt_reg(pA - pT, dpt);
    }
    return e;
}

void derivative(const svsdp_vcd_model_t &m, const State &s, const Held &h, State &ds,
                svsdp_vcd_outputs_t *out) {
    const svsdp_plant_params_t &c = m.cyl.p;
    const double x = s[SVSDP_VCD_X], v = s[SVSDP_VCD_V];
    const double pA = s[SVSDP_VCD_PA], pB = s[SVSDP_VCD_PB];
    const double Ap = m.cyl.area_a_m2, Ar = m.cyl.area_b_m2;
    const Edges e = edges(m, s[SVSDP_VCD_Y], pA, pB);
    const double q_leak_ab = c.cylinder_leakage_m3psPa * (pA - pB);
    const double VA = c.dead_volume_a_m3 + x * Ap;
    const double VB = c.dead_volume_b_m3 + (c.stroke_m - x) * Ar;
    const double beta_a = svsdp::bulk_modulus(m.cyl, pA), beta_b = svsdp::bulk_modulus(m.cyl, pB);
    const double f_fric = svsdp::friction(c, v);
    const double f_stop = svsdp::end_stop_force(c, x, v);
    const double acc = (pA * Ap - pB * Ar - f_fric - h.f_ext + f_stop) / c.moving_mass_kg;
    const double wv = m.p.valve_natural_frequency_radps, zv = m.p.valve_damping;

    ds[SVSDP_VCD_X] = v;
    ds[SVSDP_VCD_V] = acc;
    ds[SVSDP_VCD_PA] = beta_a / VA * (e.pa - e.at - q_leak_ab - Ap * v);
    ds[SVSDP_VCD_PB] = beta_b / VB * (e.pb - e.bt + q_leak_ab + Ar * v);
    ds[SVSDP_VCD_Y] = s[SVSDP_VCD_Y_DOT];
    ds[SVSDP_VCD_Y_DOT] = wv * wv * (h.u - s[SVSDP_VCD_Y]) - 2.0 * zv * wv * s[SVSDP_VCD_Y_DOT];

    if (!out) return;
    const double ps = m.p.supply_pressure_Pa, pT = c.tank_pressure_Pa;
    out->x_m = x;
    out->xdot_mps = v;
    out->xddot_mps2 = acc;
    out->pA_Pa = pA;
    out->pB_Pa = pB;
    out->spool_pos = s[SVSDP_VCD_Y];
    out->q_a_m3ps = e.pa - e.at;
    out->q_b_m3ps = e.bt - e.pb;
    out->q_supply_m3ps = e.pa + e.pb + e.leak;
    out->q_tank_m3ps = e.at + e.bt + e.leak;
    out->q_leak_ab_m3ps = q_leak_ab;
    out->supply_power_W = ps * out->q_supply_m3ps;
    out->hydraulic_output_power_W = v * h.f_ext;
    // q and dp have the same sign on every edge, so each term is >= 0
    out->throttling_loss_W = e.pa * (ps - pA) + e.at * (pA - pT) + e.pb * (ps - pB) +
                             e.bt * (pB - pT) + e.leak * (ps - pT);
    out->friction_force_N = f_fric;
    out->end_stop_force_N = f_stop;
    out->beta_a_Pa = beta_a;
    out->beta_b_Pa = beta_b;
    out->end_stop_contact = f_stop != 0.0 ? 1 : 0;
}

void finish_outputs(const svsdp_vcd_model_t &m, svsdp_vcd_state_t &st, const State &s, const Held &h) {
    State ds;
    derivative(m, s, h, ds, &st.out);
    st.out.t_s = st.t_s;
    st.out.valve_cmd_clamped = h.clamped ? 1 : 0;
}

double vapour_floor_gauge(const svsdp_plant_params_t &c) {
    return c.min_absolute_pressure_Pa - c.atmospheric_pressure_Pa;
}

}  // namespace

extern "C" size_t svsdp_vcd_param_count(void) { return kCount; }

extern "C" const svsdp_config_key_t *svsdp_vcd_param_info(size_t i) {
    return i < kCount ? &kTable[i] : nullptr;
}

extern "C" int svsdp_vcd_create(svsdp_vcd_model_t *model, const svsdp_plant_model_t *cylinder,
                                const svsdp_vcd_params_t *params, char *err, size_t err_size) {
    if (!model || !cylinder || !params) return SVSDP_PLANT_E_NULL;
    if (err && err_size) err[0] = '\0';
    for (const auto &row : kTable) {
        const double v = *reinterpret_cast<const double *>(reinterpret_cast<const char *>(params) + row.offset);
        if (!std::isfinite(v) || v < row.min || v > row.max)
            return svsdp::param_error(err, err_size, "vcd parameter '%s' = %g is outside [%g, %g] %s", row.key, v,
                        row.min, row.max, row.unit);
    }
    // A model not made by svsdp_plant_create (e.g. zeroed) has no areas.
    if (!(cylinder->area_a_m2 > 0.0 && cylinder->area_b_m2 > 0.0 && cylinder->p.moving_mass_kg > 0.0))
        return svsdp::param_error(err, err_size, "vcd cylinder model is not valid (area_a %g m^2, area_b %g m^2): "
                    "make it with svsdp_plant_create", cylinder->area_a_m2, cylinder->area_b_m2);
    const double pT = cylinder->p.tank_pressure_Pa;
    if (params->supply_pressure_Pa <= pT + 10.0 * params->valve_laminar_pressure_Pa)
        return svsdp::param_error(err, err_size, "vcd parameter '%s' = %g Pa must exceed the tank pressure %g Pa "
                    "by at least 10 laminar pressures (%g Pa)", "supply.pressure",
                    params->supply_pressure_Pa, pT, 10.0 * params->valve_laminar_pressure_Pa);
    model->p = *params;
    model->cyl = *cylinder;
    return SVSDP_PLANT_OK;
}

extern "C" int svsdp_vcd_reset(const svsdp_vcd_model_t *model, svsdp_vcd_state_t *state, double x_m,
                               double pA_Pa, double pB_Pa) {
    if (!model || !state) return SVSDP_PLANT_E_NULL;
    const svsdp_plant_params_t &c = model->cyl.p;
    const double p_floor = vapour_floor_gauge(c);
    if (!(x_m >= 0.0 && x_m <= c.stroke_m) || !(pA_Pa >= p_floor && pA_Pa < 1e9) ||
        !(pB_Pa >= p_floor && pB_Pa < 1e9))
        return SVSDP_PLANT_E_INPUT;
    State s = State::Zero();
    s[SVSDP_VCD_X] = x_m;
    s[SVSDP_VCD_PA] = pA_Pa;
    s[SVSDP_VCD_PB] = pB_Pa;
    state->t_s = 0.0;
    state->steps = 0;
    state->cavitation_events = 0;
    Eigen::Map<State>(state->s) = s;
    finish_outputs(*model, *state, s, Held{0.0, 0.0, false});
    return SVSDP_PLANT_OK;
}

extern "C" int svsdp_vcd_step(const svsdp_vcd_model_t *model, svsdp_vcd_state_t *state,
                              const svsdp_vcd_inputs_t *inputs, double dt_s) {
    if (!model || !state || !inputs) return SVSDP_PLANT_E_NULL;
    if (!std::isfinite(inputs->valve_cmd) || !std::isfinite(inputs->load_force_N)) return SVSDP_PLANT_E_INPUT;
    if (!(dt_s > 0.0 && dt_s <= SVSDP_VCD_MAX_STEP_S)) return SVSDP_PLANT_E_STEP;
    Held h;
    h.u = std::clamp(inputs->valve_cmd, -1.0, 1.0);
    h.f_ext = inputs->load_force_N;
    h.clamped = h.u != inputs->valve_cmd;

    State s = Eigen::Map<const State>(state->s);
    State k1, k2, k3, k4;
    derivative(*model, s, h, k1, nullptr);
    derivative(*model, s + 0.5 * dt_s * k1, h, k2, nullptr);
    derivative(*model, s + 0.5 * dt_s * k2, h, k3, nullptr);
    derivative(*model, s + dt_s * k3, h, k4, nullptr);
    s += dt_s / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    if (!s.allFinite()) return SVSDP_PLANT_E_DIVERGED;

    const double p_floor = vapour_floor_gauge(model->cyl.p);
    long cavitation = 0;
    for (int i : {SVSDP_VCD_PA, SVSDP_VCD_PB}) {
        if (s[i] < p_floor) {
            s[i] = p_floor;
            ++cavitation;
        }
    }
    Eigen::Map<State>(state->s) = s;
    state->t_s += dt_s;
    state->steps += 1;
    state->cavitation_events += cavitation;
    finish_outputs(*model, *state, s, h);
    return SVSDP_PLANT_OK;
}
