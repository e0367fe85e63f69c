"""Energy and load-hold figures of a run (paper section 8, figs. 10-11).

Input energy counts only drawn power: what the drive regenerates while the
load is lowered goes to its brake resistor (a drive without a regenerative
front end), so it is reported apart and never subtracted. Output energy is
the work done on the load, xdot * F_L, where positive."""
from __future__ import annotations

import math

import numpy as np


def hold_window(requests: list[dict]) -> tuple[float, float] | None:
    """(start_s, end_s) of the first hold: from the hold request to the next
    resume request (or None when the run has no completed hold)."""
    start = next((r["t_s"] for r in requests if r["request"] == "hold"), None)
    if start is None:
        return None
    end = next((r["t_s"] for r in requests if r["request"] == "resume" and r["t_s"] > start), None)
    return None if end is None else (start, end)


def summary(t_s: np.ndarray, power_in_W: np.ndarray, power_out_W: np.ndarray, x_m: np.ndarray,
            window: tuple[float, float] | None, extra: dict[str, np.ndarray] | None = None) -> dict:
    """Energy keys for samples held over their period (t_s equally spaced).
    extra: more power signals whose hold means are reported as hold_<name>."""
    dt = float(t_s[1] - t_s[0]) if len(t_s) > 1 else 0.0
    drawn = np.maximum(power_in_W, 0.0)
    info = {
        "energy_in_J": float(np.sum(drawn) * dt),
        "energy_regenerated_J": float(-np.sum(np.minimum(power_in_W, 0.0)) * dt),
        "energy_out_J": float(np.sum(np.maximum(power_out_W, 0.0)) * dt),
    }
    info["efficiency"] = info["energy_out_J"] / info["energy_in_J"] if info["energy_in_J"] > 0 else math.nan
    if window is None:
        info.update({"hold_window_s": None, "hold_power_W": None, "hold_drift_m": None})
        return info
    inside = (t_s >= window[0]) & (t_s < window[1])
    info["hold_window_s"] = [float(window[0]), float(window[1])]
    info["hold_power_W"] = float(np.mean(drawn[inside]))
    index = np.flatnonzero(inside)
    info["hold_drift_m"] = float(x_m[index[-1]] - x_m[index[0]])
    for name, signal in (extra or {}).items():
        info[f"hold_{name}"] = float(np.mean(signal[inside]))
    return info
