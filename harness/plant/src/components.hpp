// Component laws of docs/plant-model.md ("Component laws"), header-only so
// the derivative evaluation inlines them.
#ifndef SVSDP_PLANT_COMPONENTS_HPP
#define SVSDP_PLANT_COMPONENTS_HPP

#include <cmath>

#include "svsdp_plant.h"

namespace svsdp {

// The entrained air's expansion (pabs/p_atm)^(1/kappa) at p_Pa (gauge),
// written as exp(log()/kappa): the same value, and the hottest call of the
// step (AirExpansion below saves most of them).
inline double air_expansion(const svsdp_plant_model_t &m, double p_Pa) {
    const double pabs = p_Pa + m.p.atmospheric_pressure_Pa;
    return std::exp(std::log(pabs / m.p.atmospheric_pressure_Pa) * m.inv_polytropic_index);
}

// Effective bulk modulus with entrained air at p_Pa (gauge), given the air's
// expansion there.
inline double bulk_modulus(const svsdp_plant_model_t &m, double p_Pa, double expansion) {
    const svsdp_plant_params_t &p = m.p;
    const double pabs = p_Pa + p.atmospheric_pressure_Pa;
    const double air = (m.oil_air_ratio * expansion + 1.0) * p.polytropic_index * pabs;
    return air * p.bulk_modulus_oil_Pa / (air + p.bulk_modulus_oil_Pa);
}

inline double bulk_modulus(const svsdp_plant_model_t &m, double p_Pa) {
    return bulk_modulus(m, p_Pa, air_expansion(m, p_Pa));
}

// The binomial coefficients (1/kappa choose n), n = 0..8, of AirExpansion.
struct AirSeries {
    double c[9];
    explicit AirSeries(const svsdp_plant_model_t &m) {
        const double k = m.inv_polytropic_index;
        static constexpr double inv_n[] = {1.0, 1.0, 1.0 / 2, 1.0 / 3, 1.0 / 4, 1.0 / 5, 1.0 / 6, 1.0 / 7, 1.0 / 8};
        c[0] = 1.0;
        for (int n = 1; n <= 8; ++n) c[n] = c[n - 1] * (k - (n - 1)) * inv_n[n];
    }
};

// air_expansion near a reference pressure p0 (a chamber's at the start of a
// step): e(p) = e(p0) (1 + u)^(1/kappa) with u = (p - p0)/(p0 + p_atm), the
// power by its binomial series to u^8 (Estrin's scheme) while |u| <= 1/64,
// where the first term left out is below 1e-18 relative for any kappa >= 1
// (1/kappa <= 1: the coefficients fall), far below the rounding of
// exp(log()); beyond, exp(log()) itself. At p0 the value is e(p0) exactly.
class AirExpansion {
public:
    AirExpansion(const svsdp_plant_model_t &m, const AirSeries &series, double p0_Pa)
        : m_(m), c_(series.c), p0_(p0_Pa), inv_pabs0_(1.0 / (p0_Pa + m.p.atmospheric_pressure_Pa)),
          e0_(air_expansion(m, p0_Pa)) {}
    double operator()(double p_Pa) const {
        const double u = (p_Pa - p0_) * inv_pabs0_;
        if (!(std::fabs(u) <= 1.0 / 64.0)) return air_expansion(m_, p_Pa);
        const double u2 = u * u, u4 = u2 * u2;
        const double q = (c_[1] + c_[2] * u) + (c_[3] + c_[4] * u) * u2 +
                         ((c_[5] + c_[6] * u) + (c_[7] + c_[8] * u) * u2) * u4;
        return e0_ + e0_ * (u * q);
    }

private:
    const svsdp_plant_model_t &m_;
    const double *c_;
    double p0_, inv_pabs0_, e0_;
};

// Orifice root, laminar below dp_t: dp / (dp^2 + dp_t^2)^(1/4).
inline double sqrt_reg(double dp, double dp_t) {
    return dp / std::sqrt(std::sqrt(dp * dp + dp_t * dp_t));
}

// sqrt_reg and its slope d/d(dp) = (dp^2/2 + dp_t^2) / (dp^2 + dp_t^2)^(5/4)
// from the same two roots, for the line-node Newton solves.
inline double sqrt_reg(double dp, double dp_t, double &slope) {
    const double r = dp * dp + dp_t * dp_t;
    const double root4 = std::sqrt(std::sqrt(r));
    slope = (0.5 * dp * dp + dp_t * dp_t) / (r * root4);
    return dp / root4;
}

// C1 opening ramp of a check valve over [crack, full].
inline double check_opening(const svsdp_plant_params_t &p, double dp) {
    const double z = (dp - p.check_cracking_pressure_Pa) /
                     (p.check_full_open_pressure_Pa - p.check_cracking_pressure_Pa);
    if (z <= 0.0) return 0.0;
    if (z >= 1.0) return 1.0;
    return z * z * (3.0 - 2.0 * z);
}

// check_opening and its slope d/d(dp) (for the line-node Newton solves).
inline double check_opening(const svsdp_plant_params_t &p, double dp, double &slope) {
    const double span = p.check_full_open_pressure_Pa - p.check_cracking_pressure_Pa;
    const double z = (dp - p.check_cracking_pressure_Pa) / span;
    slope = 0.0;
    if (z <= 0.0) return 0.0;
    if (z >= 1.0) return 1.0;
    slope = 6.0 * z * (1.0 - z) / span;
    return z * z * (3.0 - 2.0 * z);
}

// Check valve flow inlet -> outlet for dp = p_in - p_out; never negative.
inline double check_flow(const svsdp_plant_params_t &p, double dp) {
    if (dp <= p.check_cracking_pressure_Pa) return 0.0;
    const double s = check_opening(p, dp);
    return s > 0.0 ? p.check_flow_coefficient * s * std::sqrt(dp) : 0.0;
}

// d(check_flow)/d(dp), for the manifold Newton solve.
inline double check_flow_slope(const svsdp_plant_params_t &p, double dp) {
    const double span = p.check_full_open_pressure_Pa - p.check_cracking_pressure_Pa;
    const double z = (dp - p.check_cracking_pressure_Pa) / span;
    if (z <= 0.0) return 0.0;
    const double r = std::sqrt(dp);
    if (z >= 1.0) return p.check_flow_coefficient * 0.5 / r;
    const double s = z * z * (3.0 - 2.0 * z);
    const double ds = 6.0 * z * (1.0 - z) / span;
    return p.check_flow_coefficient * (ds * r + s * 0.5 / r);
}

// check_flow and check_flow_slope at once (the same values, one root).
inline double check_flow(const svsdp_plant_params_t &p, double dp, double &slope) {
    slope = 0.0;
    if (dp <= p.check_cracking_pressure_Pa) return 0.0;
    const double span = p.check_full_open_pressure_Pa - p.check_cracking_pressure_Pa;
    const double z = (dp - p.check_cracking_pressure_Pa) / span;
    const double r = std::sqrt(dp);
    if (z >= 1.0) {
        slope = p.check_flow_coefficient * 0.5 / r;
        return p.check_flow_coefficient * r;
    }
    const double s = z * z * (3.0 - 2.0 * z);
    const double ds = 6.0 * z * (1.0 - z) / span;
    slope = p.check_flow_coefficient * (ds * r + s * 0.5 / r);
    return p.check_flow_coefficient * s * r;
}

// Relief valve flow to tank for dp = p - pT.
inline double relief_flow(const svsdp_plant_params_t &p, double dp) {
    const double over = dp - p.relief_setting_Pa;
    return over > 0.0 ? p.relief_flow_gain_m3psPa * over : 0.0;
}

// d(relief_flow)/d(dp).
inline double relief_flow_slope(const svsdp_plant_params_t &p, double dp) {
    return dp - p.relief_setting_Pa > 0.0 ? p.relief_flow_gain_m3psPa : 0.0;
}

// Proportional valve opening from the (clamped) spool position.
inline double valve_opening(const svsdp_plant_params_t &p, double y) {
    const int last = SVSDP_PLANT_VALVE_TABLE_POINTS - 1;
    if (y <= 0.0) return p.valve_opening_at_command[0];
    if (y >= 1.0) return p.valve_opening_at_command[last];
    const double pos = y * last;
    const int i = static_cast<int>(pos);
    const double f = pos - i;
    return p.valve_opening_at_command[i] +
           f * (p.valve_opening_at_command[i + 1] - p.valve_opening_at_command[i]);
}

// Friction force (Coulomb + Stribeck with tanh sign, plus viscous). Past
// the arguments where tanh is 1 and exp is 0 in double precision the calls
// are skipped (same result, most of the time while moving).
inline double friction(const svsdp_plant_params_t &p, double v) {
    const double speed_ratio = std::fabs(v) / p.stribeck_velocity_mps;
    const double stribeck = speed_ratio < 40.0
        ? (p.stribeck_friction_N - p.coulomb_friction_N) * std::exp(-speed_ratio) : 0.0;
    const double arg = p.friction_tanh_gain_spm * v;
    const double sign = arg > 20.0 ? 1.0 : (arg < -20.0 ? -1.0 : std::tanh(arg));
    return (p.coulomb_friction_N + stribeck) * sign + p.viscous_friction_Nspm * v;
}

// One-sided spring-damper end stops at x = 0 and x = stroke.
inline double end_stop_force(const svsdp_plant_params_t &p, double x, double v) {
    if (x < 0.0) {
        const double f = -p.end_stop_stiffness_Npm * x - p.end_stop_damping_Nspm * v;
        return f > 0.0 ? f : 0.0;
    }
    const double pen = x - p.stroke_m;
    if (pen > 0.0) {
        const double f = p.end_stop_stiffness_Npm * pen + p.end_stop_damping_Nspm * v;
        return f > 0.0 ? -f : 0.0;
    }
    return 0.0;
}

// A workpiece met when extending past contact_position_m: a one-sided
// spring-damper that only pushes back (never pulls the piston).
inline double contact_force(const svsdp_plant_params_t &p, double x, double v) {
    const double pen = x - p.contact_position_m;
    if (p.contact_stiffness_Npm <= 0.0 || pen <= 0.0) {
        return 0.0;
    }
    const double f = p.contact_stiffness_Npm * pen + p.contact_damping_Nspm * v;
    return f > 0.0 ? -f : 0.0;
}

}  // namespace svsdp

#endif
