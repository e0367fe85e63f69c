// Derivative, step and reset of the SvSDP plant (docs/plant-model.md).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "components.hpp"
#include "svsdp_plant.h"

namespace {

using State = Eigen::Matrix<double, SVSDP_PLANT_NSTATE, 1>;

// Inputs after clamping, with the flags that clamping raised.
struct Held {
    double w_cmd, u_a, u_b, f_ext, h_a, h_b;
    bool speed_clamped, valve_clamped;
};

Held hold_inputs(const svsdp_plant_params_t &p, const svsdp_plant_inputs_t &in) {
    Held h;
    h.w_cmd = std::clamp(in.wm_ref_radps, -p.drive_speed_limit_radps, p.drive_speed_limit_radps);
    h.u_a = std::clamp(in.valve_a_cmd, 0.0, 1.0);
    h.u_b = std::clamp(in.valve_b_cmd, 0.0, 1.0);
    h.h_a = std::clamp(in.hold_valve_a_cmd, 0.0, 1.0);
    h.h_b = std::clamp(in.hold_valve_b_cmd, 0.0, 1.0);
    h.f_ext = in.load_force_N;
    h.speed_clamped = h.w_cmd != in.wm_ref_radps;
    h.valve_clamped = h.u_a != in.valve_a_cmd || h.u_b != in.valve_b_cmd ||
                      h.h_a != in.hold_valve_a_cmd || h.h_b != in.hold_valve_b_cmd;
    return h;
}

// Root of a strictly decreasing f (a node's net inflow against its
// pressure) at or above the floor: bracket around the guess, then Illinois
// regula falsi with a bisection every fourth step (the bracket always
// shrinks, also when the root sits at one of its ends). Returns the sample
// with the smallest flow imbalance. At the floor with outflow still winning,
// the node sits at the floor (cavitation), as the chambers do.
template <class F>
double solve_node(F f, double guess, double p_floor) {
    double lo = std::max(guess - 1e4, p_floor), hi = lo + 2e4;
    double flo = f(lo), fhi = f(hi);
    for (double span = 2e4; flo < 0.0; span *= 2.0) {   // the root lies below lo
        if (lo <= p_floor) return p_floor;
        hi = lo;
        fhi = flo;
        lo = std::max(lo - span, p_floor);
        flo = f(lo);
    }
    for (double span = 2e4; fhi > 0.0; span *= 2.0) {   // the root lies above hi
        if (hi >= 1e9) return hi;
        lo = hi;
        flo = fhi;
        hi += span;
        fhi = f(hi);
    }
    double best = std::fabs(flo) <= std::fabs(fhi) ? lo : hi;
    double f_best = std::min(std::fabs(flo), std::fabs(fhi));
    int side = 0;
    for (int i = 0; i < 200 && f_best > 0.0 && hi - lo > 1e-9 * (1.0 + std::fabs(hi)); ++i) {
        double c = (i % 4 == 3) ? 0.5 * (lo + hi) : (lo * fhi - hi * flo) / (fhi - flo);
        if (!(c > lo && c < hi)) c = 0.5 * (lo + hi);
        const double fc = f(c);
        if (std::fabs(fc) < f_best) {
            best = c;
            f_best = std::fabs(fc);
        }
        if (fc > 0.0) {
            lo = c;
            flo = fc;
            if (side == 1) fhi *= 0.5;
            side = 1;
        } else {
            hi = c;
            fhi = fc;
            if (side == -1) flo *= 0.5;
            side = -1;
        }
    }
    return best;
}

// A flow (or a node's net inflow) and its slope against the line pressure.
struct Flow {
    double q, dq;
};

// Line-node root (f strictly decreasing, as for solve_node) by Newton's
// method on the net inflow and its slope, started at the caller's guess:
// the last solution (the previous stage's or step's line pressure), so that
// one to three samples usually do. Each sample narrows a bracket (f > 0: the
// root lies above); a Newton step that leaves it is replaced by the
// bisection, one below the floor by the floor itself. Converged when the
// Newton step is below 1e-6 relative, the manifold solve's rule: the
// iteration converges quadratically, so the error left after that step is
// of the order of the step squared over the pressure scale of the laws' bends
// (0.2 bar laminar region, 1.5 bar check valve ramp): at 100 bar a 10 Pa step
// leaves some mPa, below solve_node's bracket of 1e-9 relative (at the relief
// valve's kink, up to the step itself). f' = 0 (no leakage, every
// valve shut) or no convergence in 12 samples hands over to solve_node from
// the last sample. One sample at a time (take), so that the two lines'
// iterations can run side by side (solve_lines).
struct NewtonLine {
    static constexpr int max_samples = 12;
    double x, lo, hi;
    const double p_floor;
    bool has_lo = false, has_hi = false;
    enum { RUNNING, DONE, STUCK } state = RUNNING;
    int samples = 0;

    NewtonLine(double guess, double floor) : x(std::max(guess, floor)), lo(floor), hi(1e9), p_floor(floor) {}
    bool running() const { return state == RUNNING; }

    // the sample e = f(x), f'(x): x moves to the next iterate (or the root)
    void take(const Flow &e) {
        ++samples;
        if (e.q == 0.0) return finish(x);
        if (e.q > 0.0) {
            lo = x;
            has_lo = true;
        } else {
            if (x <= p_floor) return finish(p_floor);   // outflow wins at the floor (cavitation)
            hi = x;
            has_hi = true;
        }
        if (!(e.dq < 0.0)) return stuck();
        const double tol = 1e-6 * (1.0 + std::fabs(x));
        double next = x - e.q / e.dq;
        if (std::fabs(next - x) <= tol) return finish(next);
        if (!(next > lo && next < hi)) {
            if (has_lo && has_hi) {
                if (hi - lo <= tol) return finish(0.5 * (lo + hi));
                next = 0.5 * (lo + hi);
            } else if (next <= p_floor) {
                next = p_floor;
            } else {
                return stuck();   // above 1e9 or not a number
            }
        }
        x = next;
        if (samples >= max_samples) stuck();
    }
    void finish(double root) {
        x = root;
        state = DONE;
    }
    void stuck() { state = STUCK; }

    // the root: after DONE, x; else the bracketing solver from x
    template <class F>
    double root(F f) const {
        return state == DONE ? x : solve_node([&](double pl) { return f(pl).q; }, x, p_floor);
    }
};

// A quantity sampled with its slope at the last Newton sample x_at, taken
// at the root: exact at x_at, linear within a converged step (the error is
// of the root's own order), recomputed (exact()) when the root lies further
// (it came from the bracketing solver).
struct Sampled {
    double x_at = std::numeric_limits<double>::quiet_NaN();
    Flow at{0.0, 0.0};
    template <class E>
    double at_root(double root, E exact) const {
        if (root == x_at) return at.q;
        if (std::fabs(root - x_at) <= 1e-6 * (1.0 + std::fabs(x_at))) return at.q + at.dq * (root - x_at);
        return exact();
    }
};

template <class F>
double solve_line(F f, double guess, double p_floor) {
    NewtonLine n(guess, p_floor);
    while (n.running()) n.take(f(n.x));
    return n.root(f);
}

// Both lines' roots, their Newton samples interleaved (the two iterations
// are independent: their latencies overlap).
template <class FA, class FB>
void solve_lines(FA fa, FB fb, double p_floor, double &pla, double &plb) {
    NewtonLine a(pla, p_floor), b(plb, p_floor);
    while (a.running() || b.running()) {
        if (a.running()) a.take(fa(a.x));
        if (b.running()) b.take(fb(b.x));
    }
    pla = a.root(fa);
    plb = b.root(fb);
}

// A load-hold valve in state h in front of a chamber at p_ch, against its
// line pressure (the states are held within a line solve). PVLH: h is the
// spool. POCV: a check valve (free flow line -> chamber) that the pilot also
// opens once ratio * (p_pilot - pT) beats the chamber pressure on the seat;
// h is the pilot pressure, the other line's pressure behind the pilot
// piston's lag (without it the two valves pilot each other within one step
// and chatter).
struct HoldValve {
    const svsdp_plant_params_t &p;
    const double p_ch;
    double fixed;   // PVLH: the opening; POCV: the pilot's opening
    const bool pocv;

    HoldValve(const svsdp_plant_params_t &params, double h, double p_chamber)
        : p(params), p_ch(p_chamber), pocv(params.load_hold_concept == SVSDP_PLANT_HOLD_POCV) {
        if (pocv) {
            const double pT = p.tank_pressure_Pa;
            fixed = svsdp::check_opening(p, p.hold_pilot_ratio * (h - pT) - (p_ch - pT));
        } else {
            // a seat valve: shut (no leakage) until the spool has travelled the overlap
            const double spool = h, overlap = p.hold_valve_seat_overlap;
            fixed = std::clamp((spool - overlap) / (1.0 - overlap), 0.0, 1.0);
        }
    }
    // the opening, 1, and its slope against the line pressure
    double opening(double p_line, double &slope) const {
        slope = 0.0;
        if (!pocv) return fixed;
        double free_slope;
        const double free = svsdp::check_opening(p, p_line - p_ch, free_slope);
        if (free < fixed) return fixed;
        slope = free_slope;
        return free;
    }
    double opening(double p_line) const {
        double slope;
        return opening(p_line, slope);
    }
    // flow line -> chamber and (with Slope) its slope against the line pressure
    template <bool Slope = true>
    Flow flow(double p_line) const {
        double d_open;
        const double open = opening(p_line, d_open);
        if (!(open > 0.0)) return {0.0, 0.0};
        if constexpr (!Slope)
            return {p.hold_valve_flow_coefficient * open *
                        svsdp::sqrt_reg(p_line - p_ch, p.valve_laminar_pressure_Pa), 0.0};
        double d_root;
        const double root = svsdp::sqrt_reg(p_line - p_ch, p.valve_laminar_pressure_Pa, d_root);
        const double k = p.hold_valve_flow_coefficient;
        return {k * open * root, k * (d_open * root + open * d_root)};
    }
};

// The manifold-side flows of each chamber's line at line pressure pl: what
// reaches the chamber directly without hold valves, or flows through the
// hold valve with them; with Slope also their slope against pl (for
// solve_line), else dq is 0.
struct Lines {
    const svsdp_plant_model_t &m;
    const State &s;

    double open_a() const { return svsdp::valve_opening(m.p, s[SVSDP_PLANT_YA]); }
    double open_b() const { return svsdp::valve_opening(m.p, s[SVSDP_PLANT_YB]); }
    template <bool Slope = true>
    Flow valve_flow(double open, double pl) const {
        if (!(open > 0.0)) return {0.0, 0.0};
        const double k = m.p.valve_flow_coefficient * open;
        const double dp = pl - m.p.tank_pressure_Pa, dp_t = m.p.valve_laminar_pressure_Pa;
        if constexpr (!Slope) return {k * svsdp::sqrt_reg(dp, dp_t), 0.0};
        double slope;
        const double root = svsdp::sqrt_reg(dp, dp_t, slope);
        return {k * root, k * slope};
    }
    // P1 + CVAP21 + ACVA - AV - RVA, into the chamber A side; the CVAP21
    // flow qc (with its slope dqc: the manifold moves with line A at the
    // start of a step, not within it)
    template <bool Slope = true>
    Flow net_a(double pl, double open, double qc, double dqc) const {
        const svsdp_plant_params_t &p = m.p;
        const double pT = p.tank_pressure_Pa;
        const Flow av = valve_flow<Slope>(open, pl);
        double d_acv = 0.0;
        const double q_acv = Slope ? svsdp::check_flow(p, pT - pl, d_acv) : svsdp::check_flow(p, pT - pl);
        const double q = p.p1_displacement_m3prad * s[SVSDP_PLANT_W] - p.p1_leakage_m3psPa * (pl - pT) + qc +
                         q_acv - av.q - svsdp::relief_flow(p, pl - pT);
        if constexpr (!Slope) return {q, 0.0};
        return {q, -p.p1_leakage_m3psPa + dqc - d_acv - av.dq - svsdp::relief_flow_slope(p, pl - pT)};
    }
    // -P3 + ACVB - BV - RVB, into the chamber B side
    template <bool Slope = true>
    Flow net_b(double pl, double open) const {
        const svsdp_plant_params_t &p = m.p;
        const double pT = p.tank_pressure_Pa;
        const Flow bv = valve_flow<Slope>(open, pl);
        double d_acv = 0.0;
        const double q_acv = Slope ? svsdp::check_flow(p, pT - pl, d_acv) : svsdp::check_flow(p, pT - pl);
        const double q = -(p.p3_displacement_m3prad * s[SVSDP_PLANT_W] + p.p3_leakage_m3psPa * (pl - pT)) +
                         q_acv - bv.q - svsdp::relief_flow(p, pl - pT);
        if constexpr (!Slope) return {q, 0.0};
        return {q, -p.p3_leakage_m3psPa - d_acv - bv.dq - svsdp::relief_flow_slope(p, pl - pT)};
    }
    HoldValve hold_a() const { return {m.p, s[SVSDP_PLANT_HA], s[SVSDP_PLANT_PA]}; }
    HoldValve hold_b() const { return {m.p, s[SVSDP_PLANT_HB], s[SVSDP_PLANT_PB]}; }
    // net inflow of each line node less its hold valve's flow
    Flow balance_a(const HoldValve &hv, double pl, double open, double qc, double dqc) const {
        const Flow in = net_a(pl, open, qc, dqc), out = hv.flow(pl);
        return {in.q - out.q, in.dq - out.dq};
    }
    Flow balance_b(const HoldValve &hv, double pl, double open) const {
        const Flow in = net_b(pl, open), out = hv.flow(pl);
        return {in.q - out.q, in.dq - out.dq};
    }
    // Line pressures where the flows balance the hold valve flows, CVAP21
    // held at q_cvap21; pla, plb in: the guesses, out: the roots. With
    // q_hold, also the hold valves' flows there (from the last samples).
    void solve(double q_cvap21, double p_floor, double &pla, double &plb, double *q_hold = nullptr) const {
        solve(q_cvap21, p_floor, pla, plb, open_a(), open_b(), hold_a(), hold_b(), q_hold);
    }
    // the same with the AV/BV openings and the hold valves given
    void solve(double q_cvap21, double p_floor, double &pla, double &plb, double oa, double ob,
               const HoldValve &ha, const HoldValve &hb, double *q_hold) const {
        Sampled sa, sb;
        solve_lines([&](double pl) {
            const Flow in = net_a(pl, oa, q_cvap21, 0.0);
            sa.x_at = pl;
            sa.at = ha.flow(pl);
            return Flow{in.q - sa.at.q, in.dq - sa.at.dq};
        }, [&](double pl) {
            const Flow in = net_b(pl, ob);
            sb.x_at = pl;
            sb.at = hb.flow(pl);
            return Flow{in.q - sb.at.q, in.dq - sb.at.dq};
        }, p_floor, pla, plb);
        if (q_hold) {
            q_hold[0] = sa.at_root(pla, [&] { return ha.flow(pla).q; });
            q_hold[1] = sb.at_root(plb, [&] { return hb.flow(plb).q; });
        }
    }
};

double vapour_floor(const svsdp_plant_params_t &p) {
    return p.min_absolute_pressure_Pa - p.atmospheric_pressure_Pa;
}

// Right-hand side for the RK4 part; the manifold pressure is held (its
// derivative is 0 here) and so is the CVAP21 flow q_cvap21 from the manifold
// solve. With load-hold valves the two line nodes (algebraic: no volume of
// their own) are solved at every evaluation, from the guesses in
// lines_pl[2] (pLA, pLB), which are replaced by the roots; with solved,
// lines_pl already holds the roots for s (the stored lines at the start and
// the end of a step: see step_core). The air's expansion in the bulk moduli
// comes from air[2] (A, B) when given (anchored at the step's start). When
// out is given, every flow and force is written to it.
void derivative(const svsdp_plant_model_t &m, const State &s, const Held &h, double q_cvap21,
                State &ds, svsdp_plant_outputs_t *out, double lines_pl[2], bool solved,
                const svsdp::AirExpansion *air = nullptr) {
    const svsdp_plant_params_t &p = m.p;
    const double x = s[SVSDP_PLANT_X], v = s[SVSDP_PLANT_V];
    const double pA = s[SVSDP_PLANT_PA], pB = s[SVSDP_PLANT_PB], pm2 = s[SVSDP_PLANT_PM2];
    const double w = s[SVSDP_PLANT_W], a = s[SVSDP_PLANT_A];
    const double pT = p.tank_pressure_Pa;
    const double Ap = m.area_a_m2, Ar = m.area_b_m2;
    const bool hold = p.load_hold_concept != SVSDP_PLANT_HOLD_NONE;

    const Lines lines{m, s};
    double pla = pA, plb = pB;
    const double open_a = lines.open_a(), open_b = lines.open_b();
    double q_into_a, q_into_b;
    if (!hold) {
        q_into_a = lines.net_a<false>(pA, open_a, q_cvap21, 0.0).q;
        q_into_b = lines.net_b<false>(pB, open_b).q;
    } else if (solved) {
        pla = lines_pl[0];
        plb = lines_pl[1];
        q_into_a = lines.hold_a().flow<false>(pla).q;
        q_into_b = lines.hold_b().flow<false>(plb).q;
    } else {
        double q_hold[2];
        lines.solve(q_cvap21, vapour_floor(p), lines_pl[0], lines_pl[1], open_a, open_b, lines.hold_a(),
                    lines.hold_b(), q_hold);
        pla = lines_pl[0];
        plb = lines_pl[1];
        q_into_a = q_hold[0];
        q_into_b = q_hold[1];
    }
    const double q_leak = p.cylinder_leakage_m3psPa * (pA - pB);

    const double VA = p.dead_volume_a_m3 + x * Ap;
    const double VB = p.dead_volume_b_m3 + (p.stroke_m - x) * Ar;
    const double beta_a = air ? svsdp::bulk_modulus(m, pA, air[0](pA)) : svsdp::bulk_modulus(m, pA);
    const double beta_b = air ? svsdp::bulk_modulus(m, pB, air[1](pB)) : svsdp::bulk_modulus(m, pB);

    const double f_fric = svsdp::friction(p, v);
    const double f_stop = svsdp::end_stop_force(p, x, v);
    const double f_contact = svsdp::contact_force(p, x, v);
    const double acc = (pA * Ap - pB * Ar - f_fric - h.f_ext + f_stop + f_contact) / p.moving_mass_kg;

    // Drive: second-order speed loop, acceleration bounded by its own limit
    // and by the torque left after the pump load (the pumps see the lines).
    const double J = p.drive_inertia_kgm2;
    const double t_pump = p.p1_displacement_m3prad * (pla - pT) + p.p2_displacement_m3prad * (pm2 - pT) -
                          p.p3_displacement_m3prad * (plb - pT);
    const double a_hi = std::min(p.drive_acceleration_limit_radps2, (p.drive_torque_limit_Nm - t_pump) / J);
    const double a_lo = std::min(a_hi, std::max(-p.drive_acceleration_limit_radps2,
                                                (-p.drive_torque_limit_Nm - t_pump) / J));
    const double w_dot = std::clamp(a, a_lo, a_hi);
    const double wd = p.drive_natural_frequency_radps;
    double a_dot = wd * wd * (h.w_cmd - w) - 2.0 * p.drive_damping * wd * a;
    if ((a >= a_hi && a_dot > 0.0) || (a <= a_lo && a_dot < 0.0)) a_dot = 0.0;

    const double wv = p.valve_natural_frequency_radps, zv = p.valve_damping;
    ds[SVSDP_PLANT_X] = v;
    ds[SVSDP_PLANT_V] = acc;
    ds[SVSDP_PLANT_PA] = beta_a / VA * (q_into_a - q_leak - Ap * v);
    ds[SVSDP_PLANT_PB] = beta_b / VB * (q_into_b + q_leak + Ar * v);
    ds[SVSDP_PLANT_PM2] = 0.0;
    ds[SVSDP_PLANT_YA] = s[SVSDP_PLANT_YA_DOT];
    ds[SVSDP_PLANT_YA_DOT] = wv * wv * (h.u_a - s[SVSDP_PLANT_YA]) - 2.0 * zv * wv * s[SVSDP_PLANT_YA_DOT];
    ds[SVSDP_PLANT_YB] = s[SVSDP_PLANT_YB_DOT];
    ds[SVSDP_PLANT_YB_DOT] = wv * wv * (h.u_b - s[SVSDP_PLANT_YB]) - 2.0 * zv * wv * s[SVSDP_PLANT_YB_DOT];
    ds[SVSDP_PLANT_W] = w_dot;
    ds[SVSDP_PLANT_A] = a_dot;
    ds[SVSDP_PLANT_PLA] = 0.0;
    ds[SVSDP_PLANT_PLB] = 0.0;
    // PVLH spools follow their commands; POCV pilots the other line
    if (p.load_hold_concept == SVSDP_PLANT_HOLD_PVLH) {
        ds[SVSDP_PLANT_HA] = (h.h_a - s[SVSDP_PLANT_HA]) / p.hold_valve_time_constant_s;
        ds[SVSDP_PLANT_HB] = (h.h_b - s[SVSDP_PLANT_HB]) / p.hold_valve_time_constant_s;
    } else if (p.load_hold_concept == SVSDP_PLANT_HOLD_POCV) {
        ds[SVSDP_PLANT_HA] = (plb - s[SVSDP_PLANT_HA]) / p.hold_pilot_time_constant_s;
        ds[SVSDP_PLANT_HB] = (pla - s[SVSDP_PLANT_HB]) / p.hold_pilot_time_constant_s;
    } else {
        ds[SVSDP_PLANT_HA] = ds[SVSDP_PLANT_HB] = 0.0;
    }

    if (!out) return;
    out->x_m = x;
    out->xdot_mps = v;
    out->xddot_mps2 = acc;
    out->pA_Pa = pA;
    out->pB_Pa = pB;
    out->pm2_Pa = pm2;
    out->wm_radps = w;
    out->wm_dot_radps2 = w_dot;
    out->q_p1_m3ps = p.p1_displacement_m3prad * w - p.p1_leakage_m3psPa * (pla - pT);
    out->q_p2_m3ps = p.p2_displacement_m3prad * w - p.p2_leakage_m3psPa * (pm2 - pT);
    out->q_p3_m3ps = p.p3_displacement_m3prad * w + p.p3_leakage_m3psPa * (plb - pT);
    out->q_cvap21_m3ps = q_cvap21;
    out->q_cvt2_m3ps = svsdp::check_flow(p, pT - pm2);
    out->q_acva_m3ps = svsdp::check_flow(p, pT - pla);
    out->q_acvb_m3ps = svsdp::check_flow(p, pT - plb);
    out->q_rva_m3ps = svsdp::relief_flow(p, pla - pT);
    out->q_rvb_m3ps = svsdp::relief_flow(p, plb - pT);
    out->q_av_m3ps = lines.valve_flow<false>(open_a, pla).q;
    out->q_bv_m3ps = lines.valve_flow<false>(open_b, plb).q;
    out->q_leak_ab_m3ps = q_leak;
    out->valve_a_opening = open_a;
    out->valve_b_opening = open_b;
    out->friction_force_N = f_fric;
    out->pump_torque_Nm = t_pump;
    out->motor_torque_Nm = J * w_dot + t_pump;
    const double current_A = out->motor_torque_Nm / p.drive_torque_constant_NmpA;
    out->copper_loss_W = 3.0 * p.drive_winding_resistance_ohm * current_A * current_A;
    out->pump_power_W = t_pump * w;
    out->electrical_power_W = out->motor_torque_Nm * w + out->copper_loss_W;
    out->load_force_N = h.f_ext;
    out->hydraulic_output_power_W = v * h.f_ext;
    out->p_line_a_Pa = pla;
    out->p_line_b_Pa = plb;
    out->q_hold_a_m3ps = q_into_a;
    out->q_hold_b_m3ps = q_into_b;
    out->hold_a_opening = hold ? lines.hold_a().opening(pla) : 1.0;
    out->hold_b_opening = hold ? lines.hold_b().opening(plb) : 1.0;
    const bool pocv = p.load_hold_concept == SVSDP_PLANT_HOLD_POCV;
    out->p_pilot_a_Pa = pocv ? s[SVSDP_PLANT_HA] : 0.0;
    out->p_pilot_b_Pa = pocv ? s[SVSDP_PLANT_HB] : 0.0;
    out->beta_a_Pa = beta_a;
    out->beta_b_Pa = beta_b;
    out->drive_limited = (a > a_hi || a < a_lo) ? 1 : 0;
    out->end_stop_contact = f_stop != 0.0 ? 1 : 0;
    out->contact_force_N = -f_contact;
}

// Backward Euler for the P2 manifold node with its port pressure (pA, or
// line A with hold valves) and w held (docs "Integration", step 1). The bulk
// modulus is taken at the start of the step, which makes the residual
// strictly increasing in p: a bracketed Newton iteration then always
// converges to the unique root. Made once per step (the bulk modulus with
// it); solve() may be called for several port pressures.
struct Manifold {
    const svsdp_plant_model_t &m;
    double pm2, w, p_floor, c;

    Manifold(const svsdp_plant_model_t &model, double pm2_0, double w0, double dt, double floor)
        : m(model), pm2(pm2_0), w(w0), p_floor(floor),
          c(svsdp::bulk_modulus(model, pm2_0) / model.p.manifold_volume_p2_m3 * dt) {}

    // The slope of the root q against the port pressure (implicit in the
    // residual), given the CVAP21 slope d_cvap21 at q - p_port.
    double port_slope(double q, double d_cvap21) const {
        if (!(q > p_floor)) return 0.0;
        const double port = c * d_cvap21;
        return port / (1.0 + c * (m.p.p2_leakage_m3psPa +
                                  svsdp::check_flow_slope(m.p, m.p.tank_pressure_Pa - q)) + port);
    }

    // The manifold pressure at the end of the step against the port
    // pressure pA; the Newton iteration starts at the backward-Euler
    // predictor, or at start when given (a nearby port's root: the line-A
    // solve).
    double root(double pA, double start = std::numeric_limits<double>::quiet_NaN()) const {
        const svsdp_plant_params_t &p = m.p;
        const double pT = p.tank_pressure_Pa;
        const double q_pump0 = p.p2_displacement_m3prad * w;
        auto q_net = [&](double q) {
            return q_pump0 - p.p2_leakage_m3psPa * (q - pT) + svsdp::check_flow(p, pT - q) -
                   svsdp::check_flow(p, q - pA);
        };
        const double euler = pm2 + c * q_net(pm2);
        double lo = std::min(pm2, euler), hi = std::max(pm2, euler);
        lo = std::max(lo, p_floor);
        if (hi <= lo) return lo;
        double q = std::clamp(std::isnan(start) ? euler : start, lo, hi);
        for (int i = 0; i < 40; ++i) {
            double d_cvt2, d_cvap21;   // the flows and their slopes from one root each
            const double q_cvt2 = svsdp::check_flow(p, pT - q, d_cvt2);
            const double q_cvap21 = svsdp::check_flow(p, q - pA, d_cvap21);
            const double g = q - pm2 - c * (q_pump0 - p.p2_leakage_m3psPa * (q - pT) + q_cvt2 - q_cvap21);
            if (g > 0.0) hi = q; else lo = q;
            const double dg = 1.0 + c * (p.p2_leakage_m3psPa + d_cvt2 + d_cvap21);
            double next = q - g / dg;
            // converged (before the bracket test: at the root the step can be
            // below the last digit, next == q on the bracket's end)
            if (std::fabs(next - q) < 1e-6 * (1.0 + std::fabs(q))) return next;
            if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
            q = next;
        }
        return q;
    }
};

void finish_outputs(const svsdp_plant_model_t &m, svsdp_plant_state_t &st, const State &s,
                    const Held &h, double q_cvap21, const svsdp::AirExpansion *air = nullptr) {
    State ds;
    double lines_pl[2] = {s[SVSDP_PLANT_PLA], s[SVSDP_PLANT_PLB]};
    derivative(m, s, h, q_cvap21, ds, &st.out, lines_pl, true, air);
    st.out.t_s = st.t_s;
    st.out.speed_ref_clamped = h.speed_clamped ? 1 : 0;
    st.out.valve_cmd_clamped = h.valve_clamped ? 1 : 0;
}

bool all_finite(const svsdp_plant_inputs_t &in) {
    return std::isfinite(in.wm_ref_radps) && std::isfinite(in.valve_a_cmd) &&
           std::isfinite(in.valve_b_cmd) && std::isfinite(in.load_force_N) &&
           std::isfinite(in.hold_valve_a_cmd) && std::isfinite(in.hold_valve_b_cmd);
}

}  // namespace

extern "C" double svsdp_plant_bulk_modulus(const svsdp_plant_model_t *model, double p_Pa) {
    return svsdp::bulk_modulus(*model, p_Pa);
}

extern "C" int svsdp_plant_reset(const svsdp_plant_model_t *model, svsdp_plant_state_t *state,
                                 double x_m, double pA_Pa, double pB_Pa) {
    if (!model || !state) return SVSDP_PLANT_E_NULL;
    const svsdp_plant_params_t &p = model->p;
    const double p_floor = vapour_floor(p);
    if (!(x_m >= 0.0 && x_m <= p.stroke_m) || !(pA_Pa >= p_floor && pA_Pa < 1e9) ||
        !(pB_Pa >= p_floor && pB_Pa < 1e9))
        return SVSDP_PLANT_E_INPUT;
    State s = State::Zero();
    s[SVSDP_PLANT_X] = x_m;
    s[SVSDP_PLANT_PA] = pA_Pa;
    s[SVSDP_PLANT_PB] = pB_Pa;
    s[SVSDP_PLANT_PM2] = p.tank_pressure_Pa;
    s[SVSDP_PLANT_PLA] = pA_Pa;  // without hold valves the lines are the chambers
    s[SVSDP_PLANT_PLB] = pB_Pa;
    // PVLH spools open; POCV pilots at the other chamber's pressure
    const bool pocv = p.load_hold_concept == SVSDP_PLANT_HOLD_POCV;
    s[SVSDP_PLANT_HA] = pocv ? pB_Pa : 1.0;
    s[SVSDP_PLANT_HB] = pocv ? pA_Pa : 1.0;
    const double q_cvap21 = svsdp::check_flow(p, s[SVSDP_PLANT_PM2] - pA_Pa);
    if (p.load_hold_concept != SVSDP_PLANT_HOLD_NONE) {
        // the lines' roots from their chambers' pressures: a step starts from solved lines
        Lines{*model, s}.solve(q_cvap21, p_floor, s[SVSDP_PLANT_PLA], s[SVSDP_PLANT_PLB]);
    }
    state->t_s = 0.0;
    state->steps = 0;
    state->cavitation_events = 0;
    Eigen::Map<State>(state->s) = s;
    const svsdp_plant_inputs_t rest = {0.0, 0.0, 0.0, 0.0, 1.0, 1.0};
    const Held h = hold_inputs(p, rest);
    finish_outputs(*model, *state, s, h, q_cvap21);
    return SVSDP_PLANT_OK;
}

namespace {

// One step, the outputs only when asked; see svsdp_plant_step.
int step_core(const svsdp_plant_model_t *model, svsdp_plant_state_t *state,
              const svsdp_plant_inputs_t *inputs, double dt_s, bool with_outputs) {
    if (!model || !state || !inputs) return SVSDP_PLANT_E_NULL;
    if (!all_finite(*inputs)) return SVSDP_PLANT_E_INPUT;
    if (!(dt_s > 0.0 && dt_s <= SVSDP_PLANT_MAX_STEP_S)) return SVSDP_PLANT_E_STEP;
    const svsdp_plant_params_t &p = model->p;
    const Held h = hold_inputs(p, *inputs);
    const double p_floor = p.min_absolute_pressure_Pa - p.atmospheric_pressure_Pa;

    State s = Eigen::Map<const State>(state->s);
    // the chambers' air expansion anchored at the step's start (independent
    // of the manifold and line solves below, so that the two overlap)
    const svsdp::AirSeries series(*model);
    const svsdp::AirExpansion air[2] = {{*model, series, s[SVSDP_PLANT_PA]}, {*model, series, s[SVSDP_PLANT_PB]}};
    // CVAP21 delivers into line A: the chamber itself without hold valves.
    // Line A has no volume, so with hold valves the manifold and line A are
    // solved together (line A's balance with the manifold's backward-Euler
    // solution inside it); solving the manifold against last step's line
    // pressure made a shut line A swing between relief and tank.
    const bool hold = p.load_hold_concept != SVSDP_PLANT_HOLD_NONE;
    const Manifold manifold(*model, s[SVSDP_PLANT_PM2], s[SVSDP_PLANT_W], dt_s, p_floor);
    double pm_last = std::numeric_limits<double>::quiet_NaN();
    if (hold) {
        // Newton on line A with the manifold's solution (and its slope)
        // inside: CVAP21's flow moves with the line on both of its ports
        const Lines lines{*model, s};
        const double open_a = lines.open_a();
        const HoldValve hold_a = lines.hold_a();
        Sampled pm;   // the manifold's root against line A
        const double pla = solve_line([&](double pl) {
            // each sample's manifold iteration starts from the last one's root
            pm_last = manifold.root(pl, pm_last);
            double d_cv;
            const double q_cv = svsdp::check_flow(p, pm_last - pl, d_cv);
            const double dpm = manifold.port_slope(pm_last, d_cv);
            pm.x_at = pl;
            pm.at = {pm_last, dpm};
            return lines.balance_a(hold_a, pl, open_a, q_cv, d_cv * (dpm - 1.0));
        }, s[SVSDP_PLANT_PLA], p_floor);
        s[SVSDP_PLANT_PLA] = pla;
        pm_last = pm.at_root(pla, [&] { return manifold.root(pla, pm_last); });
    }
    const double p_port_a = hold ? s[SVSDP_PLANT_PLA] : s[SVSDP_PLANT_PA];
    const double pm2 = hold ? pm_last : manifold.root(p_port_a);
    const double q_cvap21 = svsdp::check_flow(p, pm2 - p_port_a);
    s[SVSDP_PLANT_PM2] = pm2;

    // The first stage's lines are the stored ones: line A was just solved
    // with the manifold (the same balance with this q_cvap21), line B at the
    // end of the last step or by the reset (its balance sees neither the
    // manifold nor line A). The second and third stages' solves start from
    // the last stage's roots, the fourth's from the line through the first
    // and the third (at t and t + dt/2) extrapolated to t + dt.
    double lines_pl[2] = {s[SVSDP_PLANT_PLA], s[SVSDP_PLANT_PLB]};
    State k1, k2, k3, k4;
    derivative(*model, s, h, q_cvap21, k1, nullptr, lines_pl, true, air);
    derivative(*model, s + 0.5 * dt_s * k1, h, q_cvap21, k2, nullptr, lines_pl, false, air);
    derivative(*model, s + 0.5 * dt_s * k2, h, q_cvap21, k3, nullptr, lines_pl, false, air);
    if (hold)
        for (int i : {0, 1}) lines_pl[i] = 2.0 * lines_pl[i] - s[SVSDP_PLANT_PLA + i];
    derivative(*model, s + dt_s * k3, h, q_cvap21, k4, nullptr, lines_pl, false, air);
    s += dt_s / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);

    if (!s.allFinite()) return SVSDP_PLANT_E_DIVERGED;
    long cavitation = 0;
    for (int i : {SVSDP_PLANT_PA, SVSDP_PLANT_PB, SVSDP_PLANT_PM2}) {
        if (s[i] < p_floor) {
            s[i] = p_floor;
            ++cavitation;
        }
    }
    // the line pressures at the end of the step (from the last stage's):
    // the next manifold solve and the POCV pilots start from them
    if (hold) {
        Lines{*model, s}.solve(q_cvap21, p_floor, lines_pl[0], lines_pl[1]);
        s[SVSDP_PLANT_PLA] = lines_pl[0];
        s[SVSDP_PLANT_PLB] = lines_pl[1];
    } else {
        s[SVSDP_PLANT_PLA] = s[SVSDP_PLANT_PA];
        s[SVSDP_PLANT_PLB] = s[SVSDP_PLANT_PB];
    }
    Eigen::Map<State>(state->s) = s;
    state->t_s += dt_s;
    state->steps += 1;
    state->cavitation_events += cavitation;
    if (with_outputs) finish_outputs(*model, *state, s, h, q_cvap21, air);
    return SVSDP_PLANT_OK;
}

}  // namespace

extern "C" int svsdp_plant_step(const svsdp_plant_model_t *model, svsdp_plant_state_t *state,
                                const svsdp_plant_inputs_t *inputs, double dt_s) {
    return step_core(model, state, inputs, dt_s, true);
}

extern "C" int svsdp_plant_rollout(const svsdp_plant_model_t *model, svsdp_plant_state_t *state,
                                   const svsdp_plant_inputs_t *inputs, long n_steps, double dt_s,
                                   svsdp_plant_outputs_t *log, long log_every, long *done_steps) {
    if (!model || !state || !inputs) return SVSDP_PLANT_E_NULL;
    if (log && log_every < 1) return SVSDP_PLANT_E_INPUT;
    long k = 0, to_log = log_every, logged_rows = 0;
    int rc = SVSDP_PLANT_OK;
    for (; k < n_steps; ++k) {
        const bool logged = log && --to_log == 0;   // (k + 1) % log_every == 0
        rc = step_core(model, state, &inputs[k], dt_s, logged || k + 1 == n_steps);
        if (rc != SVSDP_PLANT_OK) break;
        if (logged) {
            log[logged_rows++] = state->out;
            to_log = log_every;
        }
    }
    if (done_steps) *done_steps = k;
    return rc;
}

extern "C" int svsdp_plant_advance(const svsdp_plant_model_t *model, svsdp_plant_state_t *state,
                                   const svsdp_plant_inputs_t *inputs, long n_steps, double dt_s) {
    if (!model || !state || !inputs) return SVSDP_PLANT_E_NULL;
    for (long k = 0; k < n_steps; ++k) {
        const int rc = step_core(model, state, inputs, dt_s, k + 1 == n_steps);
        if (rc != SVSDP_PLANT_OK) return rc;
    }
    return SVSDP_PLANT_OK;
}
