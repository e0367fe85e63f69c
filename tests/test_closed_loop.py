"""The closed loop meets the paper: fig. 9 tracking and fig. 7 level control.

On the svsdp pytest plugin (svsdp.testing.pytest_plugin: `svsdp_run` applies
--svsdp-plant, --svsdp-controller and --svsdp-set) and its criteria."""
import numpy as np
import pytest

from svsdp.testing.criteria import (assert_completed, assert_pressure_floor, assert_tracking_error,
                                    assert_valve_flows_nonnegative, move_segments)


def check_fig9(run, max_error_m=0.5e-3):
    """fig. 9: the sequence done in READY without faults or NaN; tracking
    error at most 0.5 mm over the enabled states; both valve flow references
    >= 0; in each of the three moves the lower chamber above 5 bar, and at or
    above 25 bar from 0.5 s after the move start."""
    assert_completed(run, final_state="READY")
    assert_tracking_error(run, max_error_m)
    assert_valve_flows_nonnegative(run)
    segments = move_segments(run)
    assert len(segments) == 3
    assert_pressure_floor(run, 25e5, settle_s=0.5, move_floor_Pa=5e5)
    return segments


@pytest.fixture(scope="module")
def fig9(svsdp_run):
    return svsdp_run("fig9-tracking")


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
def test_fig9_with_friction_estimate_off_by_20_percent(svsdp_run, scale):
    check_fig9(svsdp_run("fig9-tracking", set=[f"controller.estimates.friction_scale={scale}"]))


def test_fig9_float_build(svsdp_run):
    check_fig9(svsdp_run("fig9-tracking", real="float"))


def test_fig9_valves_bleed_both_chambers_while_moving(fig9):
    """Decoupling method 1: both valves are active together (paper 7.2),
    with QBV = H QAV."""
    ctrl = fig9.result["controller"]
    moving = (ctrl["v_ref_mps"] != 0.0) & (ctrl["q_av_ref_m3ps"] > 1e-6)
    np.testing.assert_allclose(ctrl["q_bv_ref_m3ps"][moving], (ctrl["h"] * ctrl["q_av_ref_m3ps"])[moving],
                               rtol=1e-9)
    assert moving.sum() > 1000


def test_fig7_level_control_holds_pset_after_first_reached(svsdp_run):
    run = svsdp_run("fig7-level-control")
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
    # once first reached, outside 0.35 s after each QL step: at least 0.9 pset
    assert_pressure_floor(run, 0.9 * pset, where=held)
    # settled before each step: the lower chamber sits at pset
    for ts in steps[1:]:
        window = (t >= ts - 0.2) & (t < ts)
        assert np.mean(lower[window]) == pytest.approx(pset, rel=0.06)
    assert_valve_flows_nonnegative(run, states=None)
    assert not info["nan_detected"]
