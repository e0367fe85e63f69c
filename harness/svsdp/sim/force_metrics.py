"""The figures of a run with force control (docs/control.md "Force
control"): per switch into force control, the force error a settling time
after it and the overshoot over the setpoint; per switch (into force control
and back) the largest change of the measured position and of the speed
command from one cycle to the next about it. The force is the plant's: Ap pA
- Ar pB from its chamber pressures, not the controller's estimate."""
from __future__ import annotations

import math

import numpy as np

SETTLE_S = 0.3          # the acceptance: within 2 % of the setpoint 0.3 s after the switch
SWITCH_WINDOW_S = 0.02  # cycles either side of a switch looked at for jumps


def piston_force_N(log: np.ndarray, area_a_m2: float, area_b_m2: float) -> np.ndarray:
    """F = AA pA - AB pB (N) from the plant log's chamber pressures."""
    return area_a_m2 * log["pA_Pa"] - area_b_m2 * log["pB_Pa"]


def _jumps(log: np.ndarray, ctrl: np.ndarray, k: int, n_window: int) -> dict:
    lo, hi = max(k - n_window, 0), min(k + n_window, len(log) - 1)
    return {"max_position_step_m": float(np.max(np.abs(np.diff(log["x_m"][lo:hi + 1])))),
            "max_speed_command_step_radps": float(np.max(np.abs(np.diff(ctrl["wm_ref_radps"][lo:hi + 1]))))}


def summary(requests: list[dict], force_setpoints_N: list[float], log: np.ndarray, ctrl: np.ndarray,
            period_s: float, area_a_m2: float, area_b_m2: float) -> dict | None:
    """requests: the run's accepted and refused requests ({t_s, request});
    force_setpoints_N: the setpoints of its force requests, in order. None
    for a run without force control."""
    forces = [r for r in requests if r["request"] == "force"]
    if not forces:
        return None
    force = piston_force_N(log, area_a_m2, area_b_m2)
    n_window = max(1, int(round(SWITCH_WINDOW_S / period_s)))
    ends = [r["t_s"] for r in requests if r["request"] != "force" and r["t_s"] > forces[0]["t_s"]]
    switches = []
    for r, setpoint in zip(forces, force_setpoints_N):
        k = int(round(r["t_s"] / period_s))
        later = [t for t in [f["t_s"] for f in forces] + ends if t > r["t_s"]]
        k_end = int(round(min(later) / period_s)) if later else len(log)
        k_settle = min(k + int(round(SETTLE_S / period_s)), len(log) - 1)
        step = setpoint - force[k]
        beyond = (force[k:k_end] - setpoint) * math.copysign(1.0, step) if step != 0.0 else np.zeros(1)
        switches.append({
            "t_s": float(r["t_s"]), "setpoint_N": float(setpoint), "force_at_switch_N": float(force[k]),
            "force_error_at_settle_N": float(force[k_settle] - setpoint),
            "force_error_at_settle_fraction": float(abs(force[k_settle] - setpoint) / abs(setpoint))
            if setpoint != 0.0 else math.nan,
            "overshoot_N": float(max(np.max(beyond), 0.0)),
            "overshoot_fraction_of_step": float(max(np.max(beyond), 0.0) / abs(step)) if step != 0.0 else 0.0,
            **_jumps(log, ctrl, k, n_window)})
    releases = [{"t_s": float(r["t_s"]), "request": r["request"],
                 **_jumps(log, ctrl, int(round(r["t_s"] / period_s)), n_window)} for r in requests
                if r["request"] in ("release", "move", "hold", "stop") and r["t_s"] > forces[0]["t_s"]]
    return {"settle_s": SETTLE_S, "switches": switches, "leaving": releases[:1],
            "max_force_N": float(np.max(force)), "contact_lost": bool(np.any(ctrl["force_end"] == 1))}
