"""Integration accuracy: step halving and the independent SciPy reference."""
import numpy as np
import pytest

import reference_plant
from conftest import FIG3_YAML, PLANT_YAML
from svsdp.sim.plant import Plant
from svsdp.sim.open_loop import run_open_loop

SIGNALS = (("pA_Pa", "pA"), ("pB_Pa", "pB"), ("x_m", "x"))


def _relative_to_range(a, b):
    return np.max(np.abs(a - b)) / (np.max(b) - np.min(b))


@pytest.fixture(scope="module")
def fig3_log(plant_params, fig3):
    return run_open_loop(fig3, Plant(plant_params))["log"]


def test_halving_the_step_changes_results_by_less_than_0p1_percent(plant_params, fig3, fig3_log):
    plant = Plant(plant_params)
    half = run_open_loop(fig3, plant, dt_s=plant.dt_s / 2)["log"]
    assert len(half) == len(fig3_log)
    np.testing.assert_allclose(half["t_s"], fig3_log["t_s"], atol=1e-9)
    for name, _ in SIGNALS:
        change = _relative_to_range(fig3_log[name], half[name])
        assert change < 1e-3, (name, change)


def test_agrees_with_scipy_reference_on_fig3(fig3_log):
    params = reference_plant.load_params(PLANT_YAML)
    u, info = reference_plant.scenario_inputs(FIG3_YAML)
    t = fig3_log["t_s"]
    ref = reference_plant.simulate(params, u, info["duration_s"], info["x0_m"], info["pA0_Pa"],
                                   info["pB0_Pa"], t, breakpoints=info["breakpoints"])
    for name, ref_name in SIGNALS:
        error = _relative_to_range(fig3_log[name], ref[ref_name])
        assert error < 0.01, (name, error)
    # the run is not trivial: the cylinder travels and both chambers load up
    assert np.ptp(ref["x"]) > 0.4 and np.ptp(ref["pA"]) > 10e5 and np.ptp(ref["pB"]) > 10e5
