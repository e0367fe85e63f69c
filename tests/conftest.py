"""Shared fixtures: the configured plant and the fig. 3 run."""
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
PLANT_YAML = CONFIGS / "plant.yaml"
FIG3_YAML = CONFIGS / "scenarios" / "fig3-open-loop.yaml"

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))


@pytest.fixture(scope="session")
def plant_params():
    from svsdp.sim.plant import load_params
    return load_params(PLANT_YAML)


@pytest.fixture
def plant(plant_params):
    from svsdp.sim.plant import Plant
    return Plant(plant_params)


@pytest.fixture(scope="session")
def fig3():
    from svsdp.sim import scenario
    return scenario.load(FIG3_YAML)


@pytest.fixture(scope="session")
def fig3_every_step(plant_params, fig3):
    """fig. 3 run at the configured step, outputs after every step."""
    from svsdp.sim.plant import Plant
    from svsdp.sim.open_loop import plant_inputs
    plant = Plant(plant_params)
    plant.reset(fig3.x0_m, fig3.pA0_Pa, fig3.pB0_Pa)
    inputs = plant_inputs(fig3, plant.dt_s)
    return plant.rollout(inputs, log_every=1), plant
