"""The PLCopen Part 6 blocks (MC_LoadControl, MC_LimitLoad in
lib/include/svsdp/plcopen.h) as a PLC program calls them, through cffi, on
the simulated plant: the press-fit of configs/scenarios/press-fit.yaml
through the blocks (MC_MoveAbsolute to the contact, MC_LoadControl 15 kN,
MC_LoadControl 1 kN to unload, MC_MoveAbsolute back), and MC_LimitLoad
making a move against a rising load yield while the move block stays
Active, then Done. The force is computed here from the plant's chamber
pressures and the cylinder's diameters in configs/plant.yaml (F = AA pA - AB
pB), not taken from the controller. The C unit tests
(lib/tests/test_plcopen_fluid.c) walk the blocks' state rules."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from svsdp.control import controller as cm
from svsdp.sim.plant import Plant, load_params

from conftest import CONFIGS

PERIOD_S = 1e-3
PLANT_YAML = CONFIGS / "plant.yaml"
PRESS_FIT_CONTACT = {"contact.position": 0.40, "contact.stiffness": 5.0e7, "contact.damping": 7.3e4}  # press-fit.yaml
FORCE_N = 15.0e3


def areas_m2() -> tuple[float, float]:
    doc = yaml.safe_load(PLANT_YAML.read_text())["cylinder"]
    d, rod = doc["piston_diameter"]["value"], doc["rod_diameter"]["value"]
    return math.pi / 4 * d ** 2, math.pi / 4 * (d ** 2 - rod ** 2)


class Program:
    """A PLC program: the blocks, one axis step, the plant for one period;
    the plant's load force (N) from `load(t_s)`. Logs every cycle."""

    def __init__(self, plant_overrides: dict | None, x0_m: float, pA0_Pa: float, pB0_Pa: float, load=None):
        self.ctrl = cm.Controller(load_params(PLANT_YAML), cm.load_config(CONFIGS / "controller.yaml"))
        self.ffi, self.lib = self.ctrl.ffi, self.ctrl.lib
        self.plant = Plant(load_params(PLANT_YAML, plant_overrides))
        self.plant.reset(x0_m, pA0_Pa, pB0_Pa)
        self.substeps = int(round(PERIOD_S / self.plant.dt_s))
        self.load = load or (lambda t_s: 0.0)
        self.axis = self.ffi.new("svsdp_mc_axis_t *")
        assert self.lib.svsdp_mc_axis_init(self.ctrl.params, self.axis, x0_m) == self.lib.SVSDP_OK
        new = self.ffi.new
        self.power = new("svsdp_mc_power_t *")
        self.move_a = new("svsdp_mc_move_absolute_t *")
        self.move_b = new("svsdp_mc_move_absolute_t *")
        self.load_a = new("svsdp_mc_load_control_t *")
        self.load_b = new("svsdp_mc_load_control_t *")
        self.limit = new("svsdp_mc_limit_load_t *")
        self.status = new("svsdp_mc_read_status_t *", {"enable": 1})
        self.errors = new("svsdp_mc_read_axis_error_t *", {"enable": 1})
        self.inputs = new("svsdp_controller_inputs_t *")
        self.out = new("svsdp_controller_outputs_t *")
        self.v_max = self.ctrl.params.trajectory.v_max_mps
        self.aa, self.ab = areas_m2()
        self.log: dict[str, list] = {k: [] for k in ("x_m", "force_N", "wm_ref_radps", "x_ref_m", "request")}

    def cycle(self):
        lib, meas, i = self.lib, self.plant.state.out, self.inputs
        i.x_m, i.pA_Pa, i.pB_Pa, i.wm_radps, i.dt_s = meas.x_m, meas.pA_Pa, meas.pB_Pa, meas.wm_radps, PERIOD_S
        i.drive_status = ((cm.DRIVE_ENABLED if self.out.drive_enable else 0)
                          | (cm.DRIVE_LIMIT if meas.drive_limited else 0))
        for block, fb in ((lib.svsdp_mc_power, self.power), (lib.svsdp_mc_move_absolute, self.move_a),
                          (lib.svsdp_mc_move_absolute, self.move_b), (lib.svsdp_mc_load_control, self.load_a),
                          (lib.svsdp_mc_load_control, self.load_b), (lib.svsdp_mc_limit_load, self.limit)):
            block(self.axis, fb)
        lib.svsdp_mc_read_status(self.axis, self.status)
        lib.svsdp_mc_read_axis_error(self.axis, self.errors)
        lib.svsdp_mc_axis_step(self.ctrl.params, self.axis, i, self.out)
        o = self.out
        log = self.log
        log["x_m"].append(meas.x_m)
        log["force_N"].append(self.aa * meas.pA_Pa - self.ab * meas.pB_Pa)
        log["wm_ref_radps"].append(o.wm_ref_radps)
        log["x_ref_m"].append(o.x_ref_m)
        log["request"].append(i.request)
        t_s = len(log["x_m"]) * PERIOD_S
        self.plant.advance(o.wm_ref_radps if o.drive_enable else 0.0, o.valve_a_cmd, o.valve_b_cmd,
                           self.load(t_s), self.substeps, o.hold_valve_a_cmd, o.hold_valve_b_cmd)
        assert self.errors.axis_error_id == 0, cm.fault_names(self.errors.axis_error_id)

    def run(self, seconds: float, check=None):
        for _ in range(int(round(seconds / PERIOD_S))):
            self.cycle()
            if check:
                check()

    def run_until(self, cond, seconds: float, check=None):
        for _ in range(int(seconds / PERIOD_S)):
            if cond():
                return
            self.cycle()
            if check:
                check()
        pytest.fail(f"not reached within {seconds} s (controller {cm.STATES[self.out.state]})")

    def power_up(self):
        self.power.enable = 1
        self.run_until(lambda: self.power.status, 15.0)
        self.cycle()
        assert self.status.standstill

    def cycles(self) -> int:
        return len(self.log["x_m"])

    def array(self, name: str) -> np.ndarray:
        return np.asarray(self.log[name], dtype=float)


def no_jump(p: Program, k: int, after: int) -> tuple[float, float]:
    """The largest per-cycle change of the measured position and of the
    speed command from 20 cycles before the switch at cycle k to `after`
    cycles after it (tests/test_force_control.py's bounds: 5 um, 1.5 rad/s)."""
    window = slice(k - 20, k + after)
    return (float(np.max(np.abs(np.diff(p.array("x_m")[window])))),
            float(np.max(np.abs(np.diff(p.array("wm_ref_radps")[window])))))


@pytest.fixture(scope="module")
def press_fit():
    """configs/scenarios/press-fit.yaml through the blocks; returns the
    program and the cycles of the three switches."""
    p = Program(PRESS_FIT_CONTACT, 0.10, 17.3e5, 25.0e5)
    p.power_up()
    p.run(0.5)
    p.move_a.position_m, p.move_a.velocity_mps, p.move_a.execute = 0.40002, p.v_max, 1
    p.run_until(lambda: p.move_a.done, 10.0)
    p.run(0.5)
    lib = p.lib
    k_force = p.cycles()
    p.load_a.load_N, p.load_a.execute = FORCE_N, 1
    states = []

    def loading():
        states.append(int(lib.svsdp_mc_axis_state(p.axis)))
        assert not (p.load_a.error or p.load_a.command_aborted)
    p.run(2.0, loading)
    in_load_at_end = bool(p.load_a.in_load)
    active_at_end = bool(p.load_a.busy and p.load_a.active and p.move_a.done)   # the move had finished
    k_unload = p.cycles()
    p.load_b.load_N, p.load_b.execute = 1.0e3, 1          # a press unloads before it retracts
    p.run(0.5)
    assert p.load_a.command_aborted and p.load_b.active
    k_back = p.cycles()
    p.move_b.position_m, p.move_b.velocity_mps, p.move_b.execute = 0.20, p.v_max, 1
    p.run_until(lambda: p.move_b.done, 10.0)
    assert p.load_b.command_aborted and p.status.standstill
    return {"p": p, "k_force": k_force, "k_unload": k_unload, "k_back": k_back, "states": states,
            "in_load_at_end": in_load_at_end, "active_at_end": active_at_end}


def test_load_control_reaches_15_kN_within_2_percent_in_0_3_s(press_fit):
    p, k = press_fit["p"], press_fit["k_force"]
    force = p.array("force_N")
    assert p.log["request"][k] == p.lib.SVSDP_REQUEST_FORCE   # issued in the cycle of the rising edge
    assert force[k] < 0.2 * FORCE_N                           # a real step from the approach's preload
    k_settle = k + int(round(0.3 / PERIOD_S))
    assert abs(force[k_settle] - FORCE_N) <= 0.02 * FORCE_N, force[k_settle]
    assert np.all(np.abs(force[k_settle:press_fit["k_unload"]] - FORCE_N) <= 0.02 * FORCE_N)
    assert np.max(force[k:press_fit["k_unload"]]) <= 1.05 * FORCE_N
    assert press_fit["in_load_at_end"] and press_fit["active_at_end"]
    assert set(press_fit["states"]) == {p.lib.SVSDP_MC_STATE_SYNCHRONIZED_MOTION}


def test_load_control_unloads_to_the_new_setpoint(press_fit):
    p = press_fit["p"]
    force = p.array("force_N")
    assert abs(force[press_fit["k_back"] - 1] - 1.0e3) <= 0.02 * FORCE_N


def test_the_switch_to_force_control_has_no_jump(press_fit):
    p, k = press_fit["p"], press_fit["k_force"]
    dx, dwm = no_jump(p, k, 20)
    assert dx <= 5e-6, dx
    assert dwm <= 1.5, dwm


def test_the_move_back_starts_at_the_actual_position_without_a_jump(press_fit):
    """MC_MoveAbsolute out of force control: the position reference starts
    at the measured position, the position does not jump, and the speed
    command's first change is the move's own ramp (its next cycles change it
    as much: about 3.7 rad/s per cycle for this retract at full speed), not
    a step on top of it (a reset integrator would add tens of rad/s)."""
    p, k = press_fit["p"], press_fit["k_back"]
    assert p.log["request"][k] == p.lib.SVSDP_REQUEST_MOVE
    assert p.log["x_ref_m"][k] == pytest.approx(p.log["x_m"][k], abs=1e-6)
    dx, _ = no_jump(p, k, 3)
    assert dx <= 5e-6, dx
    dwm = np.abs(np.diff(p.array("wm_ref_radps")))
    before, first, ramp = np.max(dwm[k - 20:k - 1]), dwm[k - 1], np.max(dwm[k:k + 6])
    assert before <= 1.5, before
    assert first <= 1.25 * ramp and first <= 5.0, (first, ramp)


def test_the_move_back_arrives(press_fit):
    p = press_fit["p"]
    assert p.plant.state.out.x_m == pytest.approx(0.20, abs=5e-3)


# ---- MC_LimitLoad --------------------------------------------------------------

def move_against_the_load(limit_N: float | None):
    """An extending move 0.2 -> 0.5 m while an external load of 7 kN rises
    against it from 0.5 s after the move's start (tests/test_force_control.py's
    profile: 0.4 s up, 0.6 s held, 0.4 s down), with MC_LimitLoad at limit_N
    (None: not enabled)."""
    start_s = [math.inf]

    def load(t_s: float) -> float:
        return 7e3 * float(np.interp(t_s - start_s[0], [0.5, 0.9, 1.5, 1.9], [0.0, 1.0, 1.0, 0.0]))
    p = Program(None, 0.2, 30e5, 40e5, load=load)
    p.power_up()
    if limit_N is not None:
        p.limit.limit_N, p.limit.enable = limit_N, 1
    p.cycle()
    start_s[0] = p.cycles() * PERIOD_S
    p.move_a.position_m, p.move_a.velocity_mps, p.move_a.execute = 0.5, p.v_max, 1
    seen = {"limited": 0, "limited_while_active": 0}

    def watch():
        if p.limit.active:
            seen["limited"] += 1
            if p.move_a.busy and p.move_a.active and not p.move_a.command_aborted:
                seen["limited_while_active"] += 1
    p.run_until(lambda: p.move_a.done, 15.0, watch)
    return p, seen


def test_limit_load_makes_the_move_yield_and_the_move_stays_active_then_done():
    p, seen = move_against_the_load(6.0e3)
    assert seen["limited"] > 500                    # held for most of the 0.6 s plateau and more
    assert seen["limited_while_active"] == seen["limited"]
    assert np.max(p.array("force_N")) <= 6.0e3 + 0.5e3, np.max(p.array("force_N"))
    assert p.move_a.done and not p.limit.active and p.limit.busy
    assert p.plant.state.out.x_m == pytest.approx(0.5, abs=0.5e-3)


def test_without_limit_load_the_same_move_pushes_through():
    """The test above can fail: without the limit the force exceeds 9 kN."""
    p, seen = move_against_the_load(None)
    assert seen["limited"] == 0
    assert np.max(p.array("force_N")) > 9.0e3
