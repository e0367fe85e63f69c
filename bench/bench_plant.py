"""Plant speed: the C++ plant without load-hold valves (concept none), with
POCV and with PVLH valves, against each other and against the SciPy
reference, in one run. Prints simulated seconds per wall second and the
ratios; asserts nothing (machines here are shared and noisy: each figure is
the best of several rounds, and the concepts take turns within each round,
so that a busy spell slows all three alike).

Two runs of each concept:
- fig3-open-loop, open loop as the CLI runs it with
  --set plant.load_hold.concept=none|pocv|pvlh;
- fig14-load-hold (the load lifted, held, lowered) with that concept: its
  closed-loop run once, then the plant inputs the controller gave it
  replayed open loop through the rollout (the plant's own time, without the
  controller and the Python loop; the replay reproduces the closed-loop
  run, which is checked and printed)."""
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import reference_plant  # noqa: E402
from svsdp.sim import scenario  # noqa: E402
from svsdp.sim.plant import INPUT_DTYPE, Plant, load_params  # noqa: E402
from svsdp.sim.run import run_scenario  # noqa: E402
from svsdp.sim.open_loop import plant_inputs  # noqa: E402

FIG3 = ROOT / "configs" / "scenarios" / "fig3-open-loop.yaml"
PLANT = ROOT / "configs" / "plant.yaml"
CONCEPTS = ("none", "pocv", "pvlh")
ROUNDS = 7


def best_wall(fn, repeats):
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def fig14_replay(concept):
    """The fig14-load-hold closed-loop run with this concept: (its scenario,
    the per-step plant inputs it gave the plant, its plant log)."""
    run = run_scenario("fig14-load-hold", {"plant": {"load_hold.concept": concept}})
    sc, ctrl = run.scenario, run.result["controller"]
    plant = Plant(run.plant_params)
    substeps = int(round(sc.control_period_s / plant.dt_s))
    n = len(ctrl)
    u = np.zeros(n * substeps, dtype=INPUT_DTYPE)
    u["wm_ref_radps"] = np.repeat(np.where(ctrl["drive_enable"] != 0, ctrl["wm_ref_radps"], 0.0), substeps)
    for name in ("valve_a_cmd", "valve_b_cmd", "hold_valve_a_cmd", "hold_valve_b_cmd"):
        u[name] = np.repeat(ctrl[name], substeps)
    u["load_force_N"] = np.repeat(sc.input_at("load_force", (np.arange(n) + 0.5) * sc.control_period_s), substeps)
    return sc, u, run.result["log"], substeps


def main():
    plants = {c: Plant(load_params(PLANT, {"load_hold.concept": c})) for c in CONCEPTS}
    dt = plants["none"].dt_s
    fig3 = scenario.load(FIG3)
    fig3_inputs = plant_inputs(fig3, dt)
    fig3_every = max(1, int(round(fig3.log_period_s / dt)))
    runs = {("fig3", c): (fig3.x0_m, fig3.pA0_Pa, fig3.pB0_Pa, fig3_inputs, fig3_every) for c in CONCEPTS}
    replay_check = {}
    for c in CONCEPTS:
        sc, u, closed_log, every = fig14_replay(c)
        runs[("fig14", c)] = (sc.x0_m, sc.pA0_Pa, sc.pB0_Pa, u, every)
        p = plants[c]
        p.reset(sc.x0_m, sc.pA0_Pa, sc.pB0_Pa)
        log = p.rollout(u, log_every=every)
        # the closed loop logs the plant's outputs before each period, the rollout after it
        replay_check[c] = float(np.max(np.abs(log["x_m"][:-1] - closed_log["x_m"][1:])))
    durations = {"fig3": fig3.duration_s, "fig14": len(runs[("fig14", "none")][3]) * dt}

    # the plant's own time: one rollout, without building the inputs; the
    # concepts and runs take turns in every round
    best = dict.fromkeys(runs, float("inf"))
    for _ in range(ROUNDS):
        for key, (x0, pA0, pB0, u, every) in runs.items():
            p = plants[key[1]]
            p.reset(x0, pA0, pB0)
            start = time.perf_counter()
            p.rollout(u, log_every=every)
            best[key] = min(best[key], time.perf_counter() - start)

    params = reference_plant.load_params(PLANT)
    ref_u, info = reference_plant.scenario_inputs(FIG3)
    t_eval = np.arange(0.0, info["duration_s"], 1e-3)

    def reference():
        reference_plant.simulate(params, ref_u, info["duration_s"], info["x0_m"], info["pA0_Pa"],
                                 info["pB0_Pa"], t_eval, breakpoints=info["breakpoints"])

    ref = best_wall(reference, 2)

    print(f"plant benchmark, step {dt * 1e6:.0f} us, best of {ROUNDS} rounds (concepts interleaved)")
    titles = {"fig3": f"fig3-open-loop, {durations['fig3']:g} s open loop, --set plant.load_hold.concept=...",
              "fig14": f"fig14-load-hold, {durations['fig14']:g} s: each concept's closed-loop plant inputs "
                       "replayed open loop"}
    for run in ("fig3", "fig14"):
        print(f"  {titles[run]}")
        base = best[(run, "none")]
        for c in CONCEPTS:
            wall = best[(run, c)]
            note = f"  (replay = closed loop: max |dx| {replay_check[c]:.1e} m)" if run == "fig14" else ""
            print(f"    {c:4s}: {wall * 1e3:7.1f} ms wall  {durations[run] / wall:6.0f} x real time  "
                  f"{wall / base:5.2f}x the cost of none{note}")
    cpp = best[("fig3", "none")]
    print(f"  SciPy reference on fig3 (Radau, rtol 1e-8): {ref * 1e3:8.1f} ms wall  "
          f"{fig3.duration_s / ref:6.1f} x real time; reference/C++ (none): {ref / cpp:.1f}x")
    print("  targets: every concept >= 200x real time open loop; none >= 50x the reference")


if __name__ == "__main__":
    main()
