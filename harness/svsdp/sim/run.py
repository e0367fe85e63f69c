"""Run a scenario of any mode with its configuration: the one entry point of
the CLI, the tests and the tools."""
from __future__ import annotations

import dataclasses
import json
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
    plant_params: dict              # the plant simulated
    controller_values: dict | None
    design_params: dict | None = None   # the plant the controller was designed on (plant_params unless perturbed)


DRIVES = ("svsdp", "vcd")


def run_scenario(name_or_path: str, overrides: dict | None = None, plant_yaml=None, controller_yaml=None,
                 real: str = "double", progress: bool = False, drive: str = "svsdp", vcd_yaml=None,
                 perturb: dict | None = None, design_plant_yaml=None) -> Run:
    """Load and simulate a scenario; overrides as config.parse_overrides gives
    them ({"plant": {...}, "controller": {...}, "scenario": {...}, "vcd":
    {...}}), applied over the scenario's own `plant:` settings; progress: a
    progress bar on stderr for a closed-loop run over a second. drive: the
    SvSDP, or the valve-controlled baseline (closed-loop scenarios only).

    perturb {dotted.plant.key: value}: the plant simulated differs from the
    one the controller is designed on by these values (checked by the same
    loader as --set plant.KEY, ConfigError naming the key); overrides'
    `plant` change both. design_plant_yaml: the plant file the controller is
    designed on (default plant_yaml), with the same `plant` overrides."""
    from ..config import ConfigError

    overrides = overrides or {}
    unknown = set(overrides) - {"plant", "controller", "scenario", "vcd"}
    if unknown:
        raise ConfigError("--set", sorted(unknown)[0], "the document must be plant, controller, scenario or vcd")
    if drive not in DRIVES:
        raise ConfigError("--drive", drive, f"expected one of {', '.join(DRIVES)}")
    if drive == "vcd" and (perturb or design_plant_yaml):
        raise ConfigError("--perturb", ", ".join(perturb or {}) or str(design_plant_yaml),
                          "a plant apart from the design runs with --drive svsdp")
    sc = scenario_mod.load(paths.scenario_path(name_or_path), overrides.get("scenario"))
    plant_overrides = sc.plant_overrides | (overrides.get("plant") or {})
    plant_file = pathlib.Path(plant_yaml or paths.config_dir() / "plant.yaml")
    plant_params = load_params(plant_file, plant_overrides | (perturb or {}))
    design_params = plant_params
    if perturb or design_plant_yaml:
        design_params = load_params(pathlib.Path(design_plant_yaml or plant_file), plant_overrides)
    controller_file = pathlib.Path(controller_yaml or paths.config_dir() / "controller.yaml")
    if drive == "vcd":
        if sc.mode != "closed-loop":
            raise ConfigError(sc.path, "mode", f"--drive vcd runs closed-loop scenarios, not {sc.mode}")
        from . import vcd
        values = controller_mod.load_config(controller_file, overrides.get("controller"))
        result = vcd.run_vcd(sc, plant_params, vcd.load_values(vcd_yaml, overrides.get("vcd")), values)
        return Run(sc, result, vcd.summary(sc, result), plant_params, values, plant_params)
    values = None if sc.mode == "open-loop" else controller_mod.load_config(controller_file,
                                                                            overrides.get("controller"))
    return simulate(sc, plant_params, values, design_params, real=real, progress=progress)


def simulate(sc: scenario_mod.Scenario, plant_params: dict, controller_values: dict | None,
             design_params: dict | None = None, real: str = "double", progress: bool = False,
             designs: dict | None = None) -> Run:
    """A loaded scenario on the plant plant_params, with the controller
    designed on design_params (default plant_params) from controller_values
    (None for open-loop scenarios). designs: a dict to keep the designed
    controllers in and take them from (design_key), for many runs of one
    design (the rollout starts every run from the controller's initial
    state)."""
    from .closed_loop import level_summary, run_closed_loop, run_level_only, summary as closed_summary
    from .open_loop import run_open_loop, summary as open_summary

    design_params = plant_params if design_params is None else design_params
    plant = Plant(plant_params)
    if sc.mode == "open-loop":
        result = run_open_loop(sc, plant)
        return Run(sc, result, open_summary(sc, result), plant_params, None, None)
    key = design_key(design_params, controller_values, real) if designs is not None else None
    ctrl = designs.get(key) if designs is not None else None
    if ctrl is None:
        ctrl = controller_mod.Controller(design_params, controller_values, real=real)
        if designs is not None:
            designs[key] = ctrl
    if sc.mode == "level-only":
        result = run_level_only(sc, plant, ctrl)
        return Run(sc, result, level_summary(sc, result, controller_values["design.pset"]), plant_params,
                   controller_values, design_params)
    result = run_closed_loop(sc, plant, ctrl, progress=progress)
    info = closed_summary(sc, result)
    info["design"] = ctrl.report
    return Run(sc, result, info, plant_params, controller_values, design_params)


def design_key(design_params: dict, controller_values: dict, real: str) -> str:
    """What a design depends on, as text (floats by repr: exact)."""
    return json.dumps([real, design_params, controller_values], sort_keys=True)
