"""The controller's safety functions (lib/include/svsdp/supervisor.h,
controller.h), double and float builds: inputs that are not fresh, the
drive's status, the position cross-check against the pump flow, the drive's
speed against its model, stuck sensors, the stop categories and fault
reactions, and the software end, pressure and speed limits.

Synthetic measurements where the state machine is the point (the reference
fed back as the position, a drive that follows its reference one cycle
late); the plant (closed loop) where physics is: the cross-check, the
pressure limit, the speed limit."""
from __future__ import annotations

import math
import pathlib
import types

import numpy as np
import pytest

from svsdp import config
from svsdp.control import controller as cm
from svsdp.control.lib import REALS
from svsdp.sim.plant import Plant, load_params
from svsdp.sim.run import run_scenario

ROOT = pathlib.Path(__file__).resolve().parents[1]
PLANT_YAML = ROOT / "configs" / "plant.yaml"
CONTROLLER_YAML = ROOT / "configs" / "controller.yaml"
ST = {name: i for i, name in enumerate(cm.STATES)}
RF = {name: i for i, name in enumerate(cm.REFUSALS)}
FT = {name: 1 << i for i, name in enumerate(cm.FAULTS)}
STALE_POSITION, STALE_DRIVE = 4, 1
DRIVE_ENABLED, DRIVE_FAULT = 1, 2
X0, P_OK, DT = 0.3, 35.0e5, 1.0e-3


@pytest.fixture(scope="module")
def plant_params():
    return load_params(PLANT_YAML)


@pytest.fixture(params=REALS)
def real(request):
    return request.param


class Axis:
    """The controller on synthetic measurements: the position follows the
    reference (less `lag`), the measured speed is last cycle's reference."""

    def __init__(self, plant_params, real, overrides=None):
        values = cm.load_config(CONTROLLER_YAML, overrides)
        self.values = values
        self.c = cm.Controller(plant_params, values, real=real)
        self.c.reset(X0)
        self.x, self.pA, self.pB, self.wm = X0, P_OK, P_OK, 0.0
        self.lag = 0.0
        self.follow = True
        self.fields = [n for n, _ in self.c.ffi.typeof("svsdp_controller_outputs_t").fields]

    def step(self, request="none", target=math.nan, *, stale=0, drive_status=None, **once):
        m = dict(x=self.x, pA=self.pA, pB=self.pB, wm=self.wm)
        m.update(once)
        out = self.c.step(m["x"], m["pA"], m["pB"], m["wm"], DT, request, target, stale=stale,
                          drive_status=drive_status)
        snap = types.SimpleNamespace(**{n: getattr(out, n) for n in self.fields})
        if self.follow and math.isfinite(snap.x_ref_m):
            self.x = snap.x_ref_m - self.lag
        self.wm = snap.wm_ref_radps
        return snap

    def run(self, n, **kw):
        for _ in range(n):
            out = self.step(**kw)
        return out

    def tracking(self, target=0.6, cruise=400):
        assert self.step("enable").state == ST["READY"]
        self.run(5)
        assert self.step("move", target).state == ST["TRACKING"]
        return self.run(cruise)

    def fall_behind(self, limit=20000):
        """The position lags ever more (0.1 mm a cycle, a plausible rate)
        until the following error trips; the outputs of that cycle."""
        for _ in range(limit):
            self.lag += 1e-4
            out = self.step()
            if out.faults:
                return out
        raise AssertionError("no fault")

    def assert_safe(self, out):
        assert out.drive_enable == 0 and out.wm_ref_radps == 0.0
        assert out.valve_a_cmd == self.values["supervisor.safe_valve_a_cmd"]
        assert out.valve_b_cmd == self.values["supervisor.safe_valve_b_cmd"]


@pytest.fixture
def axis(plant_params, real):
    # the synthetic loop is no cylinder: the cross-check is tested on the plant below
    return Axis(plant_params, real, {"supervisor.crosscheck_speed_min": 1e9})


# ---- inputs that are not fresh --------------------------------------------

@pytest.mark.parametrize("stale", [1, 2, 4, 7])
def test_enable_is_refused_until_every_input_is_fresh(axis, stale):
    out = axis.step("enable", stale=stale)
    assert cm.REFUSALS[out.refusal] == "INPUTS_NOT_READY" and out.state == ST["DISABLED"]
    axis.assert_safe(out)
    assert out.faults == 0                               # DISABLED latches nothing
    assert axis.step("enable").state == ST["READY"]


def test_a_stale_input_while_enabled_is_a_stop0_fault_in_the_same_cycle(axis):
    axis.tracking()
    out = axis.step(stale=STALE_POSITION)
    assert out.state == ST["FAULT"] and out.faults & FT["STALE_INPUT"]
    axis.assert_safe(out)
    out = axis.step("reset_fault", stale=STALE_POSITION)
    assert cm.REFUSALS[out.refusal] == "INPUTS_NOT_READY"
    assert axis.step("reset_fault").state == ST["DISABLED"]


def test_a_jump_across_a_gap_in_the_inputs_is_no_rate_fault(axis):
    axis.step(stale=7, x=0.0, pA=0.0, pB=0.0)           # nothing arrived yet: the driver's zeros
    out = axis.step("enable")                            # the first fresh sample: 0.3 m at once
    assert out.refusal == RF["NONE"] and out.state == ST["READY"]


# ---- the drive's status ----------------------------------------------------

def test_the_drive_fault_bit_faults_in_the_cycle_it_arrives(axis):
    axis.tracking()
    out = axis.step(drive_status=DRIVE_ENABLED | DRIVE_FAULT)
    assert out.state == ST["FAULT"] and out.faults == FT["DRIVE_FAULT"]
    axis.assert_safe(out)
    assert cm.REFUSALS[axis.step("reset_fault", drive_status=DRIVE_FAULT).refusal] == "FAULT_PRESENT"
    assert axis.step("reset_fault", drive_status=0).state == ST["DISABLED"]
    assert cm.REFUSALS[axis.step("enable", drive_status=DRIVE_FAULT).refusal] == "FAULT_PRESENT"


def test_a_power_stage_that_does_not_report_enabled_in_time_faults(axis):
    timeout = axis.values["supervisor.drive_enable_timeout"]
    assert axis.step("enable", drive_status=0).state == ST["READY"]
    n = 1
    while True:
        out = axis.step(drive_status=0)
        n += 1
        if out.state == ST["FAULT"]:
            break
        assert n * DT < timeout + 5 * DT
    assert out.faults == FT["DRIVE_NOT_READY"] and n * DT == pytest.approx(timeout, abs=3 * DT)
    axis.assert_safe(out)


def test_a_power_stage_that_drops_out_faults_at_once(axis):
    axis.tracking()
    out = axis.step(drive_status=0)
    assert out.state == ST["FAULT"] and out.faults == FT["DRIVE_NOT_READY"]


def test_a_drive_that_does_not_follow_its_reference_faults(axis):
    axis.tracking(cruise=300)
    assert abs(axis.wm) > 2 * axis.values["supervisor.speed_deviation"]   # the reference asks for speed
    t = 0
    while True:
        out = axis.step(wm=0.0)                          # the motor stands (a blocked pump, a broken encoder)
        t += 1
        if out.state == ST["FAULT"]:
            break
        assert t < 200
    assert out.faults & FT["SPEED_DEVIATION"]
    assert t * DT <= axis.values["supervisor.speed_deviation_time"] + 0.03


# ---- stuck sensors -----------------------------------------------------------

def test_a_noisy_sensor_that_goes_bit_identical_is_stuck(plant_params, real):
    a = Axis(plant_params, real, {"supervisor.position_stuck_time": 0.1, "supervisor.crosscheck_speed_min": 1e9})
    a.follow = False
    rng = np.random.default_rng(1)
    assert a.step("enable").state == ST["READY"]
    for _ in range(300):                                 # noise: never stuck
        out = a.step(x=X0 + rng.normal(0.0, 2e-6))
    assert out.state == ST["READY"]
    n = 0
    while out.state != ST["FAULT"]:
        out = a.step(x=X0)
        n += 1
        assert n < 1000
    assert out.faults == FT["SENSOR_STUCK"] and n * DT == pytest.approx(0.1, abs=3 * DT)


def test_stuck_detection_is_off_for_a_noiseless_sensor(axis):
    axis.follow = False
    assert axis.step("enable").state == ST["READY"]
    assert axis.run(2000).state == ST["READY"]            # configs: position_stuck_time 0 (no noise)


# ---- stop categories and fault reactions ----------------------------------

def decelerations(axis, until, limit=20000):
    accels, states = [], []
    for _ in range(limit):
        out = axis.step()
        accels.append(out.a_ref_mps2)
        states.append(out.state)
        if until(out):
            return out, np.array(accels), states
    raise AssertionError(f"not within {limit} cycles: {cm.STATES[out.state]}")


def test_quick_stop_decelerates_with_the_quick_stop_limit_then_disables(axis):
    before = axis.tracking()
    assert before.v_ref_mps > 0.1
    out = axis.step("quick_stop")
    assert out.refusal == RF["NONE"] and out.state == ST["STOPPING"] and out.drive_enable == 1
    out, accels, states = decelerations(axis, lambda o: o.state != ST["STOPPING"])
    assert out.state == ST["DISABLED"]
    axis.assert_safe(out)
    quick = axis.values["limits.quick_stop_deceleration"]
    assert -quick * (1 + 1e-5) <= accels.min() < -axis.values["trajectory.a_max"]  # harder than a normal stop
    assert len(states) * DT < 0.2


def test_stop_decelerates_normally_and_holds_enabled(axis):
    axis.tracking()
    assert axis.step("stop").state == ST["STOPPING"]
    out, accels, _ = decelerations(axis, lambda o: o.state != ST["STOPPING"])
    assert out.state == ST["READY"] and out.drive_enable == 1 and out.faults == 0
    assert accels.min() >= -axis.values["trajectory.a_max"] * (1 + 1e-5)
    x = out.x_ref_m
    assert axis.run(100).x_ref_m == x                    # holds where the stop ended: the move is gone
    assert axis.step("move", 0.2).state == ST["TRACKING"]


def test_a_following_error_reacts_with_stop1_as_configured(axis):
    axis.tracking()
    out = axis.fall_behind()                             # FOLLOWING_ERROR: reaction 1 in configs
    assert out.state == ST["STOPPING"] and out.faults == FT["FOLLOWING_ERROR"] and out.drive_enable == 1
    out, _, _ = decelerations(axis, lambda o: o.state != ST["STOPPING"])
    assert out.state == ST["FAULT"]
    axis.assert_safe(out)


def test_a_stop2_reaction_ends_in_fault_holding_and_resets_to_ready(plant_params, real):
    a = Axis(plant_params, real, {"fault_reaction.following_error": 2, "supervisor.crosscheck_speed_min": 1e9})
    a.tracking()
    assert a.fall_behind().state == ST["STOPPING"]
    out, _, _ = decelerations(a, lambda o: o.state != ST["STOPPING"])
    assert out.state == ST["FAULT"] and out.drive_enable == 1    # holding the position, enabled
    assert cm.REFUSALS[a.step("move", 0.3).refusal] == "IN_FAULT"
    while a.lag > 0.0:                                   # the axis catches up: the error goes away
        a.lag = max(0.0, a.lag - 1e-4)
        out = a.step()
    assert out.state == ST["FAULT"] and out.drive_enable == 1
    out = a.step("reset_fault")
    assert out.refusal == RF["NONE"] and out.state == ST["READY"] and out.faults == 0 and out.drive_enable == 1
    # DISABLE in a holding FAULT: the drive goes off, the fault stays
    a.lag = 0.0
    a.step("move", 0.5)
    a.run(200)
    a.fall_behind()
    decelerations(a, lambda o: o.state != ST["STOPPING"])
    out = a.step("disable")
    assert out.state == ST["FAULT"] and out.faults == FT["FOLLOWING_ERROR"]
    a.assert_safe(out)


def test_a_stop0_fault_during_a_controlled_stop_stops_at_once(axis):
    axis.tracking()
    axis.step("stop")
    axis.run(10)
    out = axis.step(x=math.nan)
    assert out.state == ST["FAULT"] and out.faults & FT["SENSOR_INVALID"]
    axis.assert_safe(out)


@pytest.mark.parametrize("state", ["DISABLED", "READY", "TRACKING", "STOPPING", "FAULT"])
@pytest.mark.parametrize("request_", ["disable", "stop", "quick_stop"])
def test_a_stop_is_never_refused(axis, state, request_):
    if state != "DISABLED":
        axis.tracking()
    if state == "READY":
        axis.step("stop")
        decelerations(axis, lambda o: o.state == ST["READY"])
    if state == "STOPPING":
        axis.step("stop")
    if state == "FAULT":
        axis.step(x=math.nan)
    out = axis.step(request_)
    assert out.refusal == RF["NONE"]


def test_fault_reactions_that_leave_nothing_to_decelerate_with_must_be_stop0():
    for name in ("stale_input", "position_frozen", "drive_fault", "sensor_invalid"):
        with pytest.raises(config.ConfigError) as info:
            cm.load_config(CONTROLLER_YAML, {f"fault_reaction.{name}": 1})
        assert info.value.key == f"fault_reaction.{name}" and "STOP 0" in info.value.reason
    with pytest.raises(config.ConfigError, match=r"value 3: expected an integer in \[0, 2\]"):
        cm.load_config(CONTROLLER_YAML, {"fault_reaction.following_error": 3})


# ---- limits ------------------------------------------------------------------

@pytest.mark.parametrize("target", [0.0, 0.019, 0.681, 0.7])
def test_moves_beyond_the_software_end_limits_are_refused(axis, target):
    axis.step("enable")
    out = axis.step("move", target)
    assert cm.REFUSALS[out.refusal] == "TARGET_BEYOND_LIMIT" and out.state == ST["READY"]


def test_enable_outside_the_end_limits_holds_where_the_piston_is(plant_params, real):
    a = Axis(plant_params, real, {"supervisor.crosscheck_speed_min": 1e9})
    a.follow = False
    a.x = 0.005                                          # parked below the 0.02 m limit
    out = a.step("enable")
    assert out.state == ST["READY"] and out.x_ref_m == pytest.approx(0.005, abs=1e-9)   # no pull to 0.02 m
    assert a.run(50).x_ref_m == pytest.approx(0.005, abs=1e-9)
    assert a.step("move", 0.1).state == ST["TRACKING"]   # back inside is allowed


def test_a_trajectory_stops_inside_the_end_limits(axis):
    axis.step("enable")
    axis.step("move", 0.68)
    refs = [axis.step().x_ref_m for _ in range(8000)]
    assert max(refs) <= np.float32(0.68) if axis.c.real == "float" else max(refs) <= 0.68


def push_into_an_obstacle(pressure_limit_Pa=None):
    """A move to 0.655 m on a plant whose stroke ends at 0.65 m: its end stop
    is a stiff obstacle 5 mm short of the target (inside the following-error
    window) that the controller (designed on the nominal 0.7 m
    cylinder) drives into. Returns the plant and controller logs."""
    nominal = load_params(PLANT_YAML)
    plant = Plant({**nominal, "cylinder.stroke": 0.65})
    ctrl = cm.Controller(nominal, cm.load_config(CONTROLLER_YAML))
    if pressure_limit_Pa is not None:
        ctrl.params.pressure_limit_Pa = pressure_limit_Pa
    plant.reset(0.5, 30.0e5, 35.0e5)
    ctrl.reset(0.5)
    rows, request = [], "enable"
    for k in range(4000):
        m = plant.state.out
        status = (1 if ctrl.outputs.drive_enable else 0) | (4 if m.drive_limited else 0)
        out = ctrl.step(m.x_m, m.pA_Pa, m.pB_Pa, m.wm_radps, 1e-3, request,
                        0.655 if request == "move" else math.nan, drive_status=status)
        request = "move" if out.state == ST["READY"] and k < 100 and request == "none" else "none"
        rows.append((m.x_m, m.pA_Pa, m.q_rva_m3ps, out.flags, out.state, out.faults))
        plant.advance(out.wm_ref_radps if out.drive_enable else 0.0, out.valve_a_cmd, out.valve_b_cmd, 0.0, 4)
    return np.array(rows)


# The bench's drive reaches its torque limit near 203 bar (this test, without
# a pressure limit): below the 250 bar relief. The limit is set to 150 bar
# here to see it act; configs/controller.yaml has 220 bar.
TEST_LIMIT_PA = 150e5


def test_the_pressure_limit_yields_at_an_obstacle():
    rows = push_into_an_obstacle(TEST_LIMIT_PA)
    x, pA, relief, flags, state, faults = rows.T
    assert 0.649 < x.max() <= 0.651                      # it reached the obstacle (the stop gives 0.5 mm) ...
    assert np.all(pA <= TEST_LIMIT_PA + 5e5), pA.max() / 1e5   # ... and pressed no harder than the limit
    assert pA.max() > TEST_LIMIT_PA - 10e5               # (it did press)
    assert relief.max() == 0.0
    assert np.any(flags.astype(int) & 16)                # SVSDP_FLAG_PRESSURE_LIMITED
    assert faults.max() == 0                             # yielding is no fault (the following error waits)


def test_without_the_pressure_limit_the_obstacle_takes_the_drives_full_pressure():
    """The same push with the limit out of the way: the test above can fail;
    and no monitor calls an obstacle a frozen sensor."""
    rows = push_into_an_obstacle(pressure_limit_Pa=1e9)
    assert rows[:, 1].max() > TEST_LIMIT_PA + 30e5
    assert rows[:, 5].max() == 0


def test_the_speed_reference_stays_within_the_drive_speed_limit(plant_params):
    run = run_scenario("fig9-tracking", {"controller": {"trajectory.v_max": 0.4, "trajectory.a_max": 2.0}})
    ctrl = run.result["controller"]
    limit = plant_params["drive.speed_limit"]
    assert np.max(np.abs(ctrl["wm_ref_radps"])) <= limit * (1 + 1e-9)
    assert np.any(ctrl["flags"] & 2)                     # SVSDP_FLAG_SATURATED: it was asked for more


# ---- the position cross-check on the plant ---------------------------------

def frozen_run(freeze_after_s=None, target=0.6):
    """fig. 9's first move on the plant (enable at 0.05 m, move when READY);
    from freeze_after_s after the move's start the controller sees the
    position of that moment. Returns (time of the first fault after the
    freeze, or None; the last outputs)."""
    plant_params = load_params(PLANT_YAML)
    plant, ctrl = Plant(plant_params), cm.Controller(plant_params, cm.load_config(CONTROLLER_YAML))
    plant.reset(0.05, 17.3e5, 25.0e5)
    ctrl.reset(0.05)
    frozen, moved, request, freeze_at_s = None, False, "enable", math.inf
    for k in range(10000):
        t = k * 1e-3
        m = plant.state.out
        x = m.x_m
        if freeze_after_s is not None and t >= freeze_at_s:
            frozen = x if frozen is None else frozen
            x = frozen
        out = ctrl.step(x, m.pA_Pa, m.pB_Pa, m.wm_radps, 1e-3, request, target if request == "move" else math.nan)
        request = "none"
        if out.state == ST["READY"] and not moved:
            request, moved = "move", True
            freeze_at_s = t + 1e-3 + (freeze_after_s or 0.0)
        if out.state == ST["FAULT"]:
            return t - freeze_at_s, out
        plant.advance(out.wm_ref_radps if out.drive_enable else 0.0, out.valve_a_cmd, out.valve_b_cmd, 0.0, 4)
    return None, out


def test_the_position_cross_check_stays_quiet_on_a_healthy_move():
    t, out = frozen_run()
    assert t is None and out.faults == 0


@pytest.mark.parametrize("freeze_after_s", [0.2, 1.5])   # accelerating, cruising
def test_a_frozen_position_is_caught_by_the_cross_check_within_50_ms(freeze_after_s):
    t, out = frozen_run(freeze_after_s)
    assert t is not None, "no fault"
    assert out.faults == FT["POSITION_FROZEN"], cm.fault_names(out.faults)
    assert 0.0 <= t <= 0.05, t


LATE = 20   # cycles: the 20 ms jumps at 0.125 m/s exceed position_rate_max (2 m/s) per cycle


def late_position_run(marked: bool):
    """fig. 9's first move with a position refreshed only every LATE-th
    cycle, held in between (marked as the runtime marks it, or not); the
    last outputs and the plant's final position."""
    plant_params = load_params(PLANT_YAML)
    plant, ctrl = Plant(plant_params), cm.Controller(plant_params, cm.load_config(CONTROLLER_YAML))
    plant.reset(0.05, 17.3e5, 25.0e5)
    ctrl.reset(0.05)
    request, moved, x_held = "enable", False, 0.05
    for k in range(9000):
        m = plant.state.out
        fresh = k % LATE == 0
        x_held = m.x_m if fresh else x_held
        out = ctrl.step(x_held, m.pA_Pa, m.pB_Pa, m.wm_radps, 1e-3, request,
                        0.6 if request == "move" else math.nan,
                        held=STALE_POSITION if marked and not fresh else 0)
        request = "none"
        if out.state == ST["READY"] and not moved:
            request, moved = "move", True
        if out.faults:
            break
        plant.advance(out.wm_ref_radps if out.drive_enable else 0.0, out.valve_a_cmd, out.valve_b_cmd, 0.0, 4)
    return out, plant.state.out.x_m


def test_late_frames_within_the_timeout_trip_no_rate_or_cross_check():
    """Marked held, the rate check measures over the time since the last
    refresh and the cross-check compares fresh positions only."""
    out, x = late_position_run(marked=True)
    assert out.faults == 0, cm.fault_names(out.faults)
    assert abs(x - 0.6) < 2e-3


def test_without_the_held_bits_the_same_late_frames_look_like_a_fault():
    """The test above can fail: unmarked, the jumps are faults."""
    out, _x = late_position_run(marked=False)
    assert out.faults & (FT["POSITION_FROZEN"] | FT["POSITION_RATE"]), cm.fault_names(out.faults)
