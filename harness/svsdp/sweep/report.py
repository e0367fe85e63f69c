"""What a sweep leaves: the samples table (Parquet or CSV), summary.json,
the figures and the printed summary."""
from __future__ import annotations

import json
import math
import pathlib
import shlex

import numpy as np

from .sample import RESULT_COLUMNS, Setup, reproduce_argv
from .spread import Spread

ERROR = "max_abs_tracking_error_m"
FORMATS = ("parquet", "csv")


def table(spread: Spread, rows: list[dict]):
    """The rows as a pandas DataFrame: index, the drawn values named
    'section.key [unit]', then RESULT_COLUMNS (units in their names)."""
    import pandas as pd

    columns = {e.name: e.column for e in spread.entries}
    frame = pd.DataFrame([{columns.get(k, k): v for k, v in row.items()} for row in rows])
    return frame[["index", *columns.values(), *RESULT_COLUMNS]]


def write_table(frame, out: pathlib.Path, fmt: str) -> pathlib.Path:
    """samples.parquet (pyarrow) or samples.csv (floats by repr: exact; NaN
    as NaN)."""
    if fmt == "parquet":
        path = out / "samples.parquet"
        frame.to_parquet(path, engine="pyarrow", index=False)
    else:
        path = out / "samples.csv"
        frame.to_csv(path, index=False, na_rep="NaN")   # floats by repr; "" stays an empty text
    return path


def read_table(path: str | pathlib.Path):
    import pandas as pd

    path = pathlib.Path(path)
    if path.suffix == ".parquet":
        return pd.read_parquet(path)
    return pd.read_csv(path, keep_default_na=False, na_values=["NaN"])


def failures(frame) -> dict[str, int]:
    """Failed samples by kind: each latched fault of a run ending in FAULT,
    DIVERGED, NAN, SEQUENCE_NOT_DONE (a sample may count under several
    faults); 'any': the failed samples."""
    counts: dict[str, int] = {}
    for failure in frame["failure"]:
        for kind in str(failure).split():
            counts[kind] = counts.get(kind, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))) | {"any": int((frame["failure"] != "").sum())}


def sensitivity(spread: Spread, frame) -> list[dict]:
    """Spearman's rank correlation (scipy.stats.spearmanr) of each drawn
    value with the max error (rho, p_value: the samples with a finite
    error) and with failing (rho_failure: against 0/1, every sample); by
    |rho| highest first."""
    from scipy.stats import spearmanr

    error = frame[ERROR].to_numpy(dtype=float)
    ok = np.isfinite(error)
    failed = (frame["failure"] != "").to_numpy(dtype=float)

    def rank(x, y):
        if len(x) < 3 or np.ptp(x) == 0.0 or np.ptp(y) == 0.0:
            return math.nan, math.nan
        res = spearmanr(x, y)
        return float(res.statistic), float(res.pvalue)

    out = []
    for e in spread.entries:
        x = frame[e.column].to_numpy(dtype=float)
        rho, p = rank(x[ok], error[ok])
        rho_f, _ = rank(x, failed)
        out.append({"key": e.name, "unit": e.unit, "rho": rho, "p_value": p, "rho_failure": rho_f,
                    "tied_to": f"{e.section}.{e.to}" if e.to else None})
    return sorted(out, key=lambda s: -abs(s["rho"]) if math.isfinite(s["rho"]) else 0.0)


def worst_order(frame, n: int) -> list[int]:
    """The n worst rows: the failed samples first, then by max error
    (a missing error, the loop never tracked, counts as the largest), then
    by sample index."""
    error = frame[ERROR].to_numpy(dtype=float)
    failed = (frame["failure"] != "").to_numpy()
    key = [(not failed[i], -(math.inf if math.isnan(error[i]) else error[i]), i) for i in range(len(frame))]
    return [k[2] for k in sorted(key)[:n]]


def _stats(values: np.ndarray) -> dict:
    finite = values[np.isfinite(values)]
    if not finite.size:
        return {"median": math.nan, "p90": math.nan, "p99": math.nan, "max": math.nan, "n": 0}
    q = np.percentile(finite, [50, 90, 99])
    return {"median": float(q[0]), "p90": float(q[1]), "p99": float(q[2]), "max": float(finite.max()),
            "n": int(finite.size)}


def summary(setup: Setup, spread: Spread, frame, *, seed: int, wall_time_s: float, timing: dict,
            worst: int, outputs: dict) -> dict:
    """summary.json: the max error's percentiles (m; samples with a finite
    error), failures by kind, times, the sensitivity ranking, and the
    `worst` samples (worst_order) with the command line that runs each
    alone."""
    errors = frame[ERROR].to_numpy(dtype=float)
    order = worst_order(frame, worst)
    names = {e.column: e.name for e in spread.entries}
    worst_rows = []
    for i in order:
        row = frame.iloc[i]
        values = {names[c]: float(row[c]) for c in names}
        argv = reproduce_argv(setup, spread, values)
        worst_rows.append({"index": int(row["index"]), ERROR: float(row[ERROR]), "final_state": row["final_state"],
                           "faults": row["faults"], "failure": row["failure"], "values": values,
                           "argv": argv, "command": shlex.join(argv)})
    return {
        "scenario": setup.scenario, "samples": int(len(frame)), "seed": seed, "spread": str(spread.path),
        "design_plant": setup.design_plant_yaml or setup.plant_yaml or "configs/plant.yaml",
        "max_abs_tracking_error_m": _stats(errors),
        "rms_tracking_error_m": _stats(frame["rms_tracking_error_m"].to_numpy(dtype=float)),
        "failures": failures(frame),
        "wall_time_s": wall_time_s, "cluster_start_s": timing["start_s"], "run_s": timing["run_s"],
        "workers": timing["workers"],
        "sensitivity": sensitivity(spread, frame),
        "worst": worst_rows,
        "outputs": outputs,
    }


def write_summary(info: dict, out: pathlib.Path) -> pathlib.Path:
    path = out / "summary.json"
    path.write_text(json.dumps(info, indent=2, allow_nan=True) + "\n")
    return path


def plots(spread: Spread, frame, sens: list[dict], out: pathlib.Path) -> list[pathlib.Path]:
    """max_error_hist.png, error_vs_parameters.png (a panel per drawn value,
    failed samples in red, those without a max error as x at 0),
    sensitivity.png (|Spearman rho| with the max error and with failing)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    err_mm = frame[ERROR].to_numpy(dtype=float) * 1e3
    failed = (frame["failure"] != "").to_numpy()
    finite = np.isfinite(err_mm)
    paths = []

    fig, ax = plt.subplots(figsize=(7, 4.5))
    bins = np.histogram_bin_edges(err_mm[finite], bins=int(np.clip(finite.sum() // 3, 5, 40))) if finite.any() else 10
    ax.hist([err_mm[finite & ~failed], err_mm[finite & failed]], bins=bins, stacked=True,
            color=["C0", "C3"], label=["finished", "failed (FAULT, NaN, sequence not done)"])
    ax.set_xlabel("max |tracking error| [mm]")
    ax.set_ylabel("samples")
    ax.set_title(f"{len(frame)} samples; {int((~finite).sum())} without a max error (never tracked, or diverged)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    paths.append(out / "max_error_hist.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    n = len(spread.entries)
    cols = min(4, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 2.9 * rows), squeeze=False, sharey=True)
    for ax, e in zip(axes.flat, spread.entries):
        x = frame[e.column].to_numpy(dtype=float)
        ax.plot(x[~failed], err_mm[~failed], ".", ms=3, color="C0")
        ax.plot(x[failed], err_mm[failed], ".", ms=3, color="C3")
        ax.plot(x[~finite], np.zeros(int((~finite).sum())), "x", ms=4, color="C3")
        ax.set_xlabel(f"{e.key} [{e.unit}]", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes[:, 0]:
        ax.set_ylabel("max |e| [mm]")
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle("max tracking error against each drawn value (red: failed; x at 0: no max error, never tracked)")
    fig.tight_layout()
    paths.append(out / "error_vs_parameters.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    fig, (ax, ax_f) = plt.subplots(1, 2, figsize=(11, 0.35 * n + 1.8), sharey=True)
    keys = [s["key"] for s in sens][::-1]
    for axis, field, title in ((ax, "rho", "with the max tracking error"), (ax_f, "rho_failure", "with failing")):
        rho = np.array([s[field] for s in sens][::-1])
        axis.barh(keys, np.nan_to_num(np.abs(rho)), color=["C3" if r > 0 else "C0" for r in rho])
        axis.set_xlim(0, 1)
        axis.set_xlabel(f"|Spearman rho| {title}")
        axis.tick_params(labelsize=8)
    fig.suptitle("sensitivity: red, the error (or failing) grows with the value; blue, it falls")
    fig.tight_layout()
    paths.append(out / "sensitivity.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths


def _mm(value: float) -> str:
    return f"{value * 1e3:.3f} mm" if math.isfinite(value) else "no tracking"


def print_summary(info: dict) -> None:
    e = info["max_abs_tracking_error_m"]
    print(f"{info['scenario']}: {info['samples']} samples (seed {info['seed']}) on {info['workers']} workers "
          f"in {info['wall_time_s']:.1f} s (cluster start {info['cluster_start_s']:.1f} s, "
          f"samples {info['run_s']:.1f} s)")
    print(f"  {'max |tracking error|, mm':<30}{'median':>9}{'p90':>9}{'p99':>9}{'max':>9}   samples that tracked")
    print(f"  {'':<30}" + "".join(f"{e[k] * 1e3:9.3f}" for k in ("median", "p90", "p99", "max")) + f"   {e['n']}")
    kinds = {k: v for k, v in info["failures"].items() if k != "any"}
    print(f"  failed: {info['failures']['any']}" + (" (" + ", ".join(f"{k} {v}" for k, v in kinds.items()) + ")"
                                                     if kinds else ""))
    print("  Spearman rho with the max error: " +
          ", ".join(f"{s['key']} {s['rho']:+.2f}" for s in info["sensitivity"][:4] if math.isfinite(s["rho"])))
    by_failure = sorted((s for s in info["sensitivity"] if math.isfinite(s["rho_failure"])),
                        key=lambda s: -abs(s["rho_failure"]))
    if by_failure:
        print("  Spearman rho with failing: " +
              ", ".join(f"{s['key']} {s['rho_failure']:+.2f}" for s in by_failure[:4]))
    for w in info["worst"][:3]:
        print(f"  worst: sample {w['index']}, {_mm(w[ERROR])}, {w['final_state'] or 'diverged'}"
              + (f" ({w['failure']})" if w["failure"] else ""))
    if info["worst"]:
        print(f"    reproduce: {info['worst'][0]['command']}")
    for name, path in info["outputs"].items():
        print(f"  {name}: {path}")
