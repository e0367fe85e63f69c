"""The composed controller's state machine, refusals and fault handling
(lib/include/svsdp/supervisor.h, controller.h) through cffi, double and
float builds, with gains from the design function.

No plant: the measurements are constant plausible values (x = 0.3 m,
pA = pB = 35 bar, so PRESSURIZING -> READY at once) or, while a move runs,
the previous cycle's reference fed back as the measured position."""
from __future__ import annotations

import math
import pathlib
import types

import numpy as np
import pytest

from svsdp.control import controller as cm
from svsdp.control.lib import REALS
from svsdp.sim.plant import load_params
from synthetic import QUIET_MONITORS

ROOT = pathlib.Path(__file__).resolve().parents[1]
PLANT_YAML = ROOT / "configs" / "plant.yaml"
CONTROLLER_YAML = ROOT / "configs" / "controller.yaml"

ST = {name: i for i, name in enumerate(cm.STATES)}
RF = {name: i for i, name in enumerate(cm.REFUSALS)}
FT = {name: 1 << i for i, name in enumerate(cm.FAULTS)}
REQUESTS = ["enable", "disable", "move", "hold", "resume", "reset_fault", "stop", "quick_stop"]
STOPS = {"disable", "stop", "quick_stop"}   # never refused (tests/test_safety.py has what each does)

X0 = 0.3          # m
P_OK = 35.0e5     # Pa, above pset (30 bar)
P_LOW = 20.0e5    # Pa, below pset
DT = 1.0e-3       # s
TARGET = 0.6      # m, a valid MOVE target


@pytest.fixture(scope="module")
def plant_params():
    return load_params(PLANT_YAML)


# Synthetic measurements (synthetic.py); every fault reacts with STOP 0 here:
# the STOP 1 and STOP 2 reactions are tests/test_safety.py's.
STOP0_EVERYWHERE = {key: 0 for key in cm.FAULT_REACTIONS}


@pytest.fixture(scope="module")
def cv():
    return cm.load_config(CONTROLLER_YAML, QUIET_MONITORS | STOP0_EVERYWHERE)


@pytest.fixture(params=REALS)
def real(request):
    return request.param


@pytest.fixture
def d(plant_params, cv, real):
    ctrl = cm.Controller(plant_params, cv, real=real)
    ctrl.reset(X0)
    return Drive(ctrl, cv)


class Drive:
    """The controller with held measurements; step() returns a copy of the outputs."""

    def __init__(self, ctrl, cv):
        self.c = ctrl
        self.ffi, self.lib = ctrl.ffi, ctrl.lib
        self.real = ctrl.real
        self.x, self.pA, self.pB, self.wm, self.dt, self.ext = X0, P_OK, P_OK, 0.0, DT, 0
        self.follow = False       # feed back the last reference as the measured position
        self.lag = 0.0            # measured = reference - lag while following
        self.safe_a = self.r(cv["supervisor.safe_valve_a_cmd"])
        self.safe_b = self.r(cv["supervisor.safe_valve_b_cmd"])
        self.fields = [name for name, _ in self.ffi.typeof("svsdp_controller_outputs_t").fields]
        self.real_fields = [name for name, f in self.ffi.typeof("svsdp_controller_outputs_t").fields
                            if f.type.cname in ("float", "double")]
        self.last = None

    def r(self, v):
        """v in the build's real type."""
        return float(np.float32(v)) if self.real == "float" else float(v)

    def snapshot(self, out):
        return types.SimpleNamespace(**{name: getattr(out, name) for name in self.fields})

    def step(self, request="none", target=math.nan, **once):
        """One cycle with the held measurements, overridden by `once`
        (x, pA, pB, wm, dt, ext) for this cycle only."""
        m = dict(x=self.x, pA=self.pA, pB=self.pB, wm=self.wm, dt=self.dt, ext=self.ext)
        m.update(once)
        out = self.c.step(m["x"], m["pA"], m["pB"], m["wm"], m["dt"], request=request, target_m=target,
                          external_faults=m["ext"])
        self.last = self.snapshot(out)
        if self.follow and math.isfinite(self.last.x_ref_m):
            self.x = self.last.x_ref_m - self.lag
        return self.last

    def raw_step(self, request_code, target=math.nan):
        """One cycle with a raw request integer written into the inputs."""
        i = self.c.inputs
        i.x_m, i.pA_Pa, i.pB_Pa, i.wm_radps, i.dt_s = self.x, self.pA, self.pB, self.wm, self.dt
        i.request = request_code
        i.target_m = target
        i.external_faults = self.ext
        self.lib.svsdp_controller_step(self.c.params, self.c.state, i, self.c.outputs)
        self.last = self.snapshot(self.c.outputs)
        return self.last

    def run(self, n, **kw):
        for _ in range(n):
            out = self.step(**kw)
        return out

    def traj_moving(self):
        return bool(self.c.state.trajectory.moving)

    def integral(self):
        return float(self.c.state.motion.pi.integral)

    # ---- the states ---------------------------------------------------
    def to(self, state):
        """Drive from DISABLED (after reset) into `state`; returns the last outputs."""
        if state == "DISABLED":
            return self.step()
        if state == "PRESSURIZING":
            self.pA = self.pB = P_LOW
            out = self.step("enable")
            assert out.state == ST["PRESSURIZING"], cm.STATES[out.state]
            return self.run(5)
        if state == "READY":
            out = self.step("enable")
            assert out.state == ST["READY"], cm.STATES[out.state]
            return self.run(5)
        if state == "TRACKING":
            self.to("READY")
            self.follow = True
            out = self.step("move", TARGET)
            assert out.refusal == RF["NONE"] and out.state == ST["TRACKING"]
            return self.run(300)  # cruising
        if state == "HOLD":
            self.to("TRACKING")
            out = self.step("hold")
            assert out.refusal == RF["NONE"] and out.state == ST["HOLD"]
            return self.settle()
        if state.startswith("FAULT"):
            # FAULT, or FAULT_FROM_<state>: an external fault in that state
            source = state[len("FAULT_FROM_"):] if state.startswith("FAULT_FROM_") else "READY"
            if source == "HOLD_STOPPING":
                self.to("TRACKING")
                assert self.step("hold").state == ST["HOLD"]
                assert self.traj_moving()
            else:
                self.to(source)
            out = self.step(ext=FT["EXTERNAL"])
            assert out.state == ST["FAULT"], cm.STATES[out.state]
            return self.run(3)
        raise ValueError(state)

    def settle(self, max_cycles=5000):
        """Step until the trajectory (a move or a stop) is at rest."""
        for _ in range(max_cycles):
            self.step()
            if not self.traj_moving():
                return self.run(3)
        raise AssertionError("the trajectory did not come to rest")

    # ---- checks -------------------------------------------------------
    def assert_finite(self, out):
        bad = {n: getattr(out, n) for n in self.real_fields if not math.isfinite(getattr(out, n))}
        assert not bad, f"non-finite outputs: {bad}"

    def assert_safe(self, out, state="FAULT"):
        assert cm.STATES[out.state] == state
        assert out.wm_ref_radps == 0.0
        assert out.valve_a_cmd == self.safe_a
        assert out.valve_b_cmd == self.safe_b
        self.assert_finite(out)


ALL_STATES = ["DISABLED", "PRESSURIZING", "READY", "TRACKING", "HOLD", "FAULT"]
ENABLED_STATES = ["PRESSURIZING", "READY", "TRACKING", "HOLD"]
ALLOWED = {
    "DISABLED": {"enable"} | STOPS,
    "PRESSURIZING": STOPS,
    "READY": {"move", "hold"} | STOPS,
    "TRACKING": {"hold"} | STOPS,
    "HOLD": {"resume"} | STOPS,
    "FAULT": {"reset_fault"} | STOPS,
}
# FAULT reached from several states: the refusals must not depend on the way in
FAULT_VARIANTS = ["FAULT", "FAULT_FROM_PRESSURIZING", "FAULT_FROM_TRACKING", "FAULT_FROM_HOLD",
                  "FAULT_FROM_HOLD_STOPPING"]


# ---------------------------------------------------------------------------
# transitions
# ---------------------------------------------------------------------------

def test_starts_disabled_with_safe_outputs(d):
    out = d.step()
    d.assert_safe(out, "DISABLED")
    assert out.faults == 0 and out.refusal == RF["NONE"]


def test_enable_with_pressure_goes_ready_in_the_same_cycle(d):
    out = d.step("enable")
    assert out.refusal == RF["NONE"]
    assert out.state == ST["READY"]
    d.assert_finite(out)
    # READY holds the measured position
    out = d.run(50)
    assert out.state == ST["READY"]
    assert out.x_ref_m == pytest.approx(X0, abs=1e-7)
    assert out.faults == 0


def test_enable_without_pressure_pressurizes_until_both_chambers_reach_pset(d):
    d.pA = d.pB = P_LOW
    out = d.step("enable")
    assert out.refusal == RF["NONE"] and out.state == ST["PRESSURIZING"]
    for _ in range(200):
        out = d.step()
        assert out.state == ST["PRESSURIZING"]
        d.assert_finite(out)
    # one chamber at pressure is not enough
    d.pA = P_OK
    assert d.run(20).state == ST["PRESSURIZING"]
    d.pA, d.pB = P_LOW, P_OK
    assert d.run(20).state == ST["PRESSURIZING"]
    # both at pset: the strokes end with a last one back to the centre (the
    # position at ENABLE); READY there, at rest, holding the measured position
    d.pA = d.pB = 30.0e5
    refs = []
    for _ in range(int(2.0 / DT)):
        out = d.step()
        refs.append(out.x_ref_m)
        if out.state != ST["PRESSURIZING"]:
            break
    assert out.state == ST["READY"]
    assert refs[-2] == pytest.approx(d.r(X0), abs=1e-7)     # the last stroke ended at the centre
    assert out.x_ref_m == pytest.approx(d.r(X0), abs=1e-7)
    assert out.faults == 0


def test_pset_reached_once_is_enough_for_ready(d):
    """A dip below pset after both chambers reached it (the pressure
    transient of the last stroke's stop) does not start the strokes again."""
    d.to("PRESSURIZING")
    d.pA = d.pB = 30.0e5
    d.step()
    d.pA = 29.0e5
    out = d.step()
    for _ in range(int(2.0 / DT)):
        if out.state != ST["PRESSURIZING"]:
            break
        out = d.step()
    assert out.state == ST["READY"]


def _strokes(d, seconds):
    refs, speeds = [], []
    for _ in range(int(seconds / DT)):
        out = d.step()
        refs.append(out.x_ref_m)
        speeds.append(abs(out.v_ref_mps))
    return np.array(refs), np.array(speeds)


def test_pressurizing_strokes_about_the_enable_position(d, cv):
    d.to("PRESSURIZING")
    refs, speeds = _strokes(d, 1.5 * cv["supervisor.pressurize_period"])
    amp = cv["supervisor.pressurize_dither"]
    assert refs.max() - X0 == pytest.approx(amp, rel=0.02)
    assert X0 - refs.min() == pytest.approx(amp, rel=0.02)
    # rest-to-rest strokes at 4 amplitude / period: the velocity is fed forward
    assert speeds.max() == pytest.approx(4 * amp / cv["supervisor.pressurize_period"], rel=0.02)


def test_pressurizing_strokes_grow_while_the_pressure_does_not_rise(d, cv):
    """No progress (the pressures held below pset): the first two pairs of
    strokes at the first amplitude (the second pair is the first compared),
    then the amplitude doubles every pair, up to pressurize_dither_max."""
    d.to("PRESSURIZING")
    amp0, amp_max = cv["supervisor.pressurize_dither"], cv["supervisor.pressurize_dither_max"]
    refs, speeds = _strokes(d, 20 * cv["supervisor.pressurize_period"])
    offset = refs - X0
    # the stroke ends: where the reference comes to rest away from the centre
    ends = [offset[k] for k in range(1, len(refs) - 1)
            if speeds[k] == 0.0 and speeds[k - 1] > 0.0 and abs(offset[k]) > 1e-6]
    expected = [amp0, amp0, amp0, amp0, 2 * amp0, 2 * amp0, 4 * amp0, 4 * amp0]
    expected += [min(8 * amp0, amp_max)] * (len(ends) - len(expected))
    assert len(ends) >= 12
    np.testing.assert_allclose(np.abs(ends), expected, rtol=0, atol=1e-6)   # float: 3e-8 m steps here
    assert np.all(np.sign(ends[1:]) == -np.sign(ends[:-1]))    # alternating sides
    assert amp_max < 8 * amp0     # the test shows the cap


def test_pressurizing_strokes_keep_their_amplitude_while_the_pressure_rises(d, cv):
    """Progress (the deficit falls by more than half per two strokes):
    the amplitude stays at its first value."""
    d.to("PRESSURIZING")
    amp0, period = cv["supervisor.pressurize_dither"], cv["supervisor.pressurize_period"]
    refs = []
    deficit = 25.0e5
    for _ in range(int(6 * period / DT)):
        deficit *= 0.999          # -63 % per second: more than half per two strokes (about 1 s)
        d.pA = d.pB = 30.0e5 - deficit
        refs.append(d.step().x_ref_m)
    refs = np.array(refs)
    assert refs.max() - X0 == pytest.approx(amp0, rel=0.02)
    assert X0 - refs.min() == pytest.approx(amp0, rel=0.02)


@pytest.mark.parametrize("state, req, after", [
    ("DISABLED", "enable", "READY"),
    ("DISABLED", "disable", "DISABLED"),
    ("PRESSURIZING", "disable", "DISABLED"),
    ("READY", "disable", "DISABLED"),
    ("READY", "move", "TRACKING"),
    ("READY", "hold", "HOLD"),
    ("TRACKING", "disable", "DISABLED"),
    ("TRACKING", "hold", "HOLD"),
    ("HOLD", "disable", "DISABLED"),
    ("HOLD", "resume", "TRACKING"),
    ("FAULT", "reset_fault", "DISABLED"),
])
def test_accepted_request_changes_the_state_in_the_same_cycle(d, state, req, after):
    d.to(state)
    out = d.step(req, TARGET if req == "move" else math.nan)
    assert out.refusal == RF["NONE"]
    assert cm.STATES[out.state] == after
    if after == "DISABLED":
        d.assert_safe(out, "DISABLED")
        assert out.faults == 0
        assert d.run(10).state == ST["DISABLED"]
    else:
        d.assert_finite(out)
    # the refusal is this cycle's only
    assert d.step().refusal == RF["NONE"]


def test_move_finishes_to_ready_at_the_target(d):
    d.to("READY")
    d.follow = True
    out = d.step("move", TARGET)
    assert out.state == ST["TRACKING"]
    refs = [out.x_ref_m]
    for k in range(5000):
        out = d.step()
        if out.state != ST["TRACKING"]:
            break
        refs.append(out.x_ref_m)
    assert out.state == ST["READY"], cm.STATES[out.state]
    assert out.faults == 0
    # it took at least distance / v_max and went monotonically to the target
    assert k * DT > (TARGET - X0) / 0.125
    assert np.all(np.diff(refs) >= -1e-6)
    assert max(refs) <= TARGET + 1e-6
    assert out.x_ref_m == pytest.approx(TARGET, abs=1e-6)
    assert out.v_ref_mps == pytest.approx(0.0, abs=1e-9)
    # and stays there, READY
    out = d.run(100)
    assert out.state == ST["READY"]
    assert out.x_ref_m == pytest.approx(TARGET, abs=1e-6)


def test_move_back_and_to_the_target_limits(d):
    d.to("READY")
    d.follow = True
    sup = d.c.params.supervisor
    for target in (sup.target_min_m, sup.target_max_m, 0.1):   # the allowed ends: stroke -+ end margin
        out = d.step("move", target)
        assert out.refusal == RF["NONE"] and out.state == ST["TRACKING"]
        for _ in range(10000):
            out = d.step()
            if out.state != ST["TRACKING"]:
                break
        assert out.state == ST["READY"]
        assert out.x_ref_m == pytest.approx(target, abs=1e-6)


def test_move_to_the_present_position_finishes_at_once(d):
    d.to("READY")
    d.follow = True
    out = d.step("move", d.r(X0))
    assert out.refusal == RF["NONE"]
    out = d.run(3)
    assert out.state == ST["READY"]


def test_hold_stops_before_the_target_and_resume_completes_it(d, cv):
    d.to("READY")
    d.follow = True
    assert d.step("move", TARGET).state == ST["TRACKING"]
    out = d.run(800)
    x_hold = out.x_ref_m
    assert X0 + 0.05 < x_hold < TARGET - 0.1 and out.v_ref_mps > 0.1
    out = d.step("hold")
    assert out.refusal == RF["NONE"] and out.state == ST["HOLD"]
    refs, vels = [x_hold], [out.v_ref_mps]
    for _ in range(3000):
        out = d.step()
        assert out.state == ST["HOLD"]
        refs.append(out.x_ref_m)
        vels.append(out.v_ref_mps)
        if not d.traj_moving():
            break
    # a jerk-limited stop, not a jump to rest
    assert np.max(np.abs(np.diff(vels))) / DT <= 1.02 * cv["trajectory.a_max"]
    out = d.run(200)
    assert out.state == ST["HOLD"]            # a finished stop does not end the HOLD
    assert out.v_ref_mps == 0.0
    x_stop = out.x_ref_m
    assert d.run(100).x_ref_m == x_stop       # at rest
    assert x_hold < x_stop < TARGET - 0.05    # came to rest before the target
    assert np.all(np.diff(refs) >= -1e-6)     # no reversal while stopping
    out = d.step("resume")
    assert out.refusal == RF["NONE"] and out.state == ST["TRACKING"]
    for _ in range(5000):
        out = d.step()
        if out.state != ST["TRACKING"]:
            break
    assert out.state == ST["READY"]
    assert out.x_ref_m == pytest.approx(TARGET, abs=1e-6)
    assert out.faults == 0


def test_hold_at_standstill_keeps_the_position_and_resume_returns_to_ready(d):
    """A load hold from READY (the paper's fig. 10 hold): the reference
    stays where it was, and RESUME has no move to finish: READY again."""
    d.to("READY")
    x_rest = d.step().x_ref_m
    out = d.step("hold")
    assert out.refusal == RF["NONE"] and out.state == ST["HOLD"]
    out = d.run(500)
    assert out.state == ST["HOLD"] and out.x_ref_m == x_rest and out.v_ref_mps == 0.0
    out = d.step("resume")
    assert out.refusal == RF["NONE"]
    out = d.run(5)
    assert out.state == ST["READY"] and out.x_ref_m == x_rest


def test_position_integrator_survives_hold_and_resume(d):
    d.to("READY")
    d.follow = True
    d.lag = 1.0e-3  # a constant 1 mm lag: the integrator builds up (below the following-error limit)
    assert d.step("move", TARGET).state == ST["TRACKING"]
    d.run(600)

    def across(request, expect_state):
        before = d.integral()
        out = d.step(request)
        after = d.integral()
        assert out.refusal == RF["NONE"] and cm.STATES[out.state] == expect_state
        assert before > 0.0, "the lag should have charged the integrator"
        assert after != 0.0, f"{request} zeroed the position integrator"
        assert after == pytest.approx(before, rel=0.05), f"{request} changed the integrator {before} -> {after}"
        return out

    across("hold", "HOLD")
    d.settle()
    d.run(100)
    across("resume", "TRACKING")
    # and across the end of the move (TRACKING -> READY)
    for _ in range(5000):
        before = d.integral()
        out = d.step()
        if out.state != ST["TRACKING"]:
            break
    assert out.state == ST["READY"]
    assert d.integral() == pytest.approx(before, rel=0.05) and d.integral() != 0.0


@pytest.mark.parametrize("state", ENABLED_STATES)
def test_disable_from_every_enabled_state_is_safe_in_the_same_cycle(d, state):
    d.to(state)
    out = d.step("disable")
    assert out.refusal == RF["NONE"]
    d.assert_safe(out, "DISABLED")
    # and it can be enabled again
    d.follow = False
    d.pA = d.pB = P_OK
    out = d.step("enable")
    assert out.refusal == RF["NONE"] and out.state == ST["READY"]


# ---------------------------------------------------------------------------
# refusals
# ---------------------------------------------------------------------------

REFUSED = [(s, r) for s in ALL_STATES for r in REQUESTS if r not in ALLOWED[s]]


@pytest.mark.parametrize("state, req", REFUSED)
def test_request_not_allowed_in_the_state_is_refused(d, state, req):
    before = d.to(state)
    out = d.step(req, TARGET if req == "move" else math.nan)
    want = "IN_FAULT" if state == "FAULT" else "NOT_IN_THIS_STATE"
    assert cm.REFUSALS[out.refusal] == want
    assert cm.STATES[out.state] == state            # nothing changed
    assert out.faults == before.faults
    d.assert_finite(out)
    if state == "FAULT":
        d.assert_safe(out)
    assert d.step().refusal == RF["NONE"]


@pytest.mark.parametrize("state", FAULT_VARIANTS)
@pytest.mark.parametrize("req", ["enable", "move", "hold", "resume"])
def test_every_request_but_reset_is_refused_in_fault_whatever_the_way_in(d, state, req):
    # supervisor.h: IN_FAULT for any request but RESET_FAULT and the stops while in FAULT. A fault
    # that interrupts a move or a stop leaves the trajectory "moving"; MOVE and
    # RESUME must still be answered IN_FAULT, not NOT_IN_THIS_STATE.
    before = d.to(state)
    out = d.step(req, TARGET if req == "move" else math.nan)
    assert cm.REFUSALS[out.refusal] == "IN_FAULT"
    d.assert_safe(out)
    assert out.faults == before.faults


@pytest.mark.parametrize("state", ALL_STATES)
def test_no_request_is_no_refusal(d, state):
    d.to(state)
    out = d.step("none")
    assert out.refusal == RF["NONE"]


@pytest.mark.parametrize("target", [math.nan, math.inf, -math.inf, 0.019, 0.681, 0.0, 0.7, -1.0, 1.0e30])
def test_move_with_an_invalid_target_is_refused(d, target):
    d.to("READY")
    out = d.step("move", target)
    # outside the software end limits [end_margin, stroke - end_margin] = [0.02, 0.68] m
    assert cm.REFUSALS[out.refusal] == ("TARGET_INVALID" if not math.isfinite(target) else "TARGET_BEYOND_LIMIT")
    assert out.state == ST["READY"]
    d.assert_finite(out)
    assert not d.traj_moving()
    assert d.run(5).x_ref_m == pytest.approx(d.r(X0), abs=1e-7)


@pytest.mark.parametrize("state", ALL_STATES)
@pytest.mark.parametrize("code", [len(cm.REQUESTS), 100, 65535])  # the first code past the last request
def test_unknown_request_code_is_refused(d, state, code):
    before = d.to(state)
    out = d.raw_step(code, TARGET)
    assert cm.REFUSALS[out.refusal] == "UNKNOWN_REQUEST"
    assert cm.STATES[out.state] == state
    assert out.faults == before.faults
    d.assert_finite(out)


@pytest.mark.parametrize("condition", ["external", "x_nan", "pA_range", "pB_range", "wm_range"])
def test_enable_with_a_fault_present_is_refused(d, condition):
    d.step()
    bad = {"external": dict(ext=FT["EXTERNAL"]), "x_nan": dict(x=math.nan), "pA_range": dict(pA=301.0e5),
           "pB_range": dict(pB=-2.0e5), "wm_range": dict(wm=400.0)}[condition]
    for k, v in bad.items():
        setattr(d, k, v)
    for _ in range(3):
        out = d.step("enable")
        assert cm.REFUSALS[out.refusal] == "FAULT_PRESENT"
        d.assert_safe(out, "DISABLED")
    # once the condition is gone
    d.x, d.pA, d.pB, d.wm, d.ext = X0, P_OK, P_OK, 0.0, 0
    d.run(3)
    out = d.step("enable")
    assert out.refusal == RF["NONE"] and out.state == ST["READY"]


# ---------------------------------------------------------------------------
# faults
# ---------------------------------------------------------------------------

def provoke(d, fault, state):
    """Make the fault condition appear; returns the outputs of the cycle it
    appears in. The measurements are left at the faulty values."""
    if fault == "SENSOR_INVALID":
        d.x = math.nan
        return d.step()
    if fault == "POSITION_RANGE":
        d.x, d.dt = 0.75, 0.5  # a slow sample: no rate fault
        return d.step()
    if fault == "PRESSURE_RANGE":
        p = d.pA
        while p + 40.0e5 <= 300.0e5:  # 40 bar per cycle: below the rate limit
            p += 40.0e5
            d.pA = p
            out = d.step()
            assert cm.STATES[out.state] != "FAULT", cm.fault_names(out.faults)
        d.pA = p + 30.0e5
        return d.step()
    if fault == "SPEED_RANGE":
        d.wm = -400.0
        return d.step()
    if fault == "POSITION_RATE":
        d.follow = False
        d.x = d.x + 3.0e-3  # 3 m/s
        return d.step()
    if fault == "PRESSURE_RATE":
        d.pB = d.pB + 60.0e5  # 60 bar in 1 ms
        return d.step()
    if fault == "FOLLOWING_ERROR":
        # walk away from the reference at 1.5 mm per cycle (below the rate
        # limit): 9 mm is tolerated, 10.5 mm (k = 7) is not
        d.follow = False
        ref = d.last.x_ref_m
        for k in range(1, 8):
            d.x = ref - 1.5e-3 * k
            out = d.step()
            if k == 7:
                return out
            assert cm.STATES[out.state] == state, (k, cm.fault_names(out.faults))
            ref = out.x_ref_m
        raise AssertionError("unreachable")
    if fault == "EXTERNAL":
        d.ext = FT["EXTERNAL"]
        return d.step()
    raise ValueError(fault)


def clear(d):
    """Plausible measurements again (the way back may add a rate fault)."""
    d.follow = False
    d.x, d.pA, d.pB, d.wm, d.ext, d.dt = X0, P_OK, P_OK, 0.0, 0, DT


PROVOKABLE = ["SENSOR_INVALID", "POSITION_RANGE", "PRESSURE_RANGE", "SPEED_RANGE", "POSITION_RATE",
              "PRESSURE_RATE", "FOLLOWING_ERROR", "EXTERNAL"]


# (no following-error check while pressurizing: the dither moves the reference)
FAULT_CASES = [(f, s) for f in PROVOKABLE for s in ENABLED_STATES
               if not (f == "FOLLOWING_ERROR" and s == "PRESSURIZING")]


@pytest.mark.parametrize("fault, state", FAULT_CASES)
def test_fault_is_safe_in_the_same_cycle_latched_until_reset(d, fault, state):
    d.to(state)
    out = provoke(d, fault, state)
    assert out.faults & FT[fault], cm.fault_names(out.faults)
    d.assert_safe(out)
    # latched after the condition is gone
    clear(d)
    for _ in range(50):
        out = d.step()
        d.assert_safe(out)
        assert out.faults & FT[fault]
    out = d.step("reset_fault")
    assert out.refusal == RF["NONE"]
    d.assert_safe(out, "DISABLED")
    assert out.faults == 0
    out = d.run(5)
    d.assert_safe(out, "DISABLED")
    # a new start works
    out = d.step("enable")
    assert out.refusal == RF["NONE"] and out.state == ST["READY"]
    assert d.run(20).state == ST["READY"]


@pytest.mark.parametrize("field", ["x", "pA", "pB", "wm"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("state", ENABLED_STATES)
def test_non_finite_measurement_faults_with_finite_outputs(d, field, value, state):
    d.to(state)
    out = d.step(**{field: value})
    assert out.faults & FT["SENSOR_INVALID"]
    d.assert_safe(out)


@pytest.mark.parametrize("fault, once", [
    pytest.param("POSITION_RANGE", dict(x=0.7085, dt=0.01), id="POSITION_RANGE"),  # 8.5 mm in 10 ms: no rate, no following error
    pytest.param("POSITION_RATE", dict(x=0.703), id="POSITION_RATE"),              # 3 mm in 1 ms
    pytest.param("PRESSURE_RATE", dict(pA=P_OK + 60.0e5), id="PRESSURE_RATE"),     # 60 bar in 1 ms
    pytest.param("SPEED_RANGE", dict(wm=346.0), id="SPEED_RANGE"),                 # above 1.1 * 314.2 rad/s = 345.6
    pytest.param("EXTERNAL", dict(ext=FT["EXTERNAL"]), id="EXTERNAL"),
])
def test_each_fault_alone_near_the_end_stop(plant_params, cv, real, fault, once):
    """Exactly the one fault bit, from READY with the piston at the extended end."""
    ctrl = cm.Controller(plant_params, cv, real=real)
    ctrl.reset(0.7)
    d = Drive(ctrl, cv)
    d.x = 0.7
    out = d.step("enable")
    assert out.state == ST["READY"]
    out = d.run(10)
    assert out.state == ST["READY"] and out.faults == 0
    out = d.step(**once)
    assert out.faults == FT[fault], cm.fault_names(out.faults)
    d.assert_safe(out)


def test_pressure_range_alone(d):
    d.to("READY")
    for p in (75e5, 115e5, 155e5, 195e5, 235e5, 275e5, 299e5):
        assert d.step(pA=p).faults == 0
        d.pA = p
    out = d.step(pA=301e5)
    assert out.faults == FT["PRESSURE_RANGE"]
    d.assert_safe(out)


def test_low_pressure_range_alone(d):
    d.to("READY")
    d.pB = 5.0e5
    assert d.step().faults == 0
    out = d.step(pB=-1.1e5)  # below -p_atm (gauge)
    assert out.faults == FT["PRESSURE_RANGE"]
    d.assert_safe(out)


def test_following_error_alone_and_exactly_at_the_limit(d, cv):
    d.to("READY")
    lim = cv["supervisor.following_error_max"]
    # 1.5 mm per cycle: 9 mm is tolerated, 10.5 mm is not
    for k in range(1, 7):
        out = d.step(x=X0 + 1.5e-3 * k)
        d.x = X0 + 1.5e-3 * k
        assert out.faults == 0 and out.state == ST["READY"], k
    assert 1.5e-3 * 6 < lim < 1.5e-3 * 7
    out = d.step(x=X0 + 1.5e-3 * 7)
    assert out.faults == FT["FOLLOWING_ERROR"]
    d.assert_safe(out)


def test_pressurize_timeout(d, cv):
    timeout = cv["supervisor.pressurize_timeout"]
    d.dt = 1.0e-2
    d.pA = d.pB = P_LOW
    out = d.step("enable")
    assert out.state == ST["PRESSURIZING"]
    t = 0.0
    while out.state == ST["PRESSURIZING"]:
        out = d.step()
        t += d.dt
        assert t < timeout + 5 * d.dt, "no timeout"
    assert t >= timeout - d.dt
    assert out.faults == FT["PRESSURIZE_TIMEOUT"]
    d.assert_safe(out)
    # latched while the pressure stays low; the timeout is no present condition
    # in FAULT, so the reset is accepted even with the pressure still low
    out = d.run(20)
    d.assert_safe(out)
    assert out.faults == FT["PRESSURIZE_TIMEOUT"]
    out = d.step("reset_fault")
    assert out.refusal == RF["NONE"] and out.state == ST["DISABLED"] and out.faults == 0
    # a new ENABLE restarts the clock
    out = d.step("enable")
    assert out.state == ST["PRESSURIZING"]
    assert d.run(int(0.5 * timeout / d.dt)).state == ST["PRESSURIZING"]


@pytest.mark.parametrize("bits", [FT["EXTERNAL"], FT["EXTERNAL"] | FT["SENSOR_INVALID"]])
@pytest.mark.parametrize("state", ENABLED_STATES)
def test_external_fault_bits_are_latched(d, state, bits):
    d.to(state)
    out = d.step(ext=bits)
    assert out.faults & bits == bits
    d.assert_safe(out)
    out = d.run(10)
    assert out.faults & bits == bits
    d.assert_safe(out)


@pytest.mark.parametrize("condition", ["external", "x_nan", "x_range", "pA_range", "wm_range"])
def test_reset_while_the_condition_persists_is_refused(d, condition):
    d.to("READY")
    if condition == "external":
        d.ext = FT["EXTERNAL"]
    elif condition == "x_nan":
        d.x = math.nan
    elif condition == "x_range":
        d.x, d.dt = 0.75, 1.0
    elif condition == "pA_range":
        for p in (75e5, 115e5, 155e5, 195e5, 235e5, 275e5, 310e5):
            d.pA = p
            d.step()
    elif condition == "wm_range":
        d.wm = 500.0
    out = d.run(3)
    assert out.state == ST["FAULT"]
    d.dt = DT
    for _ in range(3):
        out = d.step("reset_fault")
        assert cm.REFUSALS[out.refusal] == "FAULT_PRESENT"
        d.assert_safe(out)
    # the condition goes away (slowly, no rate fault on the way back), then reset works
    d.ext, d.wm = 0, 0.0
    if condition in ("x_nan", "x_range"):
        d.x = X0
        d.dt = 1.0
        d.step()
        d.dt = DT
    if condition == "pA_range":
        for p in (270e5, 230e5, 190e5, 150e5, 110e5, 70e5, P_OK):
            d.pA = p
            d.step()
    d.run(3)
    out = d.step("reset_fault")
    assert out.refusal == RF["NONE"] and out.state == ST["DISABLED"] and out.faults == 0


@pytest.mark.parametrize("field", ["x", "pA", "pB", "wm"])
def test_fault_condition_while_disabled_keeps_it_disabled_and_safe(d, field):
    out = d.step(**{field: math.nan})
    d.assert_safe(out, "DISABLED")
    out = d.step()
    d.assert_safe(out, "DISABLED")


# ---------------------------------------------------------------------------
# non-finite inputs never reach the outputs
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, 0.0, -1.0e-3])
@pytest.mark.parametrize("state", ENABLED_STATES)
def test_invalid_dt_is_flagged_and_outputs_stay_finite(d, state, value):
    """types.h: a non-finite input is held and raises SVSDP_FLAG_INPUT_INVALID
    (or the supervisor faults); never a silent freeze."""
    d.to(state)
    out = d.step(dt=value)
    d.assert_finite(out)
    assert (out.flags & d.lib.SVSDP_FLAG_INPUT_INVALID) or out.state == ST["FAULT"], \
        f"dt = {value} in {state}: no flag, no fault (state {cm.STATES[out.state]}, flags {out.flags})"


@pytest.mark.parametrize("dt", [DT, math.nan, 0.0])
@pytest.mark.parametrize("state", ["DISABLED"] + ENABLED_STATES + ["FAULT"])
def test_every_output_is_written_every_cycle(d, state, dt):
    """The step fills its outputs (controller.h): a caller's fresh output
    struct (here poisoned with NaN) must come back finite."""
    d.to(state)
    out = d.ffi.new("svsdp_controller_outputs_t *")
    for name in d.real_fields:
        setattr(out, name, math.nan)
    i = d.c.inputs
    i.x_m, i.pA_Pa, i.pB_Pa, i.wm_radps, i.dt_s = d.x, d.pA, d.pB, d.wm, dt
    i.request, i.target_m, i.external_faults = 0, math.nan, 0
    d.lib.svsdp_controller_step(d.c.params, d.c.state, i, out)
    d.assert_finite(d.snapshot(out))


@pytest.mark.parametrize("target", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("state", ALL_STATES)
def test_non_finite_target_never_reaches_the_outputs(d, state, target):
    d.to(state)
    out = d.step("move", target)
    assert out.refusal != RF["NONE"]
    d.assert_finite(out)
    d.assert_finite(d.run(5))


def test_fuzzed_inputs_keep_the_outputs_finite(d):
    """Random requests and measurements, with non-finite values mixed in."""
    rng = np.random.default_rng(1)
    specials = [math.nan, math.inf, -math.inf]
    seen = set()
    for k in range(20000):
        def val(nominal, spread):
            return specials[rng.integers(3)] if rng.random() < 0.02 else nominal + spread * rng.standard_normal()
        req = REQUESTS[rng.integers(len(REQUESTS))] if rng.random() < 0.05 else "none"
        target = val(0.35, 0.4) if req == "move" else math.nan
        ext = FT["EXTERNAL"] if rng.random() < 0.001 else 0
        out = d.step(req, target, x=val(d.last.x_ref_m if d.last and math.isfinite(d.last.x_ref_m) else X0, 1e-4),
                     pA=val(P_OK, 1e4), pB=val(P_OK, 1e4), wm=val(0.0, 1.0), dt=DT, ext=ext)
        d.assert_finite(out)
        seen.add(cm.STATES[out.state])
        if out.state in (ST["DISABLED"], ST["FAULT"]):
            assert out.wm_ref_radps == 0.0
            assert out.valve_a_cmd == d.safe_a and out.valve_b_cmd == d.safe_b
    assert {"DISABLED", "READY", "FAULT"} <= seen
