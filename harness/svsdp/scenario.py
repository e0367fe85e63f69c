"""Scenario files (configs/scenarios/*.yaml): input tables over time."""
from __future__ import annotations

import dataclasses
import pathlib

import numpy as np

from . import config

# input name -> (unit, field of svsdp_plant_inputs_t)
INPUTS = {
    "speed_ref": ("rad/s", "wm_ref_radps"),
    "valve_a_cmd": ("1", "valve_a_cmd"),
    "valve_b_cmd": ("1", "valve_b_cmd"),
    "load_force": ("N", "load_force_N"),
}
INITIAL = {"position": "m", "pressure_a": "Pa", "pressure_b": "Pa"}
TOP_KEYS = {"scenario", "description", "duration", "log_period", "initial", "inputs"}
TABLE_KEYS = {"unit", "interpolation", "points"}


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

    def input_at(self, name: str, t_s: np.ndarray) -> np.ndarray:
        table = self.inputs.get(name)
        return table(t_s) if table else np.zeros_like(np.asarray(t_s, dtype=float))


def load(path: str | pathlib.Path) -> Scenario:
    path = pathlib.Path(path)
    doc = config.load_yaml(path)
    for key in doc:
        if key not in TOP_KEYS:
            raise config.ConfigError(path, key, f"unknown key; allowed {sorted(TOP_KEYS)}")
    for key in ("scenario", "duration", "initial", "inputs"):
        if key not in doc:
            raise config.ConfigError(path, key, "missing")
    duration = config.quantity(path, "duration", doc["duration"], "s")
    log_period = config.quantity(path, "log_period", doc.get("log_period", {"value": 1e-3, "unit": "s"}), "s")
    if duration <= 0:
        raise config.ConfigError(path, "duration", f"{duration} s must be positive")
    if log_period <= 0:
        raise config.ConfigError(path, "log_period", f"{log_period} s must be positive")
    initial = doc["initial"]
    if not isinstance(initial, dict):
        raise config.ConfigError(path, "initial", "expected a mapping")
    for key in initial:
        if key not in INITIAL:
            raise config.ConfigError(path, f"initial.{key}", f"unknown key; allowed {sorted(INITIAL)}")
    init = {key: config.quantity(path, f"initial.{key}", initial.get(key), unit) for key, unit in INITIAL.items()}
    tables = {}
    for name, node in (doc["inputs"] or {}).items():
        key = f"inputs.{name}"
        if name not in INPUTS:
            raise config.ConfigError(path, key, f"unknown input; allowed {sorted(INPUTS)}")
        tables[name] = _table(path, key, node, INPUTS[name][0])
    return Scenario(name=str(doc["scenario"]), description=str(doc.get("description", "")), path=path,
                    duration_s=duration, log_period_s=log_period, x0_m=init["position"],
                    pA0_Pa=init["pressure_a"], pB0_Pa=init["pressure_b"], inputs=tables)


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
