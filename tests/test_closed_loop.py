"""The closed loop meets the paper: fig. 9 tracking and fig. 7 level control."""
import numpy as np
import pytest

from svsdp.controller import STATES
from svsdp.run import run_scenario

TRACKING, READY = STATES.index("TRACKING"), STATES.index("READY")


def move_segments(ctrl):
    """(start, end) row indices of each move: the velocity reference is not 0."""
    moving = (ctrl["v_ref_mps"] != 0.0).astype(int)
    edges = np.flatnonzero(np.diff(moving)) + 1
    starts = [i for i in edges if moving[i]]
    ends = [i for i in edges if not moving[i]]
    return list(zip(starts, ends))


def check_fig9(run, max_error_m=0.5e-3):
    log, ctrl, info = run.result["log"], run.result["controller"], run.summary
    t = log["t_s"]
    assert info["sequence_done"] and info["final_state"] == "READY" and not info["faults"]
    assert not info["nan_detected"]
    assert info["max_abs_tracking_error_m"] <= max_error_m, info["max_abs_tracking_error_m"]
    assert info["min_valve_flow_ref_m3ps"] >= 0.0
    segments = move_segments(ctrl)
    assert len(segments) == 3
    lower = np.minimum(log["pA_Pa"], log["pB_Pa"])
    for start, end in segments:
        during = slice(start, end)
        assert lower[during].min() > 5e5, (t[start], lower[during].min())
        late = (t >= t[start] + 0.5) & (np.arange(len(t)) < end)
        assert lower[late].min() >= 25e5, (t[start], lower[late].min())
    return segments


@pytest.fixture(scope="module")
def fig9():
    return run_scenario("fig9-tracking")


def test_fig9_tracks_within_half_a_millimetre(fig9):
    segments = check_fig9(fig9)
    ctrl = fig9.result["controller"]
    # the trajectory is the paper's: 0.05 -> 0.60 -> 0.15 -> 0.40 m, 0.125 m/s, about 0.5 m/s^2
    targets = [ctrl["x_ref_m"][end] for _start, end in segments]
    np.testing.assert_allclose(targets, [0.60, 0.15, 0.40], atol=1e-9)
    assert np.max(np.abs(ctrl["v_ref_mps"])) == pytest.approx(0.125, rel=1e-6)
    assert np.max(np.abs(ctrl["a_ref_mps2"])) == pytest.approx(0.5, rel=1e-6)
    assert fig9.summary["sim_time_s"] == pytest.approx(17.5, abs=0.01)


@pytest.mark.parametrize("scale", [0.8, 1.2])
def test_fig9_with_friction_estimate_off_by_20_percent(scale):
    run = run_scenario("fig9-tracking", {"controller": {"estimates.friction_scale": scale}})
    check_fig9(run)


def test_fig9_float_build():
    check_fig9(run_scenario("fig9-tracking", real="float"))


def test_fig9_valves_bleed_both_chambers_while_moving(fig9):
    """Decoupling method 1: both valves are active together (paper 7.2),
    with QBV = H QAV."""
    ctrl = fig9.result["controller"]
    moving = (ctrl["v_ref_mps"] != 0.0) & (ctrl["q_av_ref_m3ps"] > 1e-6)
    np.testing.assert_allclose(ctrl["q_bv_ref_m3ps"][moving], (ctrl["h"] * ctrl["q_av_ref_m3ps"])[moving],
                               rtol=1e-9)
    assert moving.sum() > 1000


def test_fig7_level_control_holds_pset_after_first_reached():
    run = run_scenario("fig7-level-control")
    log, ctrl, info = run.result["log"], run.result["controller"], run.summary
    pset = info["pset_Pa"]
    t = log["t_s"]
    lower = np.minimum(log["pA_Pa"], log["pB_Pa"])
    first = info["pset_first_reached_s"]
    assert first is not None and first < 0.5
    ql = ctrl["ql_m3ps"]
    steps = t[np.flatnonzero(np.diff(ql)) + 1]
    transient = np.zeros_like(t, dtype=bool)
    for ts in steps:
        transient |= (t >= ts) & (t < ts + 0.35)
    held = (t >= first) & ~transient
    assert lower[held].min() >= 0.9 * pset, lower[held].min()
    # settled before each step: the lower chamber sits at pset
    for ts in steps[1:]:
        window = (t >= ts - 0.2) & (t < ts)
        assert np.mean(lower[window]) == pytest.approx(pset, rel=0.06)
    assert info["min_valve_flow_ref_m3ps"] >= 0.0 and not info["nan_detected"]
