"""Scenario files (configs/scenarios/*.yaml): input tables over time."""
from __future__ import annotations

import dataclasses
import pathlib

import numpy as np

from .. import config

# input name -> (unit, field of svsdp_plant_inputs_t)
INPUTS = {
    "speed_ref": ("rad/s", "wm_ref_radps"),
    "valve_a_cmd": ("1", "valve_a_cmd"),
    "valve_b_cmd": ("1", "valve_b_cmd"),
    "load_force": ("N", "load_force_N"),
    "hold_valve_a_cmd": ("1", "hold_valve_a_cmd"),   # PVLH plants only; 1 (open) when absent
    "hold_valve_b_cmd": ("1", "hold_valve_b_cmd"),
    "load_flow": ("m^3/s", None),   # level-only: the load flow QL the level test steps
}
# which inputs each mode reads
MODE_INPUTS = {"open-loop": {"speed_ref", "valve_a_cmd", "valve_b_cmd", "load_force", "hold_valve_a_cmd",
                             "hold_valve_b_cmd"},
               "closed-loop": {"load_force"},
               "level-only": {"load_flow", "load_force"}}
TABLE_KEYS = {"unit", "interpolation", "points"}
# the keys the harness reads itself; the others (name, mode, duration,
# periods, initial state, sequence) are the hosted layer's
# (svsdp_scenario_load), which the runtime reads its program with
HARNESS_KEYS = ("inputs", "plant")


@dataclasses.dataclass
class Table:
    """Piecewise input: `linear` interpolation or `step` (hold the last point)."""
    interpolation: str
    times_s: np.ndarray
    values: np.ndarray

    def __call__(self, t_s: np.ndarray) -> np.ndarray:
        t_s = np.asarray(t_s, dtype=float)
        if self.interpolation == "linear":
            return np.interp(t_s, self.times_s, self.values)
        index = np.searchsorted(self.times_s, t_s, side="right") - 1
        return self.values[np.clip(index, 0, len(self.values) - 1)]


@dataclasses.dataclass
class Scenario:
    name: str
    description: str
    path: pathlib.Path
    duration_s: float
    log_period_s: float
    x0_m: float
    pA0_Pa: float
    pB0_Pa: float
    inputs: dict[str, Table]
    mode: str = "open-loop"
    control_period_s: float = 1e-3
    program: object = None          # svsdp_scenario_t (cdata): the sequence, for the C sequencer and rollout
    plant_overrides: dict = dataclasses.field(default_factory=dict)  # `plant:` {dotted.key: value}

    def input_at(self, name: str, t_s: np.ndarray) -> np.ndarray:
        table = self.inputs.get(name)
        return table(t_s) if table else np.zeros_like(np.asarray(t_s, dtype=float))


def load(path: str | pathlib.Path, overrides: dict | None = None) -> Scenario:
    """A scenario file: its run (name, mode, duration, periods, initial
    state, sequence) through the hosted loader, with the overrides of those
    keys; its input tables and plant settings here."""
    from . import documents

    path = pathlib.Path(path)
    overrides = overrides or {}
    ours = {k: v for k, v in overrides.items() if k.split(".")[0] in HARNESS_KEYS}
    program = documents.load(documents.lib.svsdp_scenario_load, path,
                             {k: v for k, v in overrides.items() if k not in ours}, "svsdp_scenario_t *")
    doc = config.apply_overrides(config.load_yaml(path), ours, path)
    mode = documents.ffi.string(documents.lib.svsdp_scenario_mode_name(program.mode)).decode()
    tables = {}
    for name, node in (doc.get("inputs") or {}).items():
        key = f"inputs.{name}"
        if name not in MODE_INPUTS[mode]:
            raise config.ConfigError(path, key, f"unknown input for mode {mode}; allowed {sorted(MODE_INPUTS[mode])}")
        tables[name] = _table(path, key, node, INPUTS[name][0])
    # plant settings the scenario is about (e.g. load_hold.concept), as --set
    # would give them; --set still has the last word
    plant = doc.get("plant") or {}
    if not isinstance(plant, dict) or not all(isinstance(k, str) for k in plant):
        raise config.ConfigError(path, "plant", "expected a mapping {dotted.plant.key: value}")
    return Scenario(name=documents.ffi.string(program.name).decode(), description=str(doc.get("description", "")),
                    path=path,
                    duration_s=program.duration_s, log_period_s=program.log_period_s, x0_m=program.x0_m,
                    pA0_Pa=program.pA0_Pa, pB0_Pa=program.pB0_Pa, inputs=tables, mode=mode,
                    control_period_s=program.control_period_s, program=program, plant_overrides=dict(plant))


def _table(path, key: str, node, unit: str) -> Table:
    if not isinstance(node, dict):
        raise config.ConfigError(path, key, "expected a mapping with unit, interpolation, points")
    unknown = set(node) - TABLE_KEYS
    if unknown:
        raise config.ConfigError(path, key, f"unknown field(s) {sorted(unknown)}; allowed {sorted(TABLE_KEYS)}")
    if "unit" not in node:
        raise config.ConfigError(path, key, f"missing unit (expected '{unit}')")
    if str(node["unit"]) != unit:
        raise config.ConfigError(path, key, f"unit '{node['unit']}' given, expected '{unit}'")
    interpolation = node.get("interpolation", "linear")
    if interpolation not in ("linear", "step"):
        raise config.ConfigError(path, f"{key}.interpolation", f"{interpolation!r}; expected 'linear' or 'step'")
    points = node.get("points")
    try:
        array = np.array(points, dtype=float)
    except (TypeError, ValueError):
        array = np.zeros((0,))
    if array.ndim != 2 or array.shape[1] != 2 or len(array) == 0:
        raise config.ConfigError(path, f"{key}.points", f"expected a list of [time_s, value] pairs, got {points!r}")
    if not np.all(np.isfinite(array)):
        raise config.ConfigError(path, f"{key}.points", "contains NaN or inf")
    if np.any(np.diff(array[:, 0]) < 0):
        raise config.ConfigError(path, f"{key}.points", "times must not decrease")
    return Table(interpolation, array[:, 0], array[:, 1])
