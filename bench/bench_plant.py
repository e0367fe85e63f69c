"""Plant speed on fig3-open-loop: the C++ plant against the SciPy reference,
in one run. Prints simulated seconds per wall second and the ratio; asserts
nothing (machines here are shared and noisy: best of several runs)."""
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import reference_plant  # noqa: E402
from svsdp.sim import scenario  # noqa: E402
from svsdp.sim.plant import Plant  # noqa: E402
from svsdp.sim.open_loop import run_open_loop  # noqa: E402

SCENARIO = ROOT / "configs" / "scenarios" / "fig3-open-loop.yaml"
PLANT = ROOT / "configs" / "plant.yaml"


def best_wall(fn, repeats):
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def main():
    sc = scenario.load(SCENARIO)
    plant = Plant.from_yaml(PLANT)
    # the plant's own time: the rollout, without building the input arrays
    cpp = min(run_open_loop(sc, plant)["wall_time_s"] for _ in range(7))

    params = reference_plant.load_params(PLANT)
    u, info = reference_plant.scenario_inputs(SCENARIO)
    import numpy as np
    t_eval = np.arange(0.0, info["duration_s"], 1e-3)

    def reference():
        reference_plant.simulate(params, u, info["duration_s"], info["x0_m"], info["pA0_Pa"],
                                 info["pB0_Pa"], t_eval, breakpoints=info["breakpoints"])

    ref = best_wall(reference, 2)
    print(f"plant benchmark, {sc.name}, {sc.duration_s:g} s simulated, step {plant.dt_s * 1e6:.0f} us")
    print(f"  C++ plant rollout (best of 7):         {cpp * 1e3:8.1f} ms wall  {sc.duration_s / cpp:8.0f} x real time")
    print(f"  SciPy reference (Radau, rtol 1e-8):  {ref * 1e3:8.1f} ms wall  {sc.duration_s / ref:8.1f} x real time")
    print(f"  ratio reference/C++: {ref / cpp:.1f}x   (targets: >= 200x real time, >= 50x the reference)")

    # the load-hold valves cost two line-node solves per derivative evaluation
    import copy
    from svsdp.sim.plant import load_params
    print("  with load-hold valves (same rollout, baseline: concept none above):")
    for concept in ("pocv", "pvlh"):
        hold = Plant(load_params(PLANT, {"load_hold.concept": concept}))
        wall = min(run_open_loop(copy.copy(sc), hold)["wall_time_s"] for _ in range(5))
        print(f"    {concept}: {wall * 1e3:8.1f} ms wall  {sc.duration_s / wall:8.0f} x real time  "
              f"{wall / cpp:.2f}x the cost of none")


if __name__ == "__main__":
    main()
