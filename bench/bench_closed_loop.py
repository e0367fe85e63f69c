"""Closed-loop benchmark: the fig. 9 program simulated by the C rollout
(svsdp_rollout_run) and by the per-cycle path (Python steps the controller
each period), against the plant alone replaying the same inputs (the
ceiling). Real-time factors and ratios measured in this one command, best of
several interleaved repeats; asserts nothing (the machines are shared)."""
import sys
import time

import numpy as np

from svsdp import paths
from svsdp.control import controller as cm
from svsdp.sim import closed_loop
from svsdp.sim import scenario as scenario_mod
from svsdp.sim.plant import INPUT_DTYPE, Plant, load_params

REPEATS = 5
TARGET = 300.0


def main() -> int:
    sc = scenario_mod.load(paths.scenario_path("fig9-tracking"))
    params = load_params(paths.config_dir() / "plant.yaml")
    values = cm.load_config(paths.config_dir() / "controller.yaml")
    best = {"rollout": np.inf, "per-cycle": np.inf, "plant alone": np.inf}
    inputs = None
    for _ in range(REPEATS):
        run = closed_loop.run_closed_loop(sc, Plant(params), cm.Controller(params, values))
        best["rollout"] = min(best["rollout"], run["wall_time_s"])
        if inputs is None:  # the plant's inputs of the closed loop, per plant step
            ctrl, sub = run["controller"], int(round(sc.control_period_s / params["integration.step"]))
            inputs = np.zeros(len(ctrl) * sub, dtype=INPUT_DTYPE)
            inputs["wm_ref_radps"] = np.repeat(np.where(ctrl["drive_enable"] != 0, ctrl["wm_ref_radps"], 0.0), sub)
            for name in ("valve_a_cmd", "valve_b_cmd", "hold_valve_a_cmd", "hold_valve_b_cmd"):
                inputs[name] = np.repeat(ctrl[name], sub)
        plant = Plant(params)
        plant.reset(sc.x0_m, sc.pA0_Pa, sc.pB0_Pa)
        start = time.perf_counter()
        plant.rollout(inputs, log_every=sub)
        best["plant alone"] = min(best["plant alone"], time.perf_counter() - start)
        run = closed_loop.run_closed_loop(sc, Plant(params), cm.Controller(params, values), per_cycle=True)
        best["per-cycle"] = min(best["per-cycle"], run["wall_time_s"])
    print(f"closed-loop benchmark: {sc.name}, {sc.duration_s:g} s simulated, best of {REPEATS}")
    for name, wall in best.items():
        print(f"  {name:12s} {wall * 1e3:8.1f} ms   {sc.duration_s / wall:7.0f}x real time")
    print(f"  C rollout / per-cycle speed:   {best['per-cycle'] / best['rollout']:5.1f}x")
    print(f"  C rollout / plant alone speed: {best['plant alone'] / best['rollout']:5.2f} (the plant is the ceiling)")
    print(f"  C rollout {sc.duration_s / best['rollout']:.0f}x real time, target >= {TARGET:.0f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
