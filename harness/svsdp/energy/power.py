"""The energy comparison of paper section 8 (fig. 10): one scenario run
with the SvSDP (for each load-hold concept asked for) and with the
valve-controlled drive, tabulated and plotted."""
from __future__ import annotations

import copy

import numpy as np

from ..sim.run import Run, run_scenario

KEYS = ("energy_in_J", "energy_out_J", "efficiency", "max_abs_tracking_error_m", "hold_power_W", "hold_drift_m")


def compare(scenario: str, overrides: dict, concepts: list[str], plant_yaml=None, controller_yaml=None,
            progress: bool = False) -> tuple[list[dict], list[tuple[str, Run]]]:
    """Rows {drive, concept, KEYS...}: the SvSDP with each load-hold concept
    (--set plant.load_hold.concept is replaced by each), then the VCD."""
    rows, runs = [], []
    for concept in concepts:
        o = copy.deepcopy(overrides)
        o.setdefault("plant", {})["load_hold.concept"] = concept
        run = run_scenario(scenario, o, plant_yaml=plant_yaml, controller_yaml=controller_yaml, progress=progress)
        rows.append({"drive": "svsdp", "concept": concept} | {k: run.summary.get(k) for k in KEYS})
        runs.append((f"SvSDP {concept}", run))
    run = run_scenario(scenario, overrides, plant_yaml=plant_yaml, controller_yaml=controller_yaml, drive="vcd")
    rows.append({"drive": "vcd", "concept": None} | {k: run.summary.get(k) for k in KEYS})
    runs.append(("VCD", run))
    return rows, runs


def table(rows: list[dict]) -> str:
    """The comparison as a fixed-width text table."""
    head = f"{'drive':<14}{'energy in':>12}{'energy out':>12}{'efficiency':>12}{'max error':>11}" \
           f"{'hold power':>12}{'hold drift':>12}"
    units = f"{'':<14}{'kJ':>12}{'kJ':>12}{'%':>12}{'mm':>11}{'W':>12}{'mm':>12}"

    def num(v, scale, fmt):
        return format(v * scale, fmt) if v is not None else "-"

    lines = [head, units]
    for r in rows:
        name = r["drive"] if r["concept"] is None else f"{r['drive']} {r['concept']}"
        lines.append(f"{name:<14}{num(r['energy_in_J'], 1e-3, '12.2f')}{num(r['energy_out_J'], 1e-3, '12.2f')}"
                     f"{num(r['efficiency'], 100, '12.1f')}{num(r['max_abs_tracking_error_m'], 1e3, '11.3f')}"
                     f"{num(r['hold_power_W'], 1, '12.1f')}{num(r['hold_drift_m'], 1e3, '12.3f')}")
    return "\n".join(lines)


def figure(path, runs: list[tuple[str, Run]]) -> None:
    """Paper fig. 10: the positions and the input/output power of each run
    (all share the scenario's control period)."""
    from ..analysis import plots

    positions, drives = [], []
    t = x_ref = None
    for label, run in runs:
        r = run.result
        if "log" in r:     # an SvSDP run
            t_run, x, p_in, p_out = r["log"]["t_s"], r["log"]["x_m"], r["log"]["electrical_power_W"], \
                r["log"]["hydraulic_output_power_W"]
            x_ref = r["controller"]["x_ref_m"] if x_ref is None else x_ref
        else:              # the VCD
            t_run, x, p_in, p_out = r["t_s"], r["x_m"], r["power_in_W"], r["power_out_W"]
        t = t_run if t is None else t
        n = min(len(t), len(t_run))
        positions.append((label, np.asarray(x[:n])))
        drives.append((label, np.asarray(p_in[:n]), np.asarray(p_out[:n])))
    n = min(len(x) for _l, x in positions)
    plots.power_figure(path, f"{runs[0][1].scenario.name}: input and output power (paper fig. 10)", t[:n],
                       x_ref[:n], [(l, x[:n]) for l, x in positions], [(l, a[:n], b[:n]) for l, a, b in drives])
