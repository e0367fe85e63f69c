"""The controller's load-hold phases (lib/include/svsdp/controller.h, "Load
hold") per concept, double and float builds, without a plant: constant
plausible measurements (x = 0.3 m, pA = pB = 35 bar, above pset), so the
drive is READY at once and a hold starts at standstill."""
from __future__ import annotations

import math
import pathlib

import pytest

from svsdp.control import controller as cm
from svsdp.control.lib import REALS
from svsdp.sim.plant import load_params
from synthetic import QUIET_MONITORS

ROOT = pathlib.Path(__file__).resolve().parents[1]
ST = {name: i for i, name in enumerate(cm.STATES)}
PH = {name: i for i, name in enumerate(cm.HOLD_PHASES)}
X0, P_OK, DT = 0.3, 35.0e5, 1.0e-3


@pytest.fixture(scope="module")
def cv():
    return cm.load_config(ROOT / "configs" / "controller.yaml", QUIET_MONITORS)   # synthetic measurements


def make(concept: str, real: str, cv) -> cm.Controller:
    params = load_params(ROOT / "configs" / "plant.yaml", {"load_hold.concept": concept})
    ctrl = cm.Controller(params, cv, real=real)
    ctrl.reset(X0)
    return ctrl


def step(ctrl, request="none", target=math.nan, x=X0):
    return ctrl.step(x, P_OK, P_OK, 0.0, DT, request, target)


def settle_time_s(concept_params_key="load_hold.valve_time_constant"):
    tau = load_params(ROOT / "configs" / "plant.yaml")[concept_params_key]
    return 5.0 * tau      # the design's rule: five time constants


@pytest.mark.parametrize("real", REALS)
def test_pvlh_closes_the_valves_while_holding_then_stops_the_motor(cv, real):
    ctrl = make("pvlh", real, cv)
    out = step(ctrl, "enable")
    assert out.state == ST["READY"] and out.hold_valve_a_cmd == 1.0 and out.hold_valve_b_cmd == 1.0
    step(ctrl)
    out = step(ctrl, "hold")
    assert out.state == ST["HOLD"]
    # CLOSING: valves commanded shut, the loops still run (position held by the pumps)
    n_closing = 0
    while True:
        out = step(ctrl)
        if out.hold_phase != PH["CLOSING"]:
            break
        assert out.hold_valve_a_cmd == 0.0 and out.hold_valve_b_cmd == 0.0
        n_closing += 1
        assert n_closing < 10_000
    assert out.hold_phase == PH["HELD"]
    assert n_closing * DT == pytest.approx(settle_time_s(), abs=2.5 * DT)
    # HELD: motor at zero speed, proportional valves shut, load-hold valves shut
    for _ in range(500):
        out = step(ctrl)
        assert out.hold_phase == PH["HELD"] and out.state == ST["HOLD"]
        assert out.wm_ref_radps == 0.0 and out.valve_a_cmd == 0.0 and out.valve_b_cmd == 0.0
        assert out.hold_valve_a_cmd == 0.0 and out.ql_m3ps == 0.0
        assert out.x_ref_m == pytest.approx(X0, abs=1e-6)


@pytest.mark.parametrize("real", REALS)
def test_pvlh_resume_opens_the_valves_before_the_move_starts(cv, real):
    ctrl = make("pvlh", real, cv)
    step(ctrl, "enable")
    assert step(ctrl, "move", 0.5).state == ST["TRACKING"]
    out = step(ctrl, "hold")           # stop the move, then hold
    for _ in range(5000):
        out = step(ctrl, x=ctrl.outputs.x_ref_m)
        if out.hold_phase == PH["HELD"]:
            break
    assert out.hold_phase == PH["HELD"]
    x_hold = out.x_ref_m
    assert X0 < x_hold < 0.5
    out = step(ctrl, "resume", x=x_hold)
    assert out.refusal == 0 and out.state == ST["TRACKING"] and out.hold_phase == PH["OPENING"]
    n_opening = 0
    while out.hold_phase == PH["OPENING"]:
        assert out.hold_valve_a_cmd == 1.0 and out.hold_valve_b_cmd == 1.0
        assert out.x_ref_m == pytest.approx(x_hold, abs=1e-9) and out.v_ref_mps == 0.0   # no move yet
        assert out.state == ST["TRACKING"]                         # and not READY either
        out = step(ctrl, x=x_hold)
        n_opening += 1
        assert n_opening < 10_000
    assert n_opening * DT == pytest.approx(settle_time_s(), abs=2.5 * DT)
    # then the interrupted move runs to its target
    for _ in range(10_000):
        out = step(ctrl, x=ctrl.outputs.x_ref_m)
        if out.state == ST["READY"]:
            break
    assert out.state == ST["READY"] and out.x_ref_m == pytest.approx(0.5, abs=1e-6)


@pytest.mark.parametrize("real", REALS)
def test_pocv_stops_the_motor_as_soon_as_the_hold_is_at_rest(cv, real):
    ctrl = make("pocv", real, cv)
    step(ctrl, "enable")
    step(ctrl)
    step(ctrl, "hold")
    out = step(ctrl)
    assert out.hold_phase == PH["HELD"]      # no valves to wait for
    assert out.wm_ref_radps == 0.0 and out.valve_a_cmd == 0.0 and out.valve_b_cmd == 0.0
    assert out.hold_valve_a_cmd == 1.0       # POCVs are not commanded
    out = step(ctrl, "resume")
    assert out.hold_phase == PH["OFF"] and out.refusal == 0
    assert step(ctrl).state == ST["READY"]   # nothing was interrupted


@pytest.mark.parametrize("real", REALS)
def test_without_hold_valves_the_pumps_hold_the_load(cv, real):
    ctrl = make("none", real, cv)
    step(ctrl, "enable")
    step(ctrl, "hold")
    for _ in range(300):
        out = step(ctrl, x=X0 - 1e-4)     # a small sag: the position loop answers it
        assert out.hold_phase == PH["OFF"] and out.hold_valve_a_cmd == 1.0
    assert out.state == ST["HOLD"] and out.wm_ref_radps > 0.0


@pytest.mark.parametrize("real", REALS)
@pytest.mark.parametrize("how", ["disable", "fault"])
def test_pvlh_valves_clamp_the_load_when_disabled_or_faulted(cv, real, how):
    ctrl = make("pvlh", real, cv)
    out = step(ctrl)
    assert out.state == ST["DISABLED"] and out.hold_valve_a_cmd == 0.0 and out.hold_valve_b_cmd == 0.0
    step(ctrl, "enable")
    step(ctrl, "hold")
    for _ in range(300):
        step(ctrl)
    assert ctrl.outputs.hold_phase == PH["HELD"]
    if how == "disable":
        out = step(ctrl, "disable")
        assert out.state == ST["DISABLED"]
    else:
        out = ctrl.step(X0, P_OK, P_OK, 0.0, DT, "none", math.nan, external_faults=1 << cm.FAULTS.index("EXTERNAL"))
        assert out.state == ST["FAULT"]
    assert out.hold_valve_a_cmd == 0.0 and out.hold_valve_b_cmd == 0.0 and out.wm_ref_radps == 0.0
    assert out.hold_phase == PH["OFF"]       # the hold is over; a new enable starts afresh


def test_design_refuses_an_unknown_concept_and_a_bad_valve_time(cv):
    params = load_params(ROOT / "configs" / "plant.yaml")
    for key, value in (("load_hold.concept", "valve"), ("load_hold.valve_time_constant", 0.0)):
        bad = dict(params)
        bad[key] = value
        with pytest.raises((ValueError, KeyError)):
            cm.Controller(bad, cv)
