"""Run a scenario of any mode with its configuration: the one entry point of
the CLI, the tests and the tools."""
from __future__ import annotations

import dataclasses
import pathlib

from .. import paths
from ..control import controller as controller_mod
from . import scenario as scenario_mod
from .plant import Plant, load_params


@dataclasses.dataclass
class Run:
    scenario: scenario_mod.Scenario
    result: dict
    summary: dict
    plant_params: dict
    controller_values: dict | None


DRIVES = ("svsdp", "vcd")


def run_scenario(name_or_path: str, overrides: dict | None = None, plant_yaml=None, controller_yaml=None,
                 real: str = "double", progress: bool = False, drive: str = "svsdp", vcd_yaml=None) -> Run:
    """Load and simulate a scenario; overrides as config.parse_overrides gives
    them ({"plant": {...}, "controller": {...}, "scenario": {...}, "vcd":
    {...}}), applied over the scenario's own `plant:` settings; progress: a
    progress bar on stderr for a closed-loop run over a second. drive: the
    SvSDP, or the valve-controlled baseline (closed-loop scenarios only)."""
    from .closed_loop import level_summary, run_closed_loop, run_level_only, summary as closed_summary
    from ..config import ConfigError
    from .open_loop import run_open_loop, summary as open_summary

    overrides = overrides or {}
    unknown = set(overrides) - {"plant", "controller", "scenario", "vcd"}
    if unknown:
        raise ConfigError("--set", sorted(unknown)[0], "the document must be plant, controller, scenario or vcd")
    if drive not in DRIVES:
        raise ConfigError("--drive", drive, f"expected one of {', '.join(DRIVES)}")
    sc = scenario_mod.load(paths.scenario_path(name_or_path), overrides.get("scenario"))
    plant_overrides = sc.plant_overrides | (overrides.get("plant") or {})
    plant_params = load_params(pathlib.Path(plant_yaml or paths.config_dir() / "plant.yaml"), plant_overrides)
    if drive == "vcd":
        if sc.mode != "closed-loop":
            raise ConfigError(sc.path, "mode", f"--drive vcd runs closed-loop scenarios, not {sc.mode}")
        from . import vcd
        values = controller_mod.load_config(pathlib.Path(controller_yaml or paths.config_dir() / "controller.yaml"),
                                            overrides.get("controller"))
        result = vcd.run_vcd(sc, plant_params, vcd.load_values(vcd_yaml, overrides.get("vcd")), values)
        return Run(sc, result, vcd.summary(sc, result), plant_params, values)
    plant = Plant(plant_params)
    if sc.mode == "open-loop":
        result = run_open_loop(sc, plant)
        return Run(sc, result, open_summary(sc, result), plant_params, None)
    values = controller_mod.load_config(pathlib.Path(controller_yaml or paths.config_dir() / "controller.yaml"),
                                        overrides.get("controller"))
    ctrl = controller_mod.Controller(plant_params, values, real=real)
    if sc.mode == "level-only":
        result = run_level_only(sc, plant, ctrl)
        return Run(sc, result, level_summary(sc, result, values["design.pset"]), plant_params, values)
    result = run_closed_loop(sc, plant, ctrl, progress=progress)
    info = closed_summary(sc, result)
    info["design"] = ctrl.report
    return Run(sc, result, info, plant_params, values)
