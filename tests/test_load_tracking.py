"""Tracking under load and PRESSURIZING from tank pressure (issue 11).

The fig. 9 program under static loads of either sign and under a load that
changes during the moves, on the nominal plant: the paper's 0.5 mm, no
fault, no cavitation. Pressurizing from tank pressure reaches pset under any
static load up to the rated 20 kN, in either direction, well before the
timeout. The criteria are the fig. 9 ones (svsdp.testing.criteria)."""
import numpy as np
import pytest

from svsdp.control.controller import STATES
from svsdp.testing.criteria import assert_completed, assert_tracking_error, move_segments

LOADED = ["fig9-load-push", "fig9-load-pull", "fig9-load-change"]


@pytest.fixture(scope="module", params=LOADED)
def loaded(request, svsdp_run):
    return svsdp_run(request.param)


def test_fig9_under_load_tracks_within_half_a_millimetre(loaded):
    assert_completed(loaded, final_state="READY")
    assert_tracking_error(loaded, 0.5e-3)
    assert len(move_segments(loaded)) == 3
    assert loaded.summary["cavitation_events"] == 0


def test_the_loaded_scenarios_carry_their_loads(loaded):
    """The scenarios are what they claim: the plant sees the load (up to
    20 kN of either sign) during the moves."""
    log = loaded.result["log"]
    force = log["load_force_N"]
    moving = np.zeros(len(force), bool)
    for start, end in move_segments(loaded):
        moving[start:end] = True
    name = loaded.scenario.name
    if name == "fig9-load-push":
        assert np.all(force[moving] == 20e3)
    elif name == "fig9-load-pull":
        assert np.all(force[moving] == -20e3)
    else:
        assert force.max() == pytest.approx(20e3) and force.min() == pytest.approx(-10e3)
        changing = np.abs(np.gradient(force, log["t_s"])) > 1e3
        assert np.any(moving & changing)    # the load changes during a move


@pytest.mark.parametrize("load_N", [0.0, 5e3, 10e3, 20e3, -10e3, -20e3])
def test_pressurizing_from_tank_pressure_reaches_pset_under_load(svsdp_run, load_N):
    """From tank pressure in both chambers (1 bar gauge): READY within 8 s
    (the timeout is 10 s) without a fault, both chambers at pset at once
    before it, and the piston back within 0.5 mm of where ENABLE found it."""
    run = svsdp_run("fig9-load-push", set=[f"scenario.inputs.load_force.points=[[0.0, {load_N}]]"])
    ctrl, log = run.result["controller"], run.result["log"]
    ready = np.flatnonzero(ctrl["state"] == STATES.index("READY"))
    assert ready.size, f"never READY; faults {run.summary['faults']}"
    first = ready[0]
    assert log["t_s"][first] < 8.0       # the timeout is 10 s
    assert not np.any(ctrl["faults"][: first + 1])
    pset = 30e5
    pressurizing = ctrl["state"][:first] == STATES.index("PRESSURIZING")
    both = (log["pA_Pa"][:first] >= pset) & (log["pB_Pa"][:first] >= pset)
    assert np.any(both & pressurizing)
    assert abs(log["x_m"][first] - 0.05) < 0.5e-3


def test_a_sweep_over_the_machine_spread_tracks_within_half_a_millimetre(tmp_path):
    """A small version of the acceptance sweep (`make sweep`: 1000 samples):
    40 plants and static loads of -20 .. +20 kN from configs/spreads/machines.yaml,
    the controller designed on the nominal plant, each run from tank
    pressure: no fault, every program done, every max error within 0.5 mm."""
    from svsdp.sweep.run import run_sweep

    sweep = run_sweep("fig9-load-push", 40, 11, out=tmp_path / "sweep", progress=False, figures=False)
    assert sweep.summary["failures"]["any"] == 0, sweep.summary["failures"]
    table = sweep.table
    assert len(table) == 40
    assert (table["final_state"] == "READY").all()
    loads = table["scenario.load_force [N]"]
    assert loads.min() < -10e3 and loads.max() > 10e3       # the draws span pulling and pushing loads
    assert sweep.summary["max_abs_tracking_error_m"]["max"] <= 0.5e-3
