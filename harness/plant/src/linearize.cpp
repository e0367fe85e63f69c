// The paper's reduced linear model (docs/plant-model.md "Linearisation").
#include <Eigen/Core>
#include <cmath>

#include "components.hpp"
#include "svsdp_plant.h"

namespace {
enum { X, V, PA, PB, W, A, QA, QA_D, QB, QB_D };
using MatA = Eigen::Matrix<double, SVSDP_PLANT_LIN_NX, SVSDP_PLANT_LIN_NX, Eigen::RowMajor>;
using MatB = Eigen::Matrix<double, SVSDP_PLANT_LIN_NX, SVSDP_PLANT_LIN_NU, Eigen::RowMajor>;
using MatC = Eigen::Matrix<double, SVSDP_PLANT_LIN_NY, SVSDP_PLANT_LIN_NX, Eigen::RowMajor>;
using MatD = Eigen::Matrix<double, SVSDP_PLANT_LIN_NY, SVSDP_PLANT_LIN_NU, Eigen::RowMajor>;
}  // namespace

extern "C" int svsdp_plant_linearize(const svsdp_plant_model_t *model, double x_m, double p0_Pa,
                                     int direction, svsdp_plant_linear_t *lin) {
    if (!model || !lin) return SVSDP_PLANT_E_NULL;
    const svsdp_plant_params_t &p = model->p;
    const double p_floor = p.min_absolute_pressure_Pa - p.atmospheric_pressure_Pa;
    if (!(x_m >= 0.0 && x_m <= p.stroke_m) || !(p0_Pa > p_floor && p0_Pa < 1e9) ||
        (direction != 1 && direction != -1))
        return SVSDP_PLANT_E_INPUT;

    const double Ap = model->area_a_m2, Ar = model->area_b_m2, m = p.moving_mass_kg;
    const double beta = svsdp::bulk_modulus(*model, p0_Pa);
    const double VA = p.dead_volume_a_m3 + x_m * Ap;
    const double VB = p.dead_volume_b_m3 + (p.stroke_m - x_m) * Ar;
    // Paper eq. 5-6: P2 joins P1 for w >= 0.
    const bool p2_on = direction > 0;
    const double K12w = p.p1_displacement_m3prad + (p2_on ? p.p2_displacement_m3prad : 0.0);
    const double K12p = p.p1_leakage_m3psPa + (p2_on ? p.p2_leakage_m3psPa : 0.0);
    const double K3w = p.p3_displacement_m3prad, K3p = p.p3_leakage_m3psPa;
    const double KL = p.cylinder_leakage_m3psPa;
    const double ca = beta / VA, cb = beta / VB;
    const double wd = p.drive_natural_frequency_radps, zd = p.drive_damping;
    const double wv = p.valve_natural_frequency_radps, zv = p.valve_damping;

    MatA Am = MatA::Zero();
    MatB Bm = MatB::Zero();
    MatC Cm = MatC::Zero();
    Am(X, V) = 1.0;
    Am(V, V) = -p.viscous_friction_Nspm / m;
    Am(V, PA) = Ap / m;
    Am(V, PB) = -Ar / m;
    Am(PA, V) = -ca * Ap;
    Am(PA, PA) = -ca * (K12p + KL);
    Am(PA, PB) = ca * KL;
    Am(PA, W) = ca * K12w;
    Am(PA, QA) = -ca;
    Am(PB, V) = cb * Ar;
    Am(PB, PA) = cb * KL;
    Am(PB, PB) = -cb * (K3p + KL);
    Am(PB, W) = -cb * K3w;
    Am(PB, QB) = -cb;
    Am(W, A) = 1.0;
    Am(A, W) = -wd * wd;
    Am(A, A) = -2.0 * zd * wd;
    Am(QA, QA_D) = 1.0;
    Am(QA_D, QA) = -wv * wv;
    Am(QA_D, QA_D) = -2.0 * zv * wv;
    Am(QB, QB_D) = 1.0;
    Am(QB_D, QB) = -wv * wv;
    Am(QB_D, QB_D) = -2.0 * zv * wv;
    Bm(A, 0) = wd * wd;
    Bm(QA_D, 1) = wv * wv;
    Bm(QB_D, 2) = wv * wv;
    Cm(0, X) = 1.0;
    Cm(1, PA) = 1.0;
    Cm(2, PB) = 1.0;

    Eigen::Map<MatA>(&lin->A[0][0]) = Am;
    Eigen::Map<MatB>(&lin->B[0][0]) = Bm;
    Eigen::Map<MatC>(&lin->C[0][0]) = Cm;
    Eigen::Map<MatD>(&lin->D[0][0]) = MatD::Zero();
    lin->beta_Pa = beta;
    lin->volume_a_m3 = VA;
    lin->volume_b_m3 = VB;
    lin->natural_frequency_Hz =
        std::sqrt(beta / m * (Ap * Ap / VA + Ar * Ar / VB)) / (2.0 * 3.14159265358979323846);
    return SVSDP_PLANT_OK;
}
