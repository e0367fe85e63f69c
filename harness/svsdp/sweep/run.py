"""A whole sweep: check everything, draw the samples, run them on Dask,
write the table, summary and figures."""
from __future__ import annotations

import dataclasses
import pathlib
import time

from .. import paths
from ..config import ConfigError
from . import engine, report, sample as sample_mod, spread as spread_mod

DEFAULT_SPREAD = "spreads/machines.yaml"   # in configs/


@dataclasses.dataclass
class Sweep:
    summary: dict
    table: object          # pandas.DataFrame, one row per sample (report.table)
    out: pathlib.Path


def default_out(scenario_name: str, seed: int) -> pathlib.Path:
    return pathlib.Path("build") / "sweep" / f"{scenario_name}-{seed}"


def prepare(scenario: str, samples: int, seed: int, spread_yaml=None, plant_yaml=None, design_plant_yaml=None,
            controller_yaml=None):
    """Everything checked and drawn, nothing run: (setup, spread, samples,
    scenario name). ConfigError for a broken spread file, scenario or
    plant, or a drawn value a loader refuses."""
    from ..sim import scenario as scenario_mod
    from ..sim.plant import load_params

    if samples < 1:
        raise ConfigError("--samples", str(samples), "expected at least 1 sample")
    if seed < 0:
        raise ConfigError("--seed", str(seed), "expected a seed >= 0 (numpy.random.default_rng)")
    scenario_path = paths.scenario_path(scenario).resolve()
    sc = scenario_mod.load(scenario_path)
    if sc.mode != "closed-loop":
        raise ConfigError(scenario_path, "mode", f"a sweep runs closed-loop scenarios, not {sc.mode}")
    plant_file = pathlib.Path(plant_yaml or paths.config_dir() / "plant.yaml")
    nominal = load_params(plant_file, sc.plant_overrides)
    design = load_params(pathlib.Path(design_plant_yaml), sc.plant_overrides) if design_plant_yaml else nominal
    spread = spread_mod.load(pathlib.Path(spread_yaml or paths.config_dir() / DEFAULT_SPREAD), nominal)
    controller_file = pathlib.Path(controller_yaml or paths.config_dir() / "controller.yaml")
    draws = spread.draw(samples, seed)
    items = sample_mod.prepare(spread, draws, plant_file, sc.plant_overrides, controller_file, scenario_path)
    setup = sample_mod.Setup(scenario=scenario, scenario_path=str(scenario_path), design_params=design,
                             plant_yaml=str(plant_yaml) if plant_yaml else None,
                             design_plant_yaml=str(design_plant_yaml) if design_plant_yaml else None,
                             controller_yaml=str(controller_yaml) if controller_yaml else None)
    return setup, spread, items, sc.name


def run_sweep(scenario: str, samples: int, seed: int, spread_yaml=None, out=None, scheduler: str | None = None,
              workers: int | None = None, plant_yaml=None, design_plant_yaml=None, controller_yaml=None,
              fmt: str = "parquet", worst: int = 5, progress: bool = True, figures: bool = True,
              chunk_size: int = engine.CHUNK_SIZE) -> Sweep:
    """The sweep of `samples` samples drawn with `seed`, written to out
    (default build/sweep/<scenario>-<seed>): samples.parquet (or .csv),
    summary.json, the figures. Nothing is written or run when a check fails."""
    start = time.perf_counter()
    if fmt not in report.FORMATS:
        raise ConfigError("--format", fmt, f"expected one of {', '.join(report.FORMATS)}")
    setup, spread, items, name = prepare(scenario, samples, seed, spread_yaml, plant_yaml, design_plant_yaml,
                                         controller_yaml)
    rows, timing = engine.run(setup, items, scheduler=scheduler, workers=workers, chunk_size=chunk_size,
                              progress=progress)
    out = pathlib.Path(out) if out else default_out(name, seed)
    out.mkdir(parents=True, exist_ok=True)
    frame = report.table(spread, rows)
    outputs = {"table": str(report.write_table(frame, out, fmt))}
    sens = report.sensitivity(spread, frame)
    if figures:
        for path in report.plots(spread, frame, sens, out):
            outputs[path.stem] = str(path)
    outputs["summary"] = str(out / "summary.json")
    info = report.summary(setup, spread, frame, seed=seed, wall_time_s=time.perf_counter() - start, timing=timing,
                          worst=worst, outputs=outputs)
    report.write_summary(info, out)
    return Sweep(info, frame, out)
