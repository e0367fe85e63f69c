"""Acceptance of the energy and load-hold work (paper sections 8 and 9,
figs. 10, 11 and 14) on fig10-power (20 kN, lift, hold, lower) and
fig14-load-hold (the same with PVLH).

Independent references: the electrical input is recomputed here from the
logged motor torque and speed with the winding resistance and torque
constant of configs/plant.yaml (eq. 30-32), the VCD's input from its
supply pressure and flow; the criteria are the issue's and the paper's."""
from __future__ import annotations

import numpy as np
import pytest

from svsdp.energy import metrics as energy
from svsdp.control.controller import HOLD_PHASES, STATES
from svsdp.testing.criteria import assert_load_held, assert_tracking_error

HELD = HOLD_PHASES.index("HELD")
ENABLED = [STATES.index(s) for s in ("READY", "TRACKING", "HOLD")]


@pytest.fixture(scope="module")
def runs(svsdp_run):
    """fig10-power with each load-hold concept, fig14-load-hold, and the VCD."""
    from svsdp.sim.run import run_scenario
    out = {c: svsdp_run("fig10-power", set=[f"plant.load_hold.concept={c}"]) for c in ("none", "pocv", "pvlh")}
    out["fig14"] = svsdp_run("fig14-load-hold")
    out["vcd"] = run_scenario("fig10-power", drive="vcd")
    return out


def window_mask(run):
    t = run.result["log"]["t_s"]
    w = run.summary["hold_window_s"]
    return (t >= w[0]) & (t < w[1])


def electrical_power_W(run, params):
    """eq. 30-32: shaft power plus copper loss, from torque and speed."""
    log = run.result["log"]
    current = log["motor_torque_Nm"] / params["drive.torque_constant"]
    return log["motor_torque_Nm"] * log["wm_radps"] + 3.0 * params["drive.winding_resistance"] * current ** 2


def test_the_hold_is_at_least_three_seconds_from_the_end_of_the_lift(runs):
    for name in ("none", "pocv", "pvlh", "fig14", "vcd"):
        s = runs[name].summary
        start, end = s["hold_window_s"]
        assert end - start >= 3.0 and 5.0 < start < 6.5 and end == pytest.approx(9.0, abs=2e-3), name
        assert s["sequence_done"] and s["final_state"] == "READY", name


def test_without_load_hold_holding_20kN_draws_400_to_800_W_mostly_copper_loss(runs, svsdp_plant_params):
    """Paper fig. 10b/11: about 600 W at standstill, mostly motor copper loss."""
    run = runs["none"]
    inside = window_mask(run)
    p_el = electrical_power_W(run, svsdp_plant_params)
    hold_W = float(np.mean(np.maximum(p_el[inside], 0.0)))
    assert run.summary["hold_power_W"] == pytest.approx(hold_W, rel=1e-6)
    assert 400.0 <= hold_W <= 800.0, f"hold power {hold_W:.0f} W"
    copper, pump = run.summary["hold_copper_loss_W"], run.summary["hold_pump_power_W"]
    assert copper > pump and copper > 0.5 * hold_W, (copper, pump, hold_W)
    # the motor carries the load torque the whole hold (no valve does)
    log = run.result["log"]
    assert np.mean(log["pump_torque_Nm"][inside]) > 10.0


def test_svsdp_uses_clearly_less_energy_than_the_vcd_tracking_comparably(runs):
    """Paper fig. 10b. Both drives do the same work on the load; the SvSDP
    has no throttling and draws much less."""
    svsdp, vcd = runs["none"], runs["vcd"]
    r = vcd.result
    dt = float(r["t_s"][1] - r["t_s"][0])
    from svsdp.sim import vcd as vcd_mod
    ps_Pa = vcd_mod.load_values()["supply.pressure"]
    supply_J = float(np.sum(np.maximum(ps_Pa * r["q_supply_m3ps"], 0.0)) * dt)
    assert vcd.summary["energy_in_J"] == pytest.approx(supply_J, rel=0.01)
    assert svsdp.summary["energy_out_J"] == pytest.approx(vcd.summary["energy_out_J"], rel=0.02)
    assert svsdp.summary["energy_in_J"] < 0.7 * vcd.summary["energy_in_J"], \
        (svsdp.summary["energy_in_J"], vcd.summary["energy_in_J"])
    assert svsdp.summary["efficiency"] > vcd.summary["efficiency"] + 0.15
    for run in (svsdp, vcd):
        assert run.summary["max_abs_tracking_error_m"] <= 1.0e-3   # comparable: both within 1 mm
    print(f"\nfig10-power energy in: SvSDP {svsdp.summary['energy_in_J'] / 1e3:.2f} kJ, "
          f"VCD {vcd.summary['energy_in_J'] / 1e3:.2f} kJ; out {svsdp.summary['energy_out_J'] / 1e3:.2f} / "
          f"{vcd.summary['energy_out_J'] / 1e3:.2f} kJ; max error {svsdp.summary['max_abs_tracking_error_m'] * 1e3:.3f}"
          f" / {vcd.summary['max_abs_tracking_error_m'] * 1e3:.3f} mm")


@pytest.mark.parametrize("name", ["pvlh", "fig14"])
def test_pvlh_holds_with_a_tenth_of_the_power_without_drift(runs, name, svsdp_plant_params):
    run, base = runs[name], runs["none"]
    log, ctrl = run.result["log"], run.result["controller"]
    inside = window_mask(run)
    hold_W = float(np.mean(np.maximum(electrical_power_W(run, svsdp_plant_params)[inside], 0.0)))
    assert hold_W <= 0.10 * base.summary["hold_power_W"], (hold_W, base.summary["hold_power_W"])
    idx = np.flatnonzero(inside)
    drift = log["x_m"][idx[-1]] - log["x_m"][idx[0]]
    assert abs(drift) <= 0.1e-3 and run.summary["hold_drift_m"] == pytest.approx(drift)
    # both chamber pressures constant within 2 bar while the valves hold
    held = inside & (ctrl["hold_phase"] == HELD)
    assert held.sum() * 1e-3 >= 3.0
    for p in ("pA_Pa", "pB_Pa"):
        assert np.ptp(log[p][held]) <= 2.0e5, (p, np.ptp(log[p][held]))
    # the motor is at rest while the valves hold
    assert np.all(ctrl["wm_ref_radps"][held] == 0.0)
    # tracking outside the hold within the fig9 criterion (0.5 mm)
    outside = np.isin(ctrl["state"], ENABLED) & ~inside
    assert_tracking_error({"t_s": log["t_s"][outside], "x_m": log["x_m"][outside],
                           "x_ref_m": ctrl["x_ref_m"][outside]}, 0.5e-3, states=None)


@pytest.mark.parametrize("concept", ["pocv", "pvlh"])
def test_resume_without_a_position_jump(runs, concept):
    """The reference continues from the held position (no step), the piston
    follows it within the fig9 criterion, and while the PVLH valves open
    the piston stays where it was held."""
    run = runs[concept]
    log, ctrl = run.result["log"], run.result["controller"]
    k = int(np.searchsorted(log["t_s"], run.summary["hold_window_s"][1]))
    after = slice(k, k + 300)     # the first 0.3 s after RESUME
    assert np.max(np.abs(np.diff(ctrl["x_ref_m"][k - 5:k + 300]))) <= 0.125 * 1e-3 * 1.01   # v_max * dt
    assert np.max(np.abs(ctrl["x_ref_m"][after] - log["x_m"][after])) <= 0.5e-3
    opening = np.flatnonzero(ctrl["hold_phase"][after] == HOLD_PHASES.index("OPENING")) + k
    if concept == "pvlh":
        assert opening.size >= 100
        assert np.max(np.abs(log["x_m"][opening] - log["x_m"][k])) <= 0.1e-3
    else:
        assert opening.size == 0


def test_pocv_holds_the_load_with_the_motor_at_zero_speed(runs, record_property):
    """Paper section 9: the POCVs hold once the motor is at zero speed; the
    tracking penalty against the unmodified drive is reported."""
    run, base = runs["pocv"], runs["none"]
    log, ctrl = run.result["log"], run.result["controller"]
    held = window_mask(run) & (ctrl["hold_phase"] == HELD)
    assert held.sum() * 1e-3 >= 3.0
    assert np.all(ctrl["wm_ref_radps"][held] == 0.0)
    settled = np.flatnonzero(held)[100:]          # 0.1 s for the drive to come to rest
    assert np.max(np.abs(log["wm_radps"][settled])) < 0.05
    assert abs(run.summary["hold_drift_m"]) <= 0.15e-3
    assert run.summary["hold_power_W"] <= 0.10 * base.summary["hold_power_W"]
    penalty_m = run.summary["max_abs_tracking_error_m"] - base.summary["max_abs_tracking_error_m"]
    record_property("pocv_tracking_penalty_fig10_m", penalty_m)
    print(f"\nPOCV tracking penalty on fig10-power: {penalty_m * 1e3:+.3f} mm "
          f"(max error {run.summary['max_abs_tracking_error_m'] * 1e3:.3f} mm against "
          f"{base.summary['max_abs_tracking_error_m'] * 1e3:.3f} mm without hold valves)")
    assert np.isfinite(penalty_m)


def test_pocv_tracking_penalty_on_fig9(svsdp_run, record_property):
    """No load, no hold: with pressures at the level setpoint the pilots keep
    both POCVs open and the drive tracks as the unmodified one."""
    base, pocv = svsdp_run("fig9-tracking"), svsdp_run("fig9-tracking", set=["plant.load_hold.concept=pocv"])
    penalty_m = pocv.summary["max_abs_tracking_error_m"] - base.summary["max_abs_tracking_error_m"]
    record_property("pocv_tracking_penalty_fig9_m", penalty_m)
    print(f"\nPOCV tracking penalty on fig9-tracking: {penalty_m * 1e3:+.3f} mm")
    assert pocv.summary["max_abs_tracking_error_m"] <= 0.5e-3 and pocv.summary["final_state"] == "READY"


def test_assert_load_held_passes_pvlh_and_names_the_violation_without_valves(runs):
    worst = assert_load_held(runs["fig14"], max_drift_m=0.1e-3, pressure_band_Pa=2e5,
                             max_power_W=0.1 * runs["none"].summary["hold_power_W"])
    assert worst.value <= 2e5
    with pytest.raises(AssertionError, match=r"load hold: (drift|p[AB]_Pa moved)"):
        assert_load_held(runs["none"])
    with pytest.raises(AssertionError, match="mean input"):
        assert_load_held(runs["fig14"], max_power_W=1.0)


def test_scenario_plant_settings_and_set(svsdp_run):
    """fig14-load-hold brings its own concept (pvlh); --set has the last word."""
    run = svsdp_run("fig14-load-hold", set=["plant.load_hold.concept=none"])
    assert run.plant_params["load_hold.concept"] == "none"
    assert run.summary["held_s"] == 0.0
    assert svsdp_run("fig14-load-hold").plant_params["load_hold.concept"] == "pvlh"


def test_energy_counts_drawn_power_and_regeneration_apart():
    t = np.arange(10) * 0.1
    p_in = np.array([100, 100, -50, -50, 0, 0, 200, 200, 0, 0], dtype=float)
    p_out = np.array([50, 50, -80, -80, 0, 0, 100, 100, 0, 0], dtype=float)
    x = np.linspace(0.0, 0.009, 10)
    info = energy.summary(t, p_in, p_out, x, (0.4, 0.8))
    assert info["energy_in_J"] == pytest.approx(60.0)           # 600 W*samples * 0.1 s
    assert info["energy_regenerated_J"] == pytest.approx(10.0)
    assert info["energy_out_J"] == pytest.approx(30.0)
    assert info["efficiency"] == pytest.approx(0.5)
    assert info["hold_power_W"] == pytest.approx(100.0)          # samples 4..7: 0, 0, 200, 200
    assert info["hold_drift_m"] == pytest.approx(0.003)
    assert energy.hold_window([{"t_s": 1.0, "request": "move"}, {"t_s": 2.0, "request": "hold"},
                               {"t_s": 5.0, "request": "resume"}]) == (2.0, 5.0)
    assert energy.hold_window([{"t_s": 2.0, "request": "hold"}]) is None


def test_the_float_build_holds_as_the_double_build(svsdp_run, runs):
    """The Cortex-M4F configuration (svsdp_real = float) on fig14-load-hold."""
    run = svsdp_run("fig14-load-hold", real="float")
    assert_load_held(run, max_drift_m=0.1e-3, pressure_band_Pa=2e5,
                     max_power_W=0.1 * runs["none"].summary["hold_power_W"])
    assert run.summary["max_abs_tracking_error_outside_hold_m"] <= 0.5e-3
    assert run.summary["energy_in_J"] == pytest.approx(runs["fig14"].summary["energy_in_J"], rel=0.01)
