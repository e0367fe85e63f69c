"""Power outputs and load-hold valves (POCV, PVLH) of the plant simulator.

Expected values come from configs/plant.yaml and the equations (paper eq.
28-32, docs/plant-model.md, the load-hold law of svsdp_plant.h), computed
here from the parameters and the logged pressures, never from the plant's
own numbers.
"""
import math

import numpy as np
import pytest

from conftest import PLANT_YAML
from svsdp.sim.plant import lib
from svsdp.sim.plant import INPUT_DTYPE, Plant, load_params
from svsdp.sim.open_loop import plant_inputs

LOAD_N = 20e3


def _plant(concept="none", **overrides):
    """A plant with load_hold.concept and further {dotted.key: value} set
    (keys with '__' for '.')."""
    values = {"load_hold.concept": concept}
    values.update({k.replace("__", "."): v for k, v in overrides.items()})
    return Plant(load_params(PLANT_YAML, values))


def _inputs(n, wm=0.0, va=0.0, vb=0.0, load=0.0, ha=1.0, hb=1.0):
    u = np.zeros(n, dtype=INPUT_DTYPE)
    u["wm_ref_radps"], u["valve_a_cmd"], u["valve_b_cmd"], u["load_force_N"] = wm, va, vb, load
    u["hold_valve_a_cmd"], u["hold_valve_b_cmd"] = ha, hb
    return u


def _steps(plant, seconds):
    return int(round(seconds / plant.dt_s))


def _geometry(plant):
    p = plant.params
    Ap = math.pi / 4 * p["cylinder.piston_diameter"] ** 2
    Ar = Ap - math.pi / 4 * p["cylinder.rod_diameter"] ** 2
    return Ap, Ar


def _load_pressure_a(plant, pB, force=LOAD_N):
    """pA that carries `force` with pB in B (at rest: no friction)."""
    Ap, Ar = _geometry(plant)
    return (force + pB * Ar) / Ap


def _volumes(plant, x):
    p = plant.params
    Ap, Ar = _geometry(plant)
    return p["cylinder.dead_volume_a"] + x * Ap, p["cylinder.dead_volume_b"] + (p["cylinder.stroke"] - x) * Ar


def _ramp(plant, dp):
    """Check valve opening s(z) of docs/plant-model.md over [crack, full open]."""
    p = plant.params
    z = (np.asarray(dp, dtype=float) - p["check_valves.cracking_pressure"]) / (
        p["check_valves.full_open_pressure"] - p["check_valves.cracking_pressure"])
    z = np.clip(z, 0.0, 1.0)
    return z * z * (3.0 - 2.0 * z)


def _sqrt_reg(plant, dp):
    dp_t = plant.params["valve.laminar_pressure"]
    return dp / (dp * dp + dp_t * dp_t) ** 0.25


def _pump_torque(plant, log):
    """Paper eq. 28-29 (efficiency 1), the pumps on the manifold-side lines."""
    p = plant.params
    pT = p["fluid.tank_pressure"]
    return (p["pumps.p1_displacement"] * (log["p_line_a_Pa"] - pT)
            + p["pumps.p2_displacement"] * (log["pm2_Pa"] - pT)
            - p["pumps.p3_displacement"] * (log["p_line_b_Pa"] - pT))


def _line_flows(log):
    """Manifold-side flows into each chamber's line (docs "Pressure
    dynamics" without the chamber terms): P1 + CVAP21 + ACVA - AV - RVA and
    -P3 + ACVB - BV - RVB."""
    return (log["q_p1_m3ps"] + log["q_cvap21_m3ps"] + log["q_acva_m3ps"] - log["q_av_m3ps"] - log["q_rva_m3ps"],
            -log["q_p3_m3ps"] + log["q_acvb_m3ps"] - log["q_bv_m3ps"] - log["q_rvb_m3ps"])


# -- 1. power model -------------------------------------------------------------

OPERATING_POINTS = [
    # concept, x0, pA0, pB0, wm_ref, valve A, valve B, load: extending with P2 on,
    # retracting (P2 idle), lifting 20 kN through open PVLH valves
    ("none", 0.35, 40e5, 20e5, 40.0, 0.0, 0.3, 5e3),
    ("none", 0.35, 20e5, 30e5, -40.0, 0.3, 0.0, -3e3),
    ("pvlh", 0.35, 85e5, 30e5, 30.0, 0.0, 0.4, LOAD_N),
]


@pytest.mark.parametrize("point", OPERATING_POINTS, ids=["extend", "retract", "pvlh-lift"])
def test_power_outputs_follow_eq_28_to_32(point):
    """At a held speed reference the pump torque is eq. 28-29 of the logged
    line and manifold pressures with the YAML displacements, the motor torque
    is J w' + T_p (w' from the logged speed, by central differences), the
    copper loss 3 R_w (T_m/k_t)^2, and the powers T_p w, T_m w + copper loss
    and xdot F. Checked over the start-up transient and in steady motion."""
    concept, x0, pA0, pB0, wm, va, vb, load = point
    plant = _plant(concept)
    p = plant.params
    plant.reset(x0, pA0, pB0)
    log = plant.rollout(_inputs(_steps(plant, 1.5), wm, va, vb, load))
    steady = log[-400:]
    assert np.allclose(steady["wm_radps"], wm, rtol=1e-3)       # really at the held speed
    assert np.all(np.abs(steady["xdot_mps"]) > 0.02)             # and moving

    t_p = _pump_torque(plant, log)
    np.testing.assert_allclose(log["pump_torque_Nm"], t_p, rtol=1e-9, atol=1e-9)
    if wm > 0:   # P2 delivers into A: its manifold term is really in the torque
        assert np.mean(steady["q_cvap21_m3ps"]) > 0.0
    J = p["drive.inertia"]
    w_dot = (log["wm_radps"][2:] - log["wm_radps"][:-2]) / (2 * plant.dt_s)
    inertial = log["motor_torque_Nm"][1:-1] - log["pump_torque_Nm"][1:-1]
    limited = log["drive_limited"]
    switch = np.zeros(len(log), bool)           # the acceleration limit engages or releases:
    switch[1:] |= limited[1:] != limited[:-1]   # w' has a kink the difference cannot follow
    switch[:-1] |= limited[1:] != limited[:-1]
    smooth = ~(switch[:-2] | switch[1:-1] | switch[2:])
    smooth[0] = False
    peak = np.max(np.abs(J * w_dot))
    assert peak > 10.0                           # the transient is in the check
    assert np.max(np.abs(inertial - J * w_dot)[smooth]) < 0.01 * peak
    np.testing.assert_allclose(steady["motor_torque_Nm"], steady["pump_torque_Nm"], atol=0.01 * peak)

    current = log["motor_torque_Nm"] / p["drive.torque_constant"]
    copper = 3.0 * p["drive.winding_resistance"] * current ** 2
    np.testing.assert_allclose(log["copper_loss_W"], copper, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(log["pump_power_W"], t_p * log["wm_radps"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(log["electrical_power_W"], log["motor_torque_Nm"] * log["wm_radps"] + copper,
                               rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(log["load_force_N"], load)
    np.testing.assert_allclose(log["hydraulic_output_power_W"], log["xdot_mps"] * load, rtol=1e-12, atol=1e-12)


def test_holding_20kN_with_pB_at_tank_takes_27Nm_of_pump_torque(plant):
    """docs/parameters.md: holding 20 kN with pB at tank pressure needs
    pA = (20 kN + pT Ar)/Ap = 64.9 bar and, with P2 delivering into A as well,
    T_p = (K1w + K2w)(pA - pT) = 27.4 Nm. A proportional position loop holds
    the piston with both valves shut; P3 then sucks B down to tank pressure
    and P2, pressurised to pA behind CVAP21, carries its share of the torque."""
    p = plant.params
    pT = p["fluid.tank_pressure"]
    Ap, Ar = _geometry(plant)
    pA_hold = (LOAD_N + pT * Ar) / Ap
    torque = (p["pumps.p1_displacement"] + p["pumps.p2_displacement"]) * (pA_hold - pT)
    assert 26.5 < torque < 28.5 and pA_hold == pytest.approx(64.9e5, rel=2e-3)   # the hand check itself

    plant.reset(0.35, pA_hold, pT)
    substeps = int(round(1e-3 / plant.dt_s))
    outs = []
    for k in range(4000):   # the loop settles slowly (friction): average over the last second
        wm_ref = 3000.0 * (0.35 - plant.outputs["x_m"])
        for _ in range(substeps):
            assert plant.step(wm_ref, 0.0, 0.0, LOAD_N) == 0
        if k >= 3000:
            outs.append(plant.outputs)
    mean = {name: np.mean([o[name] for o in outs]) for name in outs[0]}
    assert max(abs(o["xdot_mps"]) for o in outs) < 1e-4
    assert abs(mean["pB_Pa"] - pT) < 1e5                          # pB at tank pressure
    # P2 is loaded with pA as well: its speed just covers its own leakage, so
    # its manifold sits at pA (CVAP21 about to open), far from tank
    assert mean["wm_radps"] > 0.0
    assert abs(mean["pm2_Pa"] - mean["pA_Pa"]) < p["check_valves.full_open_pressure"]
    assert mean["pA_Pa"] == pytest.approx(pA_hold, rel=0.01)
    assert mean["pump_torque_Nm"] == pytest.approx(torque, rel=0.02)
    assert mean["motor_torque_Nm"] == pytest.approx(torque, rel=0.02)


# -- 2. without hold valves nothing changes --------------------------------------

CHANGED_HOLD_VALUES = {"load_hold.valve_time_constant": 0.2, "load_hold.pilot_ratio": 7.0,
                       "load_hold.valve_flow_coefficient": 3e-8, "load_hold.valve_seat_overlap": 0.3}


def test_concept_none_ignores_the_load_hold_section_and_commands(plant_params, fig3):
    """With load_hold.concept none the load_hold values and the hold valve
    commands must not matter: the fig. 3 open-loop sequence gives the same
    x, pA, pB (1e-12 relative) with other time constant, pilot ratio, flow
    coefficient and overlap, and with the hold valves commanded shut; the
    lines are the chambers and q_hold is the net manifold-side flow."""
    base = Plant(plant_params)
    inputs = plant_inputs(fig3, base.dt_s)
    base.reset(fig3.x0_m, fig3.pA0_Pa, fig3.pB0_Pa)
    ref = base.rollout(inputs)
    changed = Plant(load_params(PLANT_YAML, dict(CHANGED_HOLD_VALUES, **{"load_hold.concept": "none"})))
    assert changed.load_hold_concept == "none"
    shut = inputs.copy()
    shut["hold_valve_a_cmd"] = shut["hold_valve_b_cmd"] = 0.0
    logs = [ref]
    for u in (inputs, shut):
        changed.reset(fig3.x0_m, fig3.pA0_Pa, fig3.pB0_Pa)
        logs.append(changed.rollout(u))
        for name in ("x_m", "pA_Pa", "pB_Pa"):
            np.testing.assert_allclose(logs[-1][name], ref[name], rtol=1e-12, atol=0, err_msg=name)
    for log in logs:
        np.testing.assert_array_equal(log["p_line_a_Pa"], log["pA_Pa"])
        np.testing.assert_array_equal(log["p_line_b_Pa"], log["pB_Pa"])
        np.testing.assert_array_equal(log["hold_a_opening"], 1.0)
        np.testing.assert_array_equal(log["hold_b_opening"], 1.0)
        net_a, net_b = _line_flows(log)
        np.testing.assert_allclose(log["q_hold_a_m3ps"], net_a, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(log["q_hold_b_m3ps"], net_b, rtol=1e-9, atol=1e-15)
    assert np.ptp(ref["x_m"]) > 0.3 and np.ptp(ref["pB_Pa"]) > 10e5   # a real run


# -- 3. PVLH holds the load ------------------------------------------------------

def _sealed_run(plant, seconds=3.0, ha=0.0, hb=0.0):
    """20 kN at mid stroke, pB = 30 bar and pA from the force balance, motor
    at zero speed, AV/BV shut, hold valves commanded (ha, hb) from t = 0."""
    pB0 = 30e5
    plant.reset(0.35, _load_pressure_a(plant, pB0), pB0)
    return plant.rollout(_inputs(_steps(plant, seconds), load=LOAD_N, ha=ha, hb=hb))


@pytest.mark.parametrize("leakage", [0.0, 1e-13])
def test_pvlh_shut_valves_isolate_the_chambers(leakage):
    """Once the spools pass the seat overlap the hold flows are exactly 0,
    the lines fall to tank, the pump torque and electrical power vanish and
    each chamber's pressure changes only as the cylinder leakage and the
    piston's small settling motion say: V/beta dp = -/+ Q_L dt -/+ A dx
    (1 %). Without leakage the piston settles by the force imbalance left at
    closing over the oil springs' stiffness, then nothing moves; with leakage
    pA climbs at the quasi-static rate Q_L (Ap/Ar - 1)/(cA + cB (Ap/Ar)^2)."""
    plant = _plant("pvlh", cylinder__leakage=leakage)
    p = plant.params
    pT = p["fluid.tank_pressure"]
    Ap, Ar = _geometry(plant)
    log = _sealed_run(plant)
    shut = np.flatnonzero((log["hold_a_opening"] == 0.0) & (log["hold_b_opening"] == 0.0))
    k0 = shut[0]
    assert np.all(np.diff(shut) == 1) and shut[-1] == len(log) - 1   # shut for good
    sealed = log[k0:]
    assert np.all(sealed["q_hold_a_m3ps"] == 0.0) and np.all(sealed["q_hold_b_m3ps"] == 0.0)
    np.testing.assert_allclose(sealed["p_line_a_Pa"], pT, atol=1.0)
    np.testing.assert_allclose(sealed["p_line_b_Pa"], pT, atol=1.0)
    assert np.max(np.abs(sealed["pump_torque_Nm"])) < 1e-3
    assert np.max(np.abs(sealed["electrical_power_W"])) < 1e-3
    assert np.max(np.abs(sealed["wm_radps"])) < 1e-6

    t, x = sealed["t_s"], sealed["x_m"]
    VA, VB = _volumes(plant, x)
    q_leak = leakage * (sealed["pA_Pa"] - sealed["pB_Pa"])
    np.testing.assert_allclose(sealed["q_leak_ab_m3ps"], q_leak, rtol=1e-12, atol=1e-20)
    leaked = np.sum(0.5 * (q_leak[1:] + q_leak[:-1]) * np.diff(t))
    for pressure, volume, geometric, inflow in (
            ("pA_Pa", VA, Ap * (x[-1] - x[0]), -leaked), ("pB_Pa", VB, -Ar * (x[-1] - x[0]), leaked)):
        pr = sealed[pressure]
        compliance = volume / np.array([plant.bulk_modulus(v) for v in pr])
        compressed = np.sum(0.5 * (compliance[1:] + compliance[:-1]) * np.diff(pr))
        stored = compressed + geometric
        scale = max(abs(compressed), abs(geometric))
        assert abs(stored - inflow) <= 0.01 * scale, (pressure, stored, inflow)

    stiffness = (plant.bulk_modulus(sealed["pA_Pa"][0]) * Ap ** 2 / VA[0]
                 + plant.bulk_modulus(sealed["pB_Pa"][0]) * Ar ** 2 / VB[0])
    if leakage == 0.0:
        imbalance = sealed["pA_Pa"][0] * Ap - sealed["pB_Pa"][0] * Ar - LOAD_N   # friction takes it at closing
        settle = x[-1] - x[0]
        assert settle == pytest.approx(imbalance / stiffness, rel=0.1), (settle, imbalance / stiffness)
        assert abs(settle) < 0.3e-3
        last = sealed[-_steps(plant, 1.0):]           # settled: nothing else acts
        assert np.ptp(last["pA_Pa"]) < 0.02e5 and np.ptp(last["pB_Pa"]) < 0.02e5
        assert np.ptp(sealed["pA_Pa"]) < 3e5 and np.ptp(sealed["pB_Pa"]) < 3e5
    else:
        last = sealed[-_steps(plant, 1.0):]
        cA = VA[-1] / plant.bulk_modulus(last["pA_Pa"][-1])
        cB = VB[-1] / plant.bulk_modulus(last["pB_Pa"][-1])
        ratio = Ap / Ar
        rate = leakage * np.mean(last["pA_Pa"] - last["pB_Pa"]) * (ratio - 1) / (cA + cB * ratio ** 2)
        measured = (last["pA_Pa"][-1] - last["pA_Pa"][0]) / (last["t_s"][-1] - last["t_s"][0])
        assert measured == pytest.approx(rate, rel=0.1)


def test_open_pvlh_valves_do_not_hold_the_load():
    """The same 20 kN with the hold valves open (command 1) and the motor at
    zero speed sinks through the pump leakage (K1p (pA - pT) alone is about
    2.7 mm/s): it is the shut valves that hold it."""
    plant = _plant("pvlh")
    p = plant.params
    open_log = _sealed_run(plant, ha=1.0, hb=1.0)
    shut_log = _sealed_run(plant)
    np.testing.assert_array_equal(open_log["hold_a_opening"], 1.0)
    sink_open = open_log["x_m"][0] - open_log["x_m"][-1]
    sink_shut = shut_log["x_m"][0] - shut_log["x_m"][-1]
    Ap, _ = _geometry(plant)
    pT = p["fluid.tank_pressure"]
    # A loses at least its P1 leakage at the lowest pA of the run (its oil
    # decompresses by at most V_A/beta * drop, which the bound subtracts)
    pA = open_log["pA_Pa"]
    VA, _ = _volumes(plant, open_log["x_m"][0])
    lost = p["pumps.p1_leakage"] * (np.min(pA) - pT) * open_log["t_s"][-1]
    lost -= VA / plant.bulk_modulus(np.min(pA)) * (pA[0] - np.min(pA))
    assert sink_open > lost / Ap > 2e-3
    assert sink_open > 20 * abs(sink_shut)


# -- 4. PVLH spool timing -----------------------------------------------------------

def test_pvlh_spool_closes_and_opens_with_its_time_constant():
    """First-order spool h' = (u - h)/tau from h = 1: the seat shuts when h
    falls to the overlap, at tau ln(1/overlap) (+ two steps at most, not
    earlier), the opening is (h - overlap)/(1 - overlap) on the way, and
    valve B, still commanded open, stays open. Re-opened from shut, the
    opening passes 1 - e^-5/(1 - overlap) at 5 tau and not yet at 4 tau."""
    plant = _plant("pvlh")
    p = plant.params
    tau, overlap, dt = p["load_hold.valve_time_constant"], p["load_hold.valve_seat_overlap"], plant.dt_s
    plant.reset(0.35, 30e5, 30e5)
    n_close = _steps(plant, 10 * tau)
    log = plant.rollout(_inputs(n_close, ha=0.0, hb=1.0))
    t = log["t_s"]
    t_shut = t[np.argmax(log["hold_a_opening"] == 0.0)]
    assert tau * math.log(1 / overlap) <= t_shut <= tau * math.log(1 / overlap) + 2 * dt
    expected = np.clip((np.exp(-t / tau) - overlap) / (1 - overlap), 0.0, 1.0)
    np.testing.assert_allclose(log["hold_a_opening"], expected, atol=1e-6)
    np.testing.assert_array_equal(log["hold_b_opening"], 1.0)

    h0 = math.exp(-10.0)
    log = plant.rollout(_inputs(_steps(plant, 6 * tau), ha=1.0, hb=1.0))
    t = log["t_s"] - t[-1]
    expected = np.clip((1 - (1 - h0) * np.exp(-t / tau) - overlap) / (1 - overlap), 0.0, 1.0)
    np.testing.assert_allclose(log["hold_a_opening"], expected, atol=1e-6)
    target = 1 - math.exp(-5.0) / (1 - overlap)
    opening_at = lambda s: log["hold_a_opening"][_steps(plant, s) - 1]  # noqa: E731
    assert opening_at(5 * tau) >= target - 1e-6 and opening_at(5 * tau) > 0.99
    assert opening_at(4 * tau) < target - 5e-3


# -- 5. volume balance with hold valves ------------------------------------------------

def _volume_balance(plant, log, x0, pA0, pB0):
    """Integrated (q_hold -/+ leakage) per chamber against geometric plus
    compression volume, as test_plant_physics.test_volume_balance_per_chamber."""
    t = np.concatenate([[0.0], log["t_s"]])
    x = np.concatenate([[x0], log["x_m"]])
    Ap, Ar = _geometry(plant)
    VA, VB = _volumes(plant, x)
    for name, q_net, p0, volume, geometric in (
            ("A", log["q_hold_a_m3ps"] - log["q_leak_ab_m3ps"], pA0, VA, Ap * (x[-1] - x[0])),
            ("B", log["q_hold_b_m3ps"] + log["q_leak_ab_m3ps"], pB0, VB, -Ar * (x[-1] - x[0]))):
        pressure = np.concatenate([[p0], log[f"p{name}_Pa"]])
        compliance = volume / np.array([plant.bulk_modulus(v) for v in pressure])
        compressed = np.sum(0.5 * (compliance[1:] + compliance[:-1]) * np.diff(pressure))
        inflow = np.sum(q_net * np.diff(t))
        stored = geometric + compressed
        assert abs(inflow - stored) <= 0.01 * abs(stored), (name, inflow, stored)
        assert abs(compressed) > 1e-3 * abs(stored)


def _lift_hold_lower(concept, leakage=2e-13):
    """Lift 20 kN, stop, lower it, stop (PVLH: shut while stopped), with
    cylinder leakage; returns the plant, the log and the initial state."""
    plant = _plant(concept, cylinder__leakage=leakage)
    x0, pB0 = 0.3, 20e5
    pA0 = _load_pressure_a(plant, pB0)
    plant.reset(x0, pA0, pB0)
    n = _steps(plant, 0.5)
    shut = 0.0 if concept == "pvlh" else 1.0
    u = np.concatenate([_inputs(n, 40.0, 0.0, 0.3, LOAD_N), _inputs(n, 0.0, 0.0, 0.0, LOAD_N, shut, shut),
                        _inputs(2 * n, -30.0, 0.4, 0.0, LOAD_N), _inputs(n, 0.0, 0.0, 0.0, LOAD_N, shut, shut)])
    log = plant.rollout(u)
    assert np.ptp(log["x_m"]) > 0.01 and np.min(log["q_hold_a_m3ps"]) < 0 < np.max(log["q_hold_a_m3ps"])
    return plant, log, (x0, pA0, pB0)


@pytest.mark.parametrize("concept", ["pvlh", "pocv"])
def test_volume_balance_per_chamber_through_the_hold_valves(concept):
    """Lift, stop, lower, stop: what flowed through each hold valve minus the
    cylinder leakage is the chamber's change of stored volume (1 %)."""
    plant, log, start = _lift_hold_lower(concept)
    _volume_balance(plant, log, *start)


@pytest.mark.parametrize("concept", ["pvlh", "pocv"])
def test_line_nodes_store_nothing(concept):
    """The line nodes have no volume: at every sample the manifold-side flows
    of a line (P1 + CVAP21 + ACVA - AV - RVA for A, -P3 + ACVB - BV - RVB for
    B) equal its hold valve flow, to 1e-6 of the largest hold flow (the node
    solve's own tolerance is far below that), shut valves included."""
    plant, log, _ = _lift_hold_lower(concept)
    net_a, net_b = _line_flows(log)
    for name, net in (("a", net_a), ("b", net_b)):
        q = log[f"q_hold_{name}_m3ps"]
        tol = 1e-6 * np.max(np.abs(q))
        bad = np.flatnonzero(np.abs(q - net) > tol)
        assert bad.size == 0, (f"line {name}: {bad.size} samples off, first at t = {log['t_s'][bad[0]]:.5f} s: "
                               f"q_hold = {q[bad[0]]:.3e}, line flows = {net[bad[0]]:.3e} m^3/s, "
                               f"p_line = {log[f'p_line_{name}_Pa'][bad[0]]:.6g} Pa")


def test_pvlh_shutting_after_a_lift_raises_no_line_pressure():
    """Lift 20 kN, ramp the motor down to rest, then shut the PVLH valves:
    with the motor stopped nothing can raise a line above the highest
    pressure already in the system (chambers, P2 manifold), so the relief
    valves (250 bar) stay shut and the pump torque stays within
    (K1w + K2w + K3w) times that pressure; after the seat shuts the line
    pressures, the pump torque and the electrical power stay small."""
    plant = _plant("pvlh")
    p = plant.params
    pT = p["fluid.tank_pressure"]
    pB0 = 30e5
    plant.reset(0.3, _load_pressure_a(plant, pB0), pB0)
    t = (np.arange(_steps(plant, 1.0)) + 0.5) * plant.dt_s
    u = _inputs(len(t), 0.0, 0.0, 0.3, LOAD_N)
    u["wm_ref_radps"] = np.interp(t, [0.0, 0.1, 0.3, 0.4], [0.0, 30.0, 30.0, 0.0])
    u["hold_valve_a_cmd"] = u["hold_valve_b_cmd"] = np.where(t < 0.45, 1.0, 0.0)
    log = plant.rollout(u)
    stopped = log[t > 0.45]
    assert np.max(np.abs(stopped["wm_radps"])) < 1e-3 and np.any(stopped["hold_a_opening"] == 0.0)
    highest = max(np.max(log["pA_Pa"]), np.max(log["pB_Pa"]), np.max(log["pm2_Pa"]))
    assert highest < p["relief_valves.setting"] + pT
    assert np.max(stopped["p_line_a_Pa"]) <= highest and np.max(stopped["p_line_b_Pa"]) <= highest, (
        np.max(stopped["p_line_a_Pa"]), highest)
    assert np.all(stopped["q_rva_m3ps"] == 0.0) and np.all(stopped["q_rvb_m3ps"] == 0.0)
    k_sum = p["pumps.p1_displacement"] + p["pumps.p2_displacement"] + p["pumps.p3_displacement"]
    assert np.max(np.abs(stopped["pump_torque_Nm"])) <= k_sum * (highest - pT)
    shut = stopped[stopped["t_s"] > 0.45 + 5 * p["load_hold.valve_time_constant"]]
    assert np.max(shut["p_line_a_Pa"]) <= np.max(shut["pm2_Pa"]) + 1.0   # only P2's manifold can feed it
    assert np.max(np.abs(shut["electrical_power_W"])) < 100.0


# -- 6. POCV ----------------------------------------------------------------------------

def _trapped(plant, seconds=2.0):
    """20 kN at mid stroke, pB = 10 bar, pA from the force balance, motor
    at rest, AV/BV shut."""
    pB0 = 10e5
    plant.reset(0.35, _load_pressure_a(plant, pB0), pB0)
    return plant.rollout(_inputs(_steps(plant, seconds), load=LOAD_N))


def _pilot(plant, log, chamber):
    """Pilot pressure margin of the check valve into `chamber`: ratio
    (p_pilot - pT) - (p chamber - pT) - cracking, with the pilot pressure the
    valve sees (the other line behind the pilot piston's lag, logged as
    p_pilot_*), at the sample itself and one sample earlier."""
    p = plant.params
    pT, ratio, crack = p["fluid.tank_pressure"], p["load_hold.pilot_ratio"], p["check_valves.cracking_pressure"]
    pilot = log["p_pilot_a_Pa"] if chamber == "a" else log["p_pilot_b_Pa"]
    p_ch = log["pA_Pa"] if chamber == "a" else log["pB_Pa"]
    now = ratio * (pilot - pT) - (p_ch - pT) - crack
    before = ratio * (np.concatenate([[pilot[0]], pilot[:-1]]) - pT) - (p_ch - pT) - crack
    return now, before


def test_pocv_pilot_is_the_other_line_behind_a_first_order_lag():
    """The pilot pressure on each POCV follows the other line's pressure
    with the pilot piston's time constant (d p_pilot/dt = (p_line - p_pilot)
    / tau), checked sample by sample with the exact first-order response to
    the logged line pressure held over each step (trapezoidal in the input)."""
    plant = _plant("pocv")
    tau = plant.params["load_hold.pilot_time_constant"]
    _trapped(plant, 0.2)
    log = plant.rollout(_inputs(_steps(plant, 0.5), -30.0, 0.3, 0.0, LOAD_N))
    dt = plant.dt_s
    a = np.exp(-dt / tau)
    for pilot, line in (("p_pilot_a_Pa", "p_line_b_Pa"), ("p_pilot_b_Pa", "p_line_a_Pa")):
        line_mid = 0.5 * (log[line][1:] + log[line][:-1])
        predicted = a * log[pilot][:-1] + (1 - a) * line_mid
        scale = np.ptp(log[line]) + 1.0
        assert np.max(np.abs(predicted - log[pilot][1:])) / scale < 0.05


def test_pocv_traps_the_chambers_at_rest():
    """Motor at rest: the lines fall to tank, neither free flow nor pilot
    opens a check valve, and the 20 kN load does not sink (< 1 um in 2 s);
    without load-hold valves it sinks through the pump leakage."""
    plant = _plant("pocv")
    pT = plant.params["fluid.tank_pressure"]
    log = _trapped(plant)
    assert log["x_m"][0] - log["x_m"][-1] < 1e-6
    # the reset puts each pilot at the other chamber's pressure: B stays
    # piloted until line A's pressure has left its pilot (10 time constants)
    k = int(np.ceil(10 * plant.params["load_hold.pilot_time_constant"] / plant.dt_s))
    np.testing.assert_allclose(log["p_line_a_Pa"][k:], pT, atol=1.0)
    np.testing.assert_allclose(log["p_line_b_Pa"][k:], pT, atol=1.0)
    assert np.all(log["hold_a_opening"][k:] == 0.0) and np.all(log["q_hold_a_m3ps"][k:] == 0.0)
    assert np.all(log["hold_b_opening"][k:] == 0.0) and np.all(log["q_hold_b_m3ps"][k:] == 0.0)
    bare = _trapped(_plant("none"))
    assert bare["x_m"][0] - bare["x_m"][-1] > 1e-3


def test_pocv_free_flow_into_a_chamber_above_cracking():
    """Lifting from the trapped state: line A rises; the check valve into A
    passes flow exactly when pLA - pA exceeds the cracking pressure, with
    K_h s(z) sqrt_reg(pLA - pA) (its pilot, line B near tank, stays off);
    chamber B empties through its valve, piloted by line A."""
    plant = _plant("pocv")
    p = plant.params
    crack = p["check_valves.cracking_pressure"]
    _trapped(plant, 0.2)
    x_start = plant.outputs["x_m"]
    log = plant.rollout(_inputs(_steps(plant, 1.0), 20.0, 0.0, 0.3, LOAD_N))
    assert log["x_m"][-1] - x_start > 5e-3            # the load is lifted
    now, before = _pilot(plant, log, "a")
    assert np.all((now < 0) & (before < 0))           # A never piloted here
    dp = log["p_line_a_Pa"] - log["pA_Pa"]
    expected = p["load_hold.valve_flow_coefficient"] * _ramp(plant, dp) * _sqrt_reg(plant, dp)
    np.testing.assert_allclose(log["q_hold_a_m3ps"], expected, rtol=1e-9, atol=1e-15)
    assert np.all((log["q_hold_a_m3ps"] > 0) == (dp > crack))
    assert np.mean(dp > crack) > 0.5
    now_b, before_b = _pilot(plant, log, "b")
    out_of_b = log["q_hold_b_m3ps"] < 0
    assert np.any(out_of_b) and np.all((now_b > 0) | (before_b > 0) | ~out_of_b)


def test_pocv_lowering_needs_the_pilot_from_line_b():
    """Motor negative under 20 kN (P3 delivers into line B, AV bleeds line
    A): oil leaves chamber A only while ratio (pLB - pT) exceeds (pA - pT)
    plus the cracking pressure (sample by sample, the pilot allowed one step
    of lag), and whenever that holds on both samples the valve does open."""
    plant = _plant("pocv")
    _trapped(plant, 0.2)
    x_start = plant.outputs["x_m"]
    log = plant.rollout(_inputs(_steps(plant, 1.0), -30.0, 0.3, 0.0, LOAD_N))
    assert x_start - log["x_m"][-1] > 5e-3            # the load is lowered
    now, before = _pilot(plant, log, "a")
    out_of_a = log["q_hold_a_m3ps"] < 0
    assert np.any(out_of_a) and np.any(~out_of_a)
    bad = out_of_a & (now <= 0) & (before <= 0)
    assert not np.any(bad), log["t_s"][bad][:5]
    piloted = (now > 0) & (before > 0) & (log["p_line_a_Pa"] < log["pA_Pa"])
    assert np.any(piloted)
    shut = np.flatnonzero(piloted & ~out_of_a)
    assert shut.size == 0, (f"{shut.size} samples piloted open on this and the previous sample but no "
                            f"flow out of A, first at t = {log['t_s'][shut[0]]:.5f} s: pilot margin "
                            f"{now[shut[0]]:.4g} Pa (previous {before[shut[0]]:.4g} Pa), opening "
                            f"{log['hold_a_opening'][shut[0]]:.3g}")
    # before the pilot first lifts the seat, A is trapped while B fills
    first = np.argmax(out_of_a)
    assert first > 0 and np.all(log["q_hold_a_m3ps"][:first] == 0.0)


def test_pocv_reported_line_pressures_are_the_stored_line_states():
    """While lowering through the POCV, the line pressures in the outputs
    of a step are the line states the plant stored for the next step (the
    manifold solve and the pilots start from those): an output must not
    show a line at a pressure the state does not have."""
    plant = _plant("pocv")
    _trapped(plant, 0.2)
    worst = (0.0, None)
    for _ in range(_steps(plant, 1.0)):
        assert plant.step(-30.0, 0.3, 0.0, LOAD_N) == 0
        out, s = plant.outputs, plant.state_vector
        for name, i in (("a", lib.SVSDP_PLANT_PLA), ("b", lib.SVSDP_PLANT_PLB)):
            diff = abs(out[f"p_line_{name}_Pa"] - s[i])
            if diff > worst[0]:
                worst = (diff, (name, out["t_s"], out[f"p_line_{name}_Pa"], s[i]))
    assert worst[0] <= 1.0, worst


# -- 7. input errors ----------------------------------------------------------------------

@pytest.mark.parametrize("concept", ["pvlh", "none"])
@pytest.mark.parametrize("field", ["hold_valve_a_cmd", "hold_valve_b_cmd"])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_hold_command_is_an_input_error(concept, field, bad):
    """A NaN/inf hold valve command is rejected with SVSDP_PLANT_E_INPUT and
    leaves state, time, step count and outputs as they were."""
    plant = _plant(concept)
    plant.reset(0.3, 40e5, 20e5)
    for _ in range(40):
        assert plant.step(30.0, 0.0, 0.3, 5e3, hold_valve_a_cmd=0.5) == 0
    before = plant.state_vector.copy(), plant.state.t_s, plant.state.steps, plant.outputs
    kwargs = {"hold_valve_a_cmd": 0.5, "hold_valve_b_cmd": 1.0, field: bad}
    assert plant.step(30.0, 0.0, 0.3, 5e3, **kwargs) == lib.SVSDP_PLANT_E_INPUT
    np.testing.assert_array_equal(plant.state_vector, before[0])
    assert (plant.state.t_s, plant.state.steps) == before[1:3]
    assert plant.outputs == before[3]


@pytest.mark.parametrize("cmd, clamped", [(1.5, 1.0), (-0.2, 0.0)])
def test_out_of_range_hold_command_is_clamped_and_flagged(cmd, clamped):
    """A hold valve command outside [0, 1] acts as the nearest bound and
    raises valve_cmd_clamped; an in-range command clears it."""
    runs = []
    for value in (cmd, clamped):
        plant = _plant("pvlh")
        plant.reset(0.3, 40e5, 20e5)
        for _ in range(200):
            assert plant.step(0.0, 0.0, 0.0, 5e3, hold_valve_a_cmd=0.5, hold_valve_b_cmd=value) == 0
        runs.append((plant.state_vector.copy(), plant.outputs))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1]["valve_cmd_clamped"] == 1 and runs[1][1]["valve_cmd_clamped"] == 0
    assert runs[0][1]["speed_ref_clamped"] == 0


def test_unknown_concept_in_params_is_rejected_by_plant(plant_params):
    """Plant() checks load_hold.concept itself (params built in code, not
    through load_params) and names the key."""
    with pytest.raises(ValueError, match=r"load_hold\.concept.*'open'"):
        Plant(dict(plant_params, **{"load_hold.concept": "open"}))


# -- 8. step halving ------------------------------------------------------------------------

def _ramped_lift_and_shut(plant, dt, t_close=1.95):
    """fig. 3 style: motor ramps 0 -> 40 rad/s in 0.5 s, runs, ramps down
    from 1.5 s to rest at 2.0 s; the PVLH valves are commanded shut at
    t_close (the seat shuts about 90 ms later) and the load held to 2.5 s.
    Inputs sampled at the middle of each step, as plant_inputs does."""
    t = (np.arange(int(round(2.5 / dt))) + 0.5) * dt
    u = _inputs(len(t), 0.0, 0.0, 0.3, LOAD_N)
    u["wm_ref_radps"] = np.interp(t, [0.0, 0.5, 1.5, 2.0, 2.5], [0.0, 40.0, 40.0, 0.0, 0.0])
    u["hold_valve_a_cmd"] = u["hold_valve_b_cmd"] = np.where(t < t_close, 1.0, 0.0)
    pB0 = 30e5
    plant.reset(0.1, _load_pressure_a(plant, pB0), pB0)
    every = int(round(plant.dt_s / dt))
    return plant.rollout(u, log_every=every, dt_s=dt)


def test_halving_the_step_with_pvlh_closing_changes_results_by_less_than_0p1_percent():
    """Lift 20 kN through open PVLH valves and shut them while the load is
    still decelerating: at 250 us and 125 us the logged x, pA, pB agree to
    0.1 % of their range (the criterion of test_plant_numerics)."""
    plant = _plant("pvlh")
    full = _ramped_lift_and_shut(plant, plant.dt_s)
    half = _ramped_lift_and_shut(plant, plant.dt_s / 2)
    np.testing.assert_allclose(half["t_s"], full["t_s"], atol=1e-9)
    assert full["hold_a_opening"][-1] == 0.0 and np.ptp(full["x_m"]) > 0.05
    for name in ("x_m", "pA_Pa", "pB_Pa"):
        change = np.max(np.abs(full[name] - half[name])) / np.ptp(half[name])
        assert change < 1e-3, (name, change)


def test_halving_the_step_while_lowering_through_pocv_changes_results_by_less_than_0p1_percent():
    """Lowering 20 kN through the piloted POCV (motor at -30 rad/s, AV
    bleeding line A, pB only 10 bar): the result must not depend on the
    step. The pilot margin is small here and the valve into A chatters (a
    POCV under an overrunning load: a known behaviour, here 12 Hz, 25
    switchings in the second at every step size); the position agrees
    within 0.1 % of its travel, the pressures, which jump at each
    switching, within 0.5 % of their range, and the number of switchings
    must not change with the step (when the pilots were solved one step
    late, they chattered at the step rate: 67 switchings at 250 us, 140 at
    125 us)."""
    plant = _plant("pocv")
    logs = []
    for dt in (plant.dt_s, plant.dt_s / 2):
        pB0 = 10e5
        plant.reset(0.35, _load_pressure_a(plant, pB0), pB0)
        n, m = int(round(0.2 / dt)), int(round(1.0 / dt))
        u = np.concatenate([_inputs(n, load=LOAD_N), _inputs(m, -30.0, 0.3, 0.0, LOAD_N)])
        logs.append(plant.rollout(u, log_every=int(round(plant.dt_s / dt)), dt_s=dt))
    full, half = logs
    assert full["x_m"][0] - full["x_m"][-1] > 0.01
    for name, limit in (("x_m", 1e-3), ("pA_Pa", 5e-3), ("pB_Pa", 5e-3)):
        change = np.max(np.abs(full[name] - half[name])) / np.ptp(half[name])
        assert change < limit, (name, change)
    flips = [int(np.sum(np.abs(np.diff((log["hold_a_opening"] > 0.5).astype(int))))) for log in logs]
    assert abs(flips[0] - flips[1]) <= 2, flips
