"""Scenario files (configs/scenarios/*.yaml): input tables over time."""
from __future__ import annotations

import dataclasses
import pathlib

import numpy as np

from .. import config
from ..control import controller as controller_names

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
REQUESTS = tuple(name for name in controller_names.REQUESTS if name != "none")
STATE_NAMES = tuple(controller_names.STATES)
INITIAL = {"position": "m", "pressure_a": "Pa", "pressure_b": "Pa"}
TOP_KEYS = {"scenario", "description", "mode", "duration", "log_period", "control_period", "initial", "inputs", "plant",
            "sequence"}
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
    mode: str = "open-loop"
    control_period_s: float = 1e-3
    sequence: list = dataclasses.field(default_factory=list)
    plant_overrides: dict = dataclasses.field(default_factory=dict)  # `plant:` {dotted.key: value}

    def input_at(self, name: str, t_s: np.ndarray) -> np.ndarray:
        table = self.inputs.get(name)
        return table(t_s) if table else np.zeros_like(np.asarray(t_s, dtype=float))


def load(path: str | pathlib.Path, overrides: dict | None = None) -> Scenario:
    path = pathlib.Path(path)
    doc = config.apply_overrides(config.load_yaml(path), overrides or {}, path)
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
    mode = doc.get("mode", "open-loop")
    if mode not in MODE_INPUTS:
        raise config.ConfigError(path, "mode", f"{mode!r}; expected one of {sorted(MODE_INPUTS)}")
    tables = {}
    for name, node in (doc["inputs"] or {}).items():
        key = f"inputs.{name}"
        if name not in MODE_INPUTS[mode]:
            raise config.ConfigError(path, key, f"unknown input for mode {mode}; allowed {sorted(MODE_INPUTS[mode])}")
        tables[name] = _table(path, key, node, INPUTS[name][0])
    control_period = config.quantity(path, "control_period",
                                     doc.get("control_period", {"value": 1e-3, "unit": "s"}), "s")
    if control_period <= 0:
        raise config.ConfigError(path, "control_period", f"{control_period} s must be positive")
    sequence = [_sequence_step(path, f"sequence[{i}]", step) for i, step in enumerate(doc.get("sequence") or [])]
    if sequence and mode != "closed-loop":
        raise config.ConfigError(path, "sequence", f"only closed-loop scenarios have a sequence (mode {mode})")
    # plant settings the scenario is about (e.g. load_hold.concept), as --set
    # would give them; --set still has the last word
    plant = doc.get("plant") or {}
    if not isinstance(plant, dict) or not all(isinstance(k, str) for k in plant):
        raise config.ConfigError(path, "plant", "expected a mapping {dotted.plant.key: value}")
    return Scenario(name=str(doc["scenario"]), description=str(doc.get("description", "")), path=path,
                    duration_s=duration, log_period_s=log_period, x0_m=init["position"],
                    pA0_Pa=init["pressure_a"], pB0_Pa=init["pressure_b"], inputs=tables, mode=mode,
                    control_period_s=control_period, sequence=sequence, plant_overrides=dict(plant))


def _sequence_step(path, key: str, step) -> dict:
    """One step of a closed-loop sequence: a request, or a wait."""
    if not isinstance(step, dict) or len(set(step) & {"request", "wait", "wait_state", "wait_until"}) != 1:
        raise config.ConfigError(path, key, "expected one of {request: NAME[, target]}, {wait: DURATION}, "
                                            "{wait_state: STATE}, {wait_until: TIME}")
    if "request" in step:
        name = step["request"]
        if name not in REQUESTS:
            raise config.ConfigError(path, f"{key}.request", f"{name!r}; expected one of {list(REQUESTS)}")
        allowed = {"request", "target"} if name == "move" else {"request"}
        if set(step) - allowed:
            raise config.ConfigError(path, key, f"unknown field(s) {sorted(set(step) - allowed)}")
        if name == "move":
            if "target" not in step:
                raise config.ConfigError(path, f"{key}.target", "a move needs a target (unit 'm')")
            return {"request": name, "target_m": config.quantity(path, f"{key}.target", step["target"], "m")}
        return {"request": name}
    if "wait_state" in step:
        if step["wait_state"] not in STATE_NAMES:
            raise config.ConfigError(path, f"{key}.wait_state", f"{step['wait_state']!r}; expected one of {list(STATE_NAMES)}")
        return {"wait_state": step["wait_state"]}
    kind = "wait" if "wait" in step else "wait_until"
    seconds = config.quantity(path, f"{key}.{kind}", step[kind], "s")
    if seconds < 0:
        raise config.ConfigError(path, f"{key}.{kind}", f"{seconds} s must not be negative")
    return {kind: seconds}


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
