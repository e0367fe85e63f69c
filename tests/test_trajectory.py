"""Jerk-limited trajectory (lib/include/svsdp/trajectory.h) through cffi, double and float.

Independent of the C planner: the textbook durations are recomputed here, and
the closed-form outputs are checked against the numerical integrals of the
output jerk, acceleration and velocity."""
import math

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from svsdp.control.lib import REALS, load

# fig. 9 of the paper: v_max 0.125 m/s, a_max 0.5 m/s^2; the jerk is ours.
FIG9 = dict(v_max_mps=0.125, a_max_mps2=0.5, j_max_mps3=5.0, x_min_m=0.0, x_max_m=0.7)
FIG9_TARGETS = (0.05, 0.60, 0.15, 0.40)
# relative precision of the build's real type
EPS = {"double": 2.3e-16, "float": 1.2e-7}


@pytest.fixture(params=REALS)
def real(request):
    return request.param


@pytest.fixture
def tr(real):
    ffi, lib = load(real)
    return ffi, lib, real


def textbook_duration(d, v, a, j):
    """Time-optimal rest-to-rest time of an S-curve move of distance d."""
    if v * j >= a * a:  # a_max reachable before v_max
        if d >= v * (v / a + a / j):
            return d / v + v / a + a / j
        if d >= 2 * a**3 / j**2:
            return a / j + math.sqrt((a / j) ** 2 + 4 * d / a)
    elif d >= 2 * v * math.sqrt(v / j):
        return d / v + 2 * math.sqrt(v / j)
    return 4 * (d / (2 * j)) ** (1 / 3)


def new(tr, params, x0):
    ffi, lib, _ = tr
    p = ffi.new("svsdp_trajectory_params_t *", params)
    s = ffi.new("svsdp_trajectory_state_t *")
    assert lib.svsdp_trajectory_init(p, s, x0) == lib.SVSDP_OK
    return p, s


def sample(tr, p, s, dt, max_steps=2_000_000):
    """Step until the plan ends. Columns x, v, a, j, the first row the state
    before the first step (t = 0), row k at t = k dt."""
    ffi, lib, _ = tr
    inp = ffi.new("svsdp_trajectory_inputs_t *", {"dt_s": dt})
    out = ffi.new("svsdp_trajectory_outputs_t *")
    zero = ffi.new("svsdp_trajectory_inputs_t *", {"dt_s": 0.0})
    lib.svsdp_trajectory_step(p, s, zero, out)  # dt 0: the present output, time held
    rows = [(out.x_m, out.v_mps, out.a_mps2, out.j_mps3)]
    while True:
        lib.svsdp_trajectory_step(p, s, inp, out)
        assert out.flags == 0
        rows.append((out.x_m, out.v_mps, out.a_mps2, out.j_mps3))
        if not out.moving or len(rows) > max_steps:
            break
    assert not out.moving
    return np.array(rows)


def assert_within_limits(y, params, real):
    slack = 1 + 64 * EPS[real]
    assert np.max(np.abs(y[:, 1])) <= params["v_max_mps"] * slack
    assert np.max(np.abs(y[:, 2])) <= params["a_max_mps2"] * slack
    assert np.max(np.abs(y[:, 3])) <= params["j_max_mps3"] * slack


def test_closed_form_agrees_with_the_integrated_jerk(tr):
    ffi, lib, real = tr
    p, s = new(tr, FIG9, 0.05)
    assert lib.svsdp_trajectory_start(p, s, 0.60) == lib.SVSDP_OK
    dt = 1e-4
    y = sample(tr, p, s, dt)
    x, v, a, j = y.T
    j[0] = j[1]  # row 0 reports the rest jerk 0; the move starts with +j
    # piecewise-constant jerk: the trapezoid is off by <= j dt / 2 per switch
    switches = np.count_nonzero(np.diff(j))
    a_int = cumulative_trapezoid(j[:-1], dx=dt, initial=0.0)
    assert np.max(np.abs(a_int - a[:-1])) <= switches * FIG9["j_max_mps3"] * dt / 2 + 1e-6
    # a is continuous, piecewise linear; v piecewise quadratic: near-exact
    float_slack = 0.0 if real == "double" else 2e-6
    v_int = cumulative_trapezoid(a, dx=dt, initial=0.0)
    assert np.max(np.abs(v_int - v)) <= 1e-9 + float_slack
    x_int = 0.05 + cumulative_trapezoid(v, dx=dt, initial=0.0)
    assert np.max(np.abs(x_int - x)) <= 1e-9 + float_slack


def test_fig9_sequence(tr):
    ffi, lib, real = tr
    p, s = new(tr, FIG9, FIG9_TARGETS[0])
    dt = 1e-3
    for x0, target in zip(FIG9_TARGETS, FIG9_TARGETS[1:]):
        assert lib.svsdp_trajectory_start(p, s, target) == lib.SVSDP_OK
        t_book = textbook_duration(abs(target - x0), 0.125, 0.5, 5.0)
        assert lib.svsdp_trajectory_duration_s(s) == pytest.approx(t_book, rel=8 * EPS[real])
        y = sample(tr, p, s, dt)
        assert_within_limits(y, FIG9, real)
        assert np.max(np.abs(y[:, 1])) == pytest.approx(0.125, rel=64 * EPS[real])
        assert np.max(np.abs(y[:, 2])) == pytest.approx(0.5, rel=64 * EPS[real])
        assert abs(len(y) - 1 - t_book / dt) <= 1 + 1e-6  # at rest from the first t >= T
        # ends exactly at the target, at rest, without overshoot
        assert tuple(y[-1]) == (ffi.cast("svsdp_real", target), 0.0, 0.0, 0.0)
        direction = np.sign(target - x0)
        assert np.all(direction * np.diff(y[:, 0]) >= -4 * EPS[real])
        assert np.all(direction * y[:, 1] >= -4 * EPS[real] * 0.125)


def test_float_follows_double_on_fig9():
    runs = {}
    for build in REALS:
        ffi, lib = load(build)
        tr = (ffi, lib, build)
        p, s = new(tr, FIG9, FIG9_TARGETS[0])
        parts = []
        for target in FIG9_TARGETS[1:]:
            assert lib.svsdp_trajectory_start(p, s, target) == lib.SVSDP_OK
            parts.append(sample(tr, p, s, 2.5e-4))
        runs[build] = np.vstack(parts)
    assert runs["float"].shape == runs["double"].shape
    diff = np.max(np.abs(runs["float"] - runs["double"]), axis=0)
    # x, v, a: a few float ulps; the jerk may switch one sample apart
    assert diff[0] < 1e-6 and diff[1] < 1e-6 and diff[2] < 1e-5, diff


@pytest.mark.parametrize("seed", range(6))
def test_random_moves_match_the_textbook_time_and_respect_the_limits(tr, seed):
    ffi, lib, real = tr
    rng = np.random.default_rng(seed)
    params = dict(v_max_mps=float(rng.uniform(0.01, 0.5)), a_max_mps2=float(rng.uniform(0.05, 2.0)),
                  j_max_mps3=float(rng.uniform(0.5, 50.0)), x_min_m=-1.0, x_max_m=1.0)
    p, s = new(tr, params, 0.0)
    x = 0.0
    # distances from a few mm (no limit reached) to a full stroke
    for target in rng.uniform(-1.0, 1.0, 4) * rng.choice([0.005, 0.05, 1.0], 4):
        target = float(target)
        assert lib.svsdp_trajectory_start(p, s, target) == lib.SVSDP_OK
        x0 = float(s.x_end_m) if s.duration_s == 0 else float(s.x_start_m)
        t_book = textbook_duration(abs(target - x0), params["v_max_mps"], params["a_max_mps2"],
                                   params["j_max_mps3"])
        t = lib.svsdp_trajectory_duration_s(s)
        assert t == pytest.approx(t_book, rel=32 * EPS[real], abs=1e-12)
        y = sample(tr, p, s, t_book / 1500)
        assert_within_limits(y, params, real)
        assert y[-1, 0] == ffi.cast("svsdp_real", target)
        x = target
    assert x == pytest.approx(float(s.x_end_m), abs=1e-7)


def test_stop_mid_move_respects_the_limits_and_ends_at_rest(tr):
    ffi, lib, real = tr
    p, s = new(tr, FIG9, 0.05)
    dt = 1e-3
    inp = ffi.new("svsdp_trajectory_inputs_t *", {"dt_s": dt})
    out = ffi.new("svsdp_trajectory_outputs_t *")
    for t_stop in (0.03, 0.12, 0.3, 2.0, 4.5):
        assert lib.svsdp_trajectory_init(p, s, 0.05) == lib.SVSDP_OK
        assert lib.svsdp_trajectory_start(p, s, 0.60) == lib.SVSDP_OK
        for _ in range(round(t_stop / dt)):
            lib.svsdp_trajectory_step(p, s, inp, out)
        before = (out.x_m, out.v_mps, out.a_mps2)
        assert lib.svsdp_trajectory_stop(p, s) == lib.SVSDP_OK
        y = sample(tr, p, s, dt)
        np.testing.assert_allclose(y[0, :3], before, atol=8 * EPS[real])  # no jump
        assert_within_limits(y, FIG9, real)
        assert tuple(y[-1, 1:]) == (0.0, 0.0, 0.0)
        assert y[-1, 0] == s.x_end_m
        assert 0.05 <= y[-1, 0] <= 0.60 * (1 + 4 * EPS[real])  # braking: the plan's own end
        # no slower than ramping a to 0 and then braking from v_max
        assert (len(y) - 1) * dt <= abs(before[2]) / 5.0 + 0.125 / 0.5 + 0.5 / 5.0 + dt
        assert lib.svsdp_trajectory_stop(p, s) == lib.SVSDP_OK  # at rest: nothing to do


def test_time_accumulator_stays_exact_in_float(tr):
    """40 000 steps of 250 us: the compensated sum keeps t within a few ulp."""
    ffi, lib, real = tr
    p, s = new(tr, dict(FIG9, v_max_mps=0.005), 0.0)
    assert lib.svsdp_trajectory_start(p, s, 0.7) == lib.SVSDP_OK  # 140 s
    dt = float(ffi.cast("svsdp_real", 2.5e-4))
    inp = ffi.new("svsdp_trajectory_inputs_t *", {"dt_s": dt})
    out = ffi.new("svsdp_trajectory_outputs_t *")
    n = 40_000
    for _ in range(n):
        lib.svsdp_trajectory_step(p, s, inp, out)
    assert abs(s.t_s - n * dt) <= 2 * np.spacing(np.float32(n * dt) if real == "float" else n * dt)
    # a plain float sum would be 2.6e-3 s short here
    assert out.moving and math.isfinite(out.x_m)


def test_refusals_and_invalid_dt(tr):
    ffi, lib, real = tr
    p, s = new(tr, FIG9, 0.05)
    for bad in (0.71, -0.01, math.nan, math.inf):
        assert lib.svsdp_trajectory_start(p, s, bad) == lib.SVSDP_E_PARAM
    assert lib.svsdp_trajectory_start(p, s, 0.60) == lib.SVSDP_OK
    assert lib.svsdp_trajectory_start(p, s, 0.15) == lib.SVSDP_E_REQUEST
    out = ffi.new("svsdp_trajectory_outputs_t *")
    lib.svsdp_trajectory_step(p, s, ffi.new("svsdp_trajectory_inputs_t *", {"dt_s": 0.5}), out)
    good = (out.x_m, out.v_mps, out.a_mps2, out.moving)
    for bad_dt in (math.nan, -math.inf, math.inf, 0.0, -1e-3):
        lib.svsdp_trajectory_step(p, s, ffi.new("svsdp_trajectory_inputs_t *", {"dt_s": bad_dt}), out)
        assert out.flags == lib.SVSDP_FLAG_INPUT_INVALID
        assert (out.x_m, out.v_mps, out.a_mps2, out.moving) == good
