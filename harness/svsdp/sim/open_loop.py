"""Open-loop runs of a scenario on the plant, and their summary."""
from __future__ import annotations

import time

import numpy as np

from .plant import INPUT_DTYPE, Plant
from .scenario import INPUTS, Scenario

OPEN_BY_DEFAULT = ("hold_valve_a_cmd", "hold_valve_b_cmd")


def plant_inputs(scenario: Scenario, dt_s: float) -> np.ndarray:
    """Per-step inputs, each table sampled at the middle of its step (exact
    for step tables whose switching times are multiples of dt_s)."""
    n = int(round(scenario.duration_s / dt_s))
    t_mid = (np.arange(n) + 0.5) * dt_s
    inputs = np.zeros(n, dtype=INPUT_DTYPE)
    for name, (_unit, field) in INPUTS.items():
        if field is not None:
            inputs[field] = scenario.input_at(name, t_mid)
    for name in OPEN_BY_DEFAULT:  # load-hold valves stay open unless a table says otherwise
        if name not in scenario.inputs:
            inputs[name] = 1.0
    return inputs


def run_open_loop(scenario: Scenario, plant: Plant, dt_s: float | None = None) -> dict:
    """Simulate the scenario; returns {'log': outputs every log period,
    'inputs': the per-step inputs, 'wall_time_s': ...}."""
    dt_s = plant.dt_s if dt_s is None else dt_s
    log_every = max(1, int(round(scenario.log_period_s / dt_s)))
    inputs = plant_inputs(scenario, dt_s)
    plant.reset(scenario.x0_m, scenario.pA0_Pa, scenario.pB0_Pa)
    start = time.perf_counter()
    log = plant.rollout(inputs, log_every=log_every, dt_s=dt_s)
    wall = time.perf_counter() - start
    return {"log": log, "inputs": inputs[log_every - 1::log_every][: len(log)], "wall_time_s": wall,
            "dt_s": dt_s, "cavitation_events": int(plant.state.cavitation_events)}


def summary(scenario: Scenario, result: dict) -> dict:
    log = result["log"]
    sim_time = float(log["t_s"][-1]) if len(log) else 0.0
    wall = result["wall_time_s"]
    numeric = [name for name in log.dtype.names if log.dtype[name].kind == "f"]
    nan = any(not np.all(np.isfinite(log[name])) for name in numeric)
    return {
        "scenario": scenario.name,
        "sim_time_s": sim_time,
        "wall_time_s": wall,
        "realtime_factor": sim_time / wall if wall > 0 else float("inf"),
        "min_pA_Pa": float(np.min(log["pA_Pa"])),
        "min_pB_Pa": float(np.min(log["pB_Pa"])),
        "max_pA_Pa": float(np.max(log["pA_Pa"])),
        "max_pB_Pa": float(np.max(log["pB_Pa"])),
        "final_x_m": float(log["x_m"][-1]),
        "nan_detected": bool(nan),
        "plant_step_s": result["dt_s"],
        "cavitation_events": result["cavitation_events"],
    }
