"""Force (load-pressure) control (svsdp/force.h, docs/control.md "Force
control"): the press-fit acceptance from the simulated run, the force loop's
margins on the linear model, the refusals, the lost-contact monitor and the
load limit.

The force is computed here from the plant's chamber pressures and the
cylinder's diameters in configs/plant.yaml (F = AA pA - AB pB), not taken
from the controller or the summary."""
from __future__ import annotations

import math
import pathlib

import control
import numpy as np
import pytest
import yaml

from svsdp import config
from svsdp.analysis import linear, loops
from svsdp.control import controller as cm
from svsdp.sim.plant import Plant, load_params
from svsdp.sim.run import run_scenario

ROOT = pathlib.Path(__file__).resolve().parents[1]
PLANT_YAML = ROOT / "configs" / "plant.yaml"
CONTROLLER_YAML = ROOT / "configs" / "controller.yaml"
ST = {name: i for i, name in enumerate(cm.STATES)}
FORCE_N = 15.0e3
LOAD_LIMITED = 32      # SVSDP_FLAG_LOAD_LIMITED
CONTACT_LOST = 1       # SVSDP_FORCE_END_CONTACT_LOST


def areas_m2() -> tuple[float, float]:
    doc = yaml.safe_load(PLANT_YAML.read_text())["cylinder"]
    d, rod = doc["piston_diameter"]["value"], doc["rod_diameter"]["value"]
    return math.pi / 4 * d ** 2, math.pi / 4 * (d ** 2 - rod ** 2)


def piston_force(log) -> np.ndarray:
    aa, ab = areas_m2()
    return aa * log["pA_Pa"] - ab * log["pB_Pa"]


@pytest.fixture(scope="module")
def press_fit():
    return run_scenario("press-fit")


def request_cycles(run, name):
    period = run.scenario.control_period_s
    return [int(round(r["t_s"] / period)) for r in run.result["requests"] if r["request"] == name]


# ---- the press-fit acceptance ------------------------------------------------

def test_press_fit_reaches_the_force_within_2_percent_in_0_3_s_without_overshoot(press_fit):
    log, ctrl = press_fit.result["log"], press_fit.result["controller"]
    assert press_fit.summary["final_state"] == "READY" and not press_fit.summary["faults"]
    assert not press_fit.result["refusals"]
    force = piston_force(log)
    k_switch = request_cycles(press_fit, "force")[0]
    k_next = request_cycles(press_fit, "force")[1]        # the unload before the release
    assert ctrl["state"][k_switch + 1] == ST["FORCE"]
    assert force[k_switch] < 0.2 * FORCE_N                 # the switch is a real step (about 1 kN preload)
    k_settle = k_switch + int(round(0.3 / press_fit.scenario.control_period_s))
    assert abs(force[k_settle] - FORCE_N) <= 0.02 * FORCE_N, force[k_settle]
    assert np.max(force[k_switch:k_next]) <= 1.05 * FORCE_N
    # held within 2 % for the rest of the hold
    assert np.all(np.abs(force[k_settle:k_next] - FORCE_N) <= 0.02 * FORCE_N)
    # the workpiece carries it: the plant's contact force is the piston force less friction at rest
    assert log["contact_force_N"][k_next - 1] == pytest.approx(force[k_next - 1], abs=2.0e3)


@pytest.mark.parametrize("switch", ["force", "release"])
def test_press_fit_switches_without_a_jump(press_fit, switch):
    """Across each switch the measured position and the speed command change
    per cycle no more than when nothing switches: in position control the
    per-cycle change of the speed command at the start of a move is about 2
    rad/s (the fig. 9 moves); a reset integrator would step it by the whole
    leakage flow (tens of rad/s)."""
    log, ctrl = press_fit.result["log"], press_fit.result["controller"]
    k = request_cycles(press_fit, switch)[0]
    window = slice(k - 20, k + 20)
    dx = np.max(np.abs(np.diff(log["x_m"][window])))
    dwm = np.max(np.abs(np.diff(ctrl["wm_ref_radps"][window])))
    assert dx <= 5e-6, dx
    assert dwm <= 1.5, dwm
    if switch == "release":
        # position control takes the actual position: the reference starts there
        assert ctrl["x_ref_m"][k] == pytest.approx(log["x_m"][k], abs=1e-9)
        assert ctrl["state"][k] == ST["READY"]


def test_press_fit_summary_carries_the_figures(press_fit):
    """The summary's figures are those this test computes from the log."""
    fc = press_fit.summary["force_control"]
    first = fc["switches"][0]
    force = piston_force(press_fit.result["log"])
    k = request_cycles(press_fit, "force")[0]
    assert first["setpoint_N"] == FORCE_N
    assert first["force_error_at_settle_N"] == pytest.approx(force[k + 300] - FORCE_N, abs=1.0)
    assert first["overshoot_fraction_of_step"] <= 0.05
    assert first["max_position_step_m"] <= 5e-6 and first["max_speed_command_step_radps"] <= 1.5
    assert fc["leaving"][0]["request"] == "release" and not fc["contact_lost"]


# ---- the force loop's margins (python-control on the linear model) ---------------

@pytest.fixture(scope="module")
def design():
    params = load_params(PLANT_YAML)
    return Plant(params), cm.Controller(params, cm.load_config(CONTROLLER_YAML))


@pytest.mark.parametrize("p0", [4e5, 30e5, 100e5])
@pytest.mark.parametrize("stiffness", [None, 1e7, 2e8])
def test_force_loop_margins_over_the_stroke(design, p0, stiffness):
    """At least 45 deg / 6 dB and closed-loop stable at 13 positions, on the
    design's contact (5e7 N/m) and on a five times softer and a four times
    stiffer workpiece."""
    plant, ctrl = design
    bad = []
    for x in np.linspace(0.05, 0.65, 13):
        sys = loops.open_loop(plant, ctrl, float(x), p0, "force", contact_stiffness_Npm=stiffness)
        with np.errstate(over="ignore", invalid="ignore"):
            gm, pm, _sm, _wg, _wc, _ws = control.stability_margins(control.minreal(control.ss2tf(sys),
                                                                                   verbose=False))
        stable = np.all(np.real(control.feedback(sys, 1).poles()) < 0)
        if not (pm >= 45.0 and 20 * math.log10(gm) >= 6.0 and stable):
            bad.append((round(float(x), 3), round(pm, 1), round(20 * math.log10(gm), 1), bool(stable)))
    assert not bad, f"force loop below 45 deg / 6 dB at (x, PM, GM, stable) {bad}"


def test_force_loop_crosses_over_where_it_was_designed(design):
    """|L| = 1 near the crossover asked for: wc = force.crossover_ratio x the
    drive's natural frequency (0.1 x 753.98 rad/s), at mid stroke, 30 bar,
    on the design's contact (the gain is scheduled with C_L + Ap^2/k_c)."""
    plant, ctrl = design
    wc = 0.1 * 753.98
    sys = loops.open_loop(plant, ctrl, 0.35, 30e5, "force")
    assert abs(complex(np.squeeze(sys(1j * wc)))) == pytest.approx(1.0, rel=0.15)


def test_force_setpoint_range_is_what_the_pressure_limit_allows(design):
    """Pushing: AA 220 bar - AB pset; pulling: AB 220 bar - AA pset (hand-derived)."""
    _plant, ctrl = design
    aa, ab = areas_m2()
    assert ctrl.report["force_max_N"] == pytest.approx(aa * 220e5 - ab * 30e5, rel=1e-9)
    assert ctrl.report["force_min_N"] == pytest.approx(-(ab * 220e5 - aa * 30e5), rel=1e-9)


# ---- requests and refusals -----------------------------------------------------

def closed_loop(plant_overrides: dict | None = None, x0: float = 0.3):
    params = load_params(PLANT_YAML, plant_overrides)
    nominal = load_params(PLANT_YAML)
    plant, ctrl = Plant(params), cm.Controller(nominal, cm.load_config(CONTROLLER_YAML))
    plant.reset(x0, 30e5, 40e5)
    ctrl.reset(x0)
    return plant, ctrl


def step(plant, ctrl, request="none", target=math.nan, force=math.nan, load_limit=None, load=0.0):
    m = plant.state.out
    out = ctrl.step(m.x_m, m.pA_Pa, m.pB_Pa, m.wm_radps, 1e-3, request, target, force_N=force,
                    load_limit_N=load_limit, drive_status=(1 if ctrl.outputs.drive_enable else 0)
                    | (4 if m.drive_limited else 0))
    row = (m.x_m, m.pA_Pa, m.pB_Pa, out.state, out.flags, out.x_ref_m, out.faults, out.force_end, out.refusal)
    plant.advance(out.wm_ref_radps if out.drive_enable else 0.0, out.valve_a_cmd, out.valve_b_cmd, load, 4,
                  out.hold_valve_a_cmd, out.hold_valve_b_cmd)
    return row


def to_ready(plant, ctrl):
    step(plant, ctrl, "enable")
    for _ in range(10000):
        if step(plant, ctrl)[3] == ST["READY"]:
            return
    raise AssertionError("never READY")


def refusal_name(row) -> str:
    return cm.REFUSALS[row[8]]


def test_force_is_refused_while_disabled_and_release_outside_force():
    plant, ctrl = closed_loop()
    assert refusal_name(step(plant, ctrl, "force", force=FORCE_N)) == "NOT_IN_THIS_STATE"
    to_ready(plant, ctrl)
    assert refusal_name(step(plant, ctrl, "release")) == "NOT_IN_THIS_STATE"


@pytest.mark.parametrize("setpoint, refusal", [(math.nan, "TARGET_INVALID"), (math.inf, "TARGET_INVALID"),
                                               (1.0e6, "TARGET_BEYOND_LIMIT"), (-1.0e6, "TARGET_BEYOND_LIMIT")])
def test_a_bad_force_setpoint_is_refused(setpoint, refusal):
    plant, ctrl = closed_loop()
    to_ready(plant, ctrl)
    row = step(plant, ctrl, "force", force=setpoint)
    assert refusal_name(row) == refusal and row[3] == ST["READY"]


@pytest.mark.parametrize("step_text, key, words", [
    ("{request: force, force: {value: 2.0e6, unit: N}}", "sequence[2].force", ["2000000 N", "1000000"]),
    ("{request: force, force: {value: 15.0, unit: kN}}", "sequence[2].force", ["kN", "N"]),
    ("{request: force}", "sequence[2].force", ["missing", "N"]),
    ("{request: release, force: {value: 1.0, unit: N}}", "sequence[2].force", ["only with request 'force'"]),
])
def test_the_scenario_loader_names_a_bad_force_step(tmp_path, step_text, key, words):
    text = (ROOT / "configs" / "scenarios" / "press-fit.yaml").read_text()
    text = text.replace("  - {wait: {value: 0.5, unit: s}}\n  - {request: move, target: {value: 0.40002, unit: m}}",
                        f"  - {step_text}\n  - {{request: move, target: {{value: 0.40002, unit: m}}}}", 1)
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(config.ConfigError) as err:
        run_scenario(str(path))
    assert err.value.key == key
    for w in words:
        assert w in err.value.reason, err.value.reason


# ---- lost contact --------------------------------------------------------------

def test_force_in_free_air_stops_as_lost_contact():
    """No workpiece: the force loop accelerates the piston; the monitor
    (force.window 2 mm, force.speed_max 20 mm/s) stops it with STOP 2 into
    READY, names it, and the piston stays near where force control began."""
    plant, ctrl = closed_loop()
    to_ready(plant, ctrl)
    x_start = plant.state.out.x_m
    rows = [step(plant, ctrl, "force", force=5.0e3)] + [step(plant, ctrl) for _ in range(1500)]
    states = [r[3] for r in rows]
    assert ST["FORCE"] in states and ST["STOPPING"] in states
    assert states[-1] == ST["READY"] and rows[-1][6] == 0        # a stop, not a fault
    assert rows[-1][7] == CONTACT_LOST
    x = np.array([r[0] for r in rows])
    assert np.max(np.abs(x - x_start)) < 3e-3, np.max(np.abs(x - x_start))   # 1.8 mm measured
    assert abs(x[-1] - rows[-1][5]) < 0.2e-3                     # held where it stopped


def test_force_on_a_workpiece_does_not_trip_the_monitor():
    """The same request pressing a workpiece stays in FORCE (the test above can fail)."""
    plant, ctrl = closed_loop({"contact.position": 0.3, "contact.stiffness": 5e7, "contact.damping": 7.3e4},
                              x0=0.3)
    to_ready(plant, ctrl)
    rows = [step(plant, ctrl, "force", force=5.0e3)] + [step(plant, ctrl) for _ in range(1500)]
    assert rows[-1][3] == ST["FORCE"] and rows[-1][7] == 0
    assert piston_force(np.array([(r[1], r[2]) for r in rows[-10:]],
                                 dtype=[("pA_Pa", float), ("pB_Pa", float)]))[-1] == pytest.approx(5.0e3, rel=0.02)


# ---- load limit ----------------------------------------------------------------

def move_against_a_load(limit_N):
    """A move 0.2 -> 0.5 m while an external load rises to 7 kN and falls
    again (0.4 s up, 0.6 s held, 0.4 s down), with the load limit given."""
    plant, ctrl = closed_loop(x0=0.2)
    to_ready(plant, ctrl)
    rows, loads = [], []
    for k in range(7000):
        t = k * 1e-3
        load = 7e3 * float(np.interp(t, [0.5, 0.9, 1.5, 1.9], [0.0, 1.0, 1.0, 0.0]))
        rows.append(step(plant, ctrl, "move" if k == 0 else "none", 0.5 if k == 0 else math.nan,
                         load_limit=limit_N, load=load))
        loads.append(load)
    return np.array([r[:8] for r in rows]), np.array(loads)


def test_the_load_limit_makes_the_move_yield_and_resume():
    rows, _loads = move_against_a_load(6.0e3)
    x, pA, pB, state, flags, x_ref, faults, _end = rows.T
    force = piston_force(np.array(list(zip(pA, pB)), dtype=[("pA_Pa", float), ("pB_Pa", float)]))
    limited = (flags.astype(int) & LOAD_LIMITED) != 0
    assert limited.any()
    # it yielded at the limit (0.4 kN over it while the load brakes the piston: the drive lags)
    assert np.max(force) <= 6.0e3 + 0.5e3, np.max(force)
    first_ready = np.flatnonzero(state == ST["READY"])[0]
    assert first_ready > np.flatnonzero(limited)[-1]              # the move stayed active while limited ...
    assert np.all(state[:first_ready] == ST["TRACKING"])
    # ... its progress paused: bounded in cycles k-1 and k, the reference of
    # k+1 is that of k (the trajectory is evaluated a cycle ahead)
    held = np.flatnonzero(limited[1:-1] & limited[:-2]) + 1
    assert held.size > 500
    assert np.max(np.abs(np.diff(x_ref)[held])) < 1e-9
    assert x[-1] == pytest.approx(0.5, abs=0.2e-3)                # ... and it finished afterwards
    assert np.all(faults == 0)


def test_without_the_load_limit_the_same_move_pushes_through():
    """The test above can fail: without a limit the force exceeds 6 kN."""
    rows, _loads = move_against_a_load(None)
    force = piston_force(np.array(list(zip(rows[:, 1], rows[:, 2])), dtype=[("pA_Pa", float), ("pB_Pa", float)]))
    assert np.max(force) > 9.0e3
    assert not np.any((rows[:, 4].astype(int) & LOAD_LIMITED) != 0)


@pytest.mark.parametrize("request_name, target, state_after", [
    ("move", 0.25, "TRACKING"), ("hold", math.nan, "HOLD"), ("stop", math.nan, "READY"),
    ("quick_stop", math.nan, "DISABLED"), ("disable", math.nan, "DISABLED")])
def test_every_way_out_of_force_control(request_name, target, state_after):
    """Pressing a workpiece at 5 kN, each request leaves FORCE; the enabled
    ones take the position reference at the actual position with no step in
    the speed command (the motion loop starts from the force loop's flow).
    The piston is at rest, so a STOP or QUICK_STOP has nothing to decelerate
    and ends in the same cycle (READY, DISABLED)."""
    plant, ctrl = closed_loop({"contact.position": 0.3, "contact.stiffness": 5e7, "contact.damping": 7.3e4},
                              x0=0.3)
    to_ready(plant, ctrl)
    step(plant, ctrl, "force", force=5.0e3)
    for _ in range(800):
        step(plant, ctrl)
    assert cm.STATES[ctrl.outputs.state] == "FORCE"
    wm_before = ctrl.outputs.wm_ref_radps
    x = plant.state.out.x_m
    row = step(plant, ctrl, request_name, target)
    assert refusal_name(row) == "NONE" and cm.STATES[row[3]] == state_after
    if state_after != "DISABLED":
        assert abs(row[5] - x) < 1e-6                       # x_ref at the actual position
        assert abs(ctrl.outputs.wm_ref_radps - wm_before) < 1.5
    rows = [step(plant, ctrl) for _ in range(3000)]
    assert all(r[6] == 0 for r in rows)                     # no fault on the way out
    if request_name == "move":
        assert rows[-1][0] == pytest.approx(0.25, abs=0.2e-3)
