"""One sample of a sweep: its plant, controller and scenario settings (made
and checked in the client, before anything runs), its run on a worker (the
C rollout through svsdp.sim.run.simulate, the path of `svsdp simulate`) and
its row of the samples table.

A sample's run is exactly `svsdp simulate SCENARIO --perturb KEY=VALUE ...
--set scenario.inputs.load_force.points=[[0.0, F]]` (reproduce_argv): the
plant values go through the same C loader (svsdp_config_load_plant) as
--perturb's, the load through the same scenario override as --set's."""
from __future__ import annotations

import dataclasses
import math
import pathlib

import numpy as np

from ..config import ConfigError
from .spread import Spread

LOAD_KEY = "inputs.load_force.points"   # the scenario override a drawn load sets
V_MAX_KEY = "trajectory.v_max"           # the controller value a drawn trajectory speed sets


@dataclasses.dataclass(frozen=True)
class Setup:
    """What every sample of a sweep shares (sent to the workers with each chunk)."""
    scenario: str                   # as given on the command line (name or path)
    scenario_path: str              # the file, absolute
    design_params: dict             # the plant the controller is designed on
    plant_yaml: str | None = None      # --plant, for the reproduction command
    design_plant_yaml: str | None = None
    controller_yaml: str | None = None


@dataclasses.dataclass(frozen=True)
class Sample:
    index: int
    values: dict                    # entry name (plant.KEY, scenario.KEY) -> value in its unit
    plant_params: dict              # the perturbed plant, loaded by the C loader
    controller_values: dict
    scenario_overrides: dict        # e.g. {"inputs.load_force.points": [[0.0, F]]}


def perturbation(spread: Spread, values: dict) -> tuple[dict, dict, dict]:
    """A sample's values as (--perturb {plant key: value}, scenario
    overrides, controller overrides), Python floats."""
    perturb, scenario, controller = {}, {}, {}
    for e in spread.entries:
        v = float(values[e.name])
        if e.section == "plant":
            perturb[e.key] = v
        elif e.key == "load_force":
            scenario[LOAD_KEY] = [[0.0, v]]
        elif e.key == V_MAX_KEY:
            controller[V_MAX_KEY] = v
    return perturb, scenario, controller


def prepare(spread: Spread, draws: dict, plant_file: pathlib.Path, plant_overrides: dict,
            controller_file: pathlib.Path, scenario_path: pathlib.Path) -> list[Sample]:
    """The samples of the draws ({entry name: values}), each plant and
    controller through the C loaders and the plant's own checks, and the
    scenario overrides checked on the scenario: a value the loaders refuse
    is a ConfigError naming the sample before any sample runs."""
    from ..control.controller import load_config
    from ..sim import scenario as scenario_mod
    from ..sim.plant import Plant, load_params

    n = len(next(iter(draws.values())))
    controllers: dict = {}
    samples = []
    for i in range(n):
        values = {name: float(column[i]) for name, column in draws.items()}
        perturb, scenario, controller = perturbation(spread, values)
        where = f"sample {i} ({', '.join(f'{k}={v!r}' for k, v in values.items())})"
        try:
            params = load_params(plant_file, plant_overrides | perturb)
            Plant(params, source=str(plant_file))
            ckey = tuple(sorted(controller.items()))
            if ckey not in controllers:
                controllers[ckey] = load_config(controller_file, controller)
            if i == 0 and scenario:
                scenario_mod.load(scenario_path, scenario)
        except ConfigError as exc:
            raise ConfigError(exc.file, exc.key, f"{exc.reason} [{where}]") from None
        except ValueError as exc:
            raise ConfigError(spread.path, where, str(exc)) from None
        samples.append(Sample(i, values, params, controllers[ckey], scenario))
    return samples


def reproduce_argv(setup: Setup, spread: Spread, values: dict) -> list[str]:
    """The command line that runs this sample alone (floats by repr: the
    same doubles)."""
    perturb, scenario, controller = perturbation(spread, values)
    argv = ["svsdp"] + (["--plant", setup.plant_yaml] if setup.plant_yaml else []) + ["simulate", setup.scenario]
    for key, v in perturb.items():
        argv += ["--perturb", f"{key}={v!r}"]
    for key, v in scenario.items():
        argv += ["--set", f"scenario.{key}=[[0.0, {v[0][1]!r}]]"]
    for key, v in controller.items():
        argv += ["--set", f"controller.{key}={v!r}"]
    if setup.design_plant_yaml:
        argv += ["--design-plant", setup.design_plant_yaml]
    if setup.controller_yaml:
        argv += ["--controller", setup.controller_yaml]
    return argv


# the designed controllers of this worker process, by design (run.design_key)
_DESIGNS: dict = {}
_DESIGNS_MAX = 64


def run_chunk(setup: Setup, samples: list[Sample]) -> list[dict]:
    """Run samples one after the other (a Dask task); their rows."""
    if len(_DESIGNS) > _DESIGNS_MAX:
        _DESIGNS.clear()
    return [run_sample(setup, s, _DESIGNS) for s in samples]


def run_sample(setup: Setup, sample: Sample, designs: dict | None = None) -> dict:
    """One sample's run and its row (row_of)."""
    from ..sim import scenario as scenario_mod
    from ..sim.plant import PlantError
    from ..sim.run import simulate

    sc = scenario_mod.load(setup.scenario_path, sample.scenario_overrides)
    try:
        run = simulate(sc, sample.plant_params, sample.controller_values, setup.design_params, designs=designs)
    except PlantError as exc:   # the integration diverged: no run to summarise
        return row_of(sample, None, str(exc))
    return row_of(sample, run)


# the samples table's result columns (after index and the drawn values)
RESULT_COLUMNS = ("max_abs_tracking_error_m", "rms_tracking_error_m", "min_chamber_pressure_while_moving_Pa",
                  "energy_in_J", "energy_out_J", "final_x_m", "ready_first_s", "final_state", "faults",
                  "sequence_done", "nan_detected", "diverged", "failure", "error")


def row_of(sample: Sample, run, error: str = "") -> dict:
    """The table row: index, the drawn values, then RESULT_COLUMNS.
    ready_first_s: the end of the pressurizing phase (the first cycle in
    READY), NaN when never; faults: the latched fault names, space
    separated; failure: DIVERGED, NAN, the faults of a run ending in FAULT,
    SEQUENCE_NOT_DONE, or empty."""
    row = {"index": sample.index} | dict(sample.values)
    if run is None:
        row |= {c: math.nan for c in RESULT_COLUMNS[:7]}
        return row | {"final_state": "", "faults": "", "sequence_done": False, "nan_detected": True,
                      "diverged": True, "failure": "DIVERGED", "error": error}
    from ..control.controller import STATES

    info, result = run.summary, run.result
    ready = np.flatnonzero(result["controller"]["state"] == STATES.index("READY"))
    for c in RESULT_COLUMNS[:6]:
        row[c] = float(info.get(c, math.nan))
    row["ready_first_s"] = float(result["log"]["t_s"][ready[0]]) if ready.size else math.nan
    faults = " ".join(info["faults"])
    if info["nan_detected"]:
        failure = "NAN"
    elif info["final_state"] == "FAULT":
        failure = faults or "FAULT"
    elif not info["sequence_done"]:
        failure = "SEQUENCE_NOT_DONE"
    else:
        failure = ""
    return row | {"final_state": info["final_state"], "faults": faults, "sequence_done": bool(info["sequence_done"]),
                  "nan_detected": bool(info["nan_detected"]), "diverged": False, "failure": failure, "error": error}
