"""Closed-loop runs: the C99 controller on the C++ plant, one control period
at a time (read, update, write), and their summary."""
from __future__ import annotations

import math
import time

import numpy as np

from .controller import STATES, Controller, fault_names
from .cstruct import dtype_of, to_record
from ._plant_cffi import ffi as plant_ffi
from .plant import OUTPUT_DTYPE, Plant
from .scenario import Scenario


class Sequencer:
    """Steps through a scenario's sequence of requests and waits."""

    def __init__(self, steps: list[dict]):
        self.steps = list(steps)
        self.index = 0
        self.wait_until_s = None
        self.events: list[dict] = []

    def next_request(self, t_s: float, state: int):
        """The request for this cycle, as (name, target_m), or None."""
        while self.index < len(self.steps):
            step = self.steps[self.index]
            if "request" in step:
                self.index += 1
                return step["request"], step.get("target_m", math.nan)
            if "wait_state" in step:
                if STATES[state] != step["wait_state"]:
                    return None
            else:
                if self.wait_until_s is None:
                    self.wait_until_s = t_s + step["wait"] if "wait" in step else step["wait_until"]
                if t_s + 1e-12 < self.wait_until_s:
                    return None
                self.wait_until_s = None
            self.index += 1
        return None


def run_closed_loop(scenario: Scenario, plant: Plant, controller: Controller) -> dict:
    """Simulate a closed-loop scenario; logs every control period."""
    period = scenario.control_period_s
    substeps = int(round(period / plant.dt_s))
    if substeps < 1 or abs(substeps * plant.dt_s - period) > 1e-12:
        raise ValueError(f"control period {period} s is not a multiple of the plant step {plant.dt_s} s")
    n = int(round(scenario.duration_s / period))
    plant.reset(scenario.x0_m, scenario.pA0_Pa, scenario.pB0_Pa)
    controller.reset(scenario.x0_m)
    ctrl_dtype = dtype_of(controller.ffi, "svsdp_controller_outputs_t")
    plant_log = np.zeros(n, dtype=OUTPUT_DTYPE)
    ctrl_log = np.zeros(n, dtype=ctrl_dtype)
    load = scenario.input_at("load_force", (np.arange(n) + 0.5) * period)
    sequencer = Sequencer(scenario.sequence)
    refusals = []
    state = 0
    start = time.perf_counter()
    for k in range(n):
        t_s = k * period
        meas = plant.state.out
        request = sequencer.next_request(t_s, state)
        name, target = request if request else ("none", math.nan)
        out = controller.step(meas.x_m, meas.pA_Pa, meas.pB_Pa, meas.wm_radps, period, name, target)
        if request and out.refusal != 0:
            refusals.append({"t_s": t_s, "request": name, "refusal": int(out.refusal)})
        state = out.state
        # one row per cycle: the measurement and what the controller made of it
        plant_log[k] = to_record(plant_ffi, meas, OUTPUT_DTYPE)
        ctrl_log[k] = to_record(controller.ffi, out, ctrl_dtype)
        plant.advance(out.wm_ref_radps, out.valve_a_cmd, out.valve_b_cmd, float(load[k]), substeps)
    wall = time.perf_counter() - start
    return {"log": plant_log, "controller": ctrl_log, "wall_time_s": wall, "dt_s": plant.dt_s,
            "cavitation_events": int(plant.state.cavitation_events), "refusals": refusals,
            "sequence_done": sequencer.index >= len(sequencer.steps)}


MOVING_STATES = (STATES.index("TRACKING"), STATES.index("HOLD"))


def summary(scenario: Scenario, result: dict) -> dict:
    """Closed-loop figures; errors over the enabled states, pressures while a
    move runs (the trajectory's velocity reference is not zero)."""
    from .simulate import summary as open_loop_summary

    info = open_loop_summary(scenario, result)
    log, ctrl = result["log"], result["controller"]
    enabled = np.isin(ctrl["state"], [STATES.index(s) for s in ("READY", "TRACKING", "HOLD")])
    error = ctrl["x_ref_m"] - log["x_m"]
    moving = ctrl["v_ref_mps"] != 0.0
    valve_refs = np.concatenate([ctrl["q_av_ref_m3ps"][enabled], ctrl["q_bv_ref_m3ps"][enabled]])
    info.update({
        "max_abs_tracking_error_m": float(np.max(np.abs(error[enabled]))) if enabled.any() else math.nan,
        "rms_tracking_error_m": float(np.sqrt(np.mean(error[enabled] ** 2))) if enabled.any() else math.nan,
        "min_valve_flow_ref_m3ps": float(np.min(valve_refs)) if valve_refs.size else math.nan,
        "min_chamber_pressure_while_moving_Pa":
            float(np.min(np.minimum(log["pA_Pa"], log["pB_Pa"])[moving])) if moving.any() else math.nan,
        "final_state": STATES[int(ctrl["state"][-1])],
        "faults": fault_names(int(ctrl["faults"][-1])),
        "refusals": result["refusals"],
        "sequence_done": result["sequence_done"],
    })
    numeric = [name for name in ctrl.dtype.names if ctrl.dtype[name].kind == "f"]
    info["nan_detected"] = bool(info["nan_detected"] or any(not np.all(np.isfinite(ctrl[n])) for n in numeric))
    return info
