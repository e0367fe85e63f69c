"""Physics of the plant simulator: conservation, pump switching, match
conditions, return-side pressure, natural frequency, holding torque."""
import math

import numpy as np
import pytest

from svsdp.sim.plant import hydraulic_natural_frequency_Hz


def _run_constant(plant, wm_ref, valve_a, valve_b, seconds, load=0.0):
    outs = []
    for _ in range(int(round(seconds / plant.dt_s))):
        assert plant.step(wm_ref, valve_a, valve_b, load) == 0
        outs.append(plant.outputs)
    return outs


def test_volume_balance_per_chamber(fig3_every_step):
    """Integrated net flow into each chamber equals the change of stored
    volume: geometric (A dx) plus compression (V/beta dp), within 1 %."""
    log, plant = fig3_every_step
    t = np.concatenate([[0.0], log["t_s"]])
    first = {"x_m": 0.05, "pA_Pa": 1e5, "pB_Pa": 1e5}

    def series(name):
        return log[name]

    x = np.concatenate([[first["x_m"]], series("x_m")])
    Ap, Ar = plant.area_a_m2, plant.area_b_m2
    p = plant.params
    for chamber in ("A", "B"):
        if chamber == "A":
            q_net = log["q_p1_m3ps"] + log["q_cvap21_m3ps"] + log["q_acva_m3ps"] - log["q_av_m3ps"] \
                - log["q_rva_m3ps"] - log["q_leak_ab_m3ps"]
            pressure = np.concatenate([[first["pA_Pa"]], log["pA_Pa"]])
            volume = p["cylinder.dead_volume_a"] + x * Ap
            geometric = Ap * (x[-1] - x[0])
        else:
            q_net = -log["q_p3_m3ps"] + log["q_acvb_m3ps"] - log["q_bv_m3ps"] - log["q_rvb_m3ps"] \
                + log["q_leak_ab_m3ps"]
            pressure = np.concatenate([[first["pB_Pa"]], log["pB_Pa"]])
            volume = p["cylinder.dead_volume_b"] + (p["cylinder.stroke"] - x) * Ar
            geometric = -Ar * (x[-1] - x[0])
        beta = np.array([plant.bulk_modulus(v) for v in pressure])
        compliance = volume / beta
        compressed = np.sum(0.5 * (compliance[1:] + compliance[:-1]) * np.diff(pressure))
        # outputs after step k hold the flows at the end of that step: a
        # right-endpoint (backward) sum over the steps
        inflow = np.sum(q_net * np.diff(t))
        stored = geometric + compressed
        assert abs(inflow - stored) <= 0.01 * abs(stored), (chamber, inflow, stored)
        assert abs(compressed) > 1e-3 * abs(stored)  # the compression term is really there


def test_p2_delivers_to_a_for_positive_speed(plant):
    plant.reset(0.2, 10e5, 10e5)
    out = _run_constant(plant, 60.0, 0.0, 0.4, 1.0)[-1]
    assert out["q_p2_m3ps"] > 0.9 * plant.params["pumps.p2_displacement"] * 60.0
    assert out["q_cvap21_m3ps"] == pytest.approx(out["q_p2_m3ps"], rel=0.02)
    assert out["q_cvt2_m3ps"] == 0.0
    assert out["pm2_Pa"] > out["pA_Pa"] + plant.params["check_valves.cracking_pressure"]


def test_p2_idles_through_its_check_valve_for_negative_speed(plant):
    plant.reset(0.5, 10e5, 10e5)
    out = _run_constant(plant, -60.0, 0.4, 0.0, 1.0)[-1]
    assert out["q_cvap21_m3ps"] == 0.0          # disconnected from A
    assert out["q_p2_m3ps"] < 0.0               # P2 pumps m2 -> tank
    assert out["q_cvt2_m3ps"] == pytest.approx(-out["q_p2_m3ps"], rel=0.02)  # fed from tank
    assert out["pm2_Pa"] < plant.params["fluid.tank_pressure"]


def test_pump_switching_follows_pressures_not_speed_sign(plant):
    """At a small positive speed against a high pA, P2 cannot open CVAP21:
    the switching is a consequence of the pressures."""
    plant.reset(0.3, 150e5, 10e5)
    out = _run_constant(plant, 0.5, 0.0, 0.0, 0.05)[-1]
    assert out["wm_radps"] > 0.0
    assert out["q_cvap21_m3ps"] == 0.0


def test_match_conditions_hold_for_configured_pumps(plant_params, plant):
    alpha = plant.area_b_m2 / plant.area_a_m2
    k1, k2, k3 = (plant_params[f"pumps.p{i}_displacement"] for i in (1, 2, 3))
    assert (k1 + k2) * alpha > k3   # eq. 1, w >= 0
    assert k1 * alpha < k3          # eq. 2, w < 0


@pytest.mark.parametrize("wm_ref, x0", [(40.0, 0.1), (-40.0, 0.6)])
def test_unloaded_motion_builds_return_side_pressure(plant, wm_ref, x0):
    """Paper, conclusion: the match ratio builds return-side pressure in both
    directions. The return side bleeds through its valve (command 0.3), the
    pump side valve is closed."""
    plant.reset(x0, 1e5, 1e5)
    valve_a, valve_b = (0.0, 0.3) if wm_ref > 0 else (0.3, 0.0)
    outs = _run_constant(plant, wm_ref, valve_a, valve_b, 1.5)
    out = outs[-1]
    return_side = out["pB_Pa"] if wm_ref > 0 else out["pA_Pa"]
    assert math.copysign(1.0, out["xdot_mps"]) == math.copysign(1.0, wm_ref)
    assert return_side > 5e5, return_side


def test_lowest_natural_frequency_at_30_bar(plant):
    stroke = plant.params["cylinder.stroke"]
    xs = np.linspace(0.0, stroke, 141)
    freqs = [hydraulic_natural_frequency_Hz(plant.linearize(x, 30e5)["A"]) for x in xs]
    k = int(np.argmin(freqs))
    assert freqs[k] == pytest.approx(16.0, rel=0.10)
    assert xs[k] == pytest.approx(0.467, abs=0.03)   # docs/parameters.md: H = sqrt(alpha) there
    # the eigenvalue of the linear model agrees with the textbook formula
    formula = plant.linearize(xs[k], 30e5)["natural_frequency_Hz"]
    assert freqs[k] == pytest.approx(formula, rel=0.02)


def test_bulk_modulus_matches_parameter_checks(plant):
    for p_bar, expected_MPa in ((0, 20), (10, 462), (30, 678), (80, 735)):
        assert plant.bulk_modulus(p_bar * 1e5) / 1e6 == pytest.approx(expected_MPa, rel=0.02)


def test_holding_20kN_needs_about_28Nm(plant):
    """A proportional position loop holds the piston against 20 kN. Once it
    has settled (no motion, so friction carries nothing), the shaft torque is
    the paper's 28 Nm (docs/parameters.md: 27.4 Nm with pB at tank pressure) and
    the speed covers the pump leakage (docs/parameters.md: about +2.5 rad/s)."""
    plant.reset(0.35, 65e5, 1e5)
    substeps = int(round(1e-3 / plant.dt_s))
    torques, speeds, velocities = [], [], []
    for k in range(4000):
        wm_ref = 3000.0 * (0.35 - plant.outputs["x_m"])
        for _ in range(substeps):
            assert plant.step(wm_ref, 0.0, 0.0, 20e3) == 0
        if k >= 3000:
            torques.append(plant.outputs["motor_torque_Nm"])
            speeds.append(plant.outputs["wm_radps"])
            velocities.append(plant.outputs["xdot_mps"])
    assert np.max(np.abs(velocities)) < 1e-4
    assert np.mean(torques) == pytest.approx(28.0, rel=0.10)
    assert np.mean(speeds) == pytest.approx(2.5, rel=0.20)


def test_cavitation_gives_no_nan_and_no_negative_absolute_pressure(plant):
    """Full reverse speed against the end stop: P1 sucks chamber A empty."""
    plant.reset(0.001, 1e5, 1e5)
    outs = _run_constant(plant, -314.0, 0.0, 1.0, 1.0)
    p_atm = plant.params["fluid.atmospheric_pressure"]
    floor = plant.params["fluid.min_absolute_pressure"]
    pA_abs = np.array([o["pA_Pa"] for o in outs]) + p_atm
    assert np.all(np.isfinite(pA_abs))
    assert np.min(pA_abs) >= floor * (1 - 1e-12)
    assert np.min(pA_abs) < 0.5 * p_atm     # it really cavitates
    assert all(np.isfinite(v) for o in outs for v in o.values())
