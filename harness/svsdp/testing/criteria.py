"""Assertion helpers for the paper's acceptance criteria: tracking error
(fig. 9), chamber pressure floor (fig. 9, fig. 7), valve flow references
(decoupling method 1: valves only bleed), loop margins (table II), load
hold (section 9: drift, pressures, power).

    from svsdp.testing.criteria import assert_tracking_error, assert_pressure_floor
    run = svsdp_run("fig9-tracking")
    assert_tracking_error(run, 0.5e-3)
    assert_pressure_floor(run, 25e5, settle_s=0.5, move_floor_Pa=5e5)

A source is a closed-loop run: an svsdp.sim.run.Run, its `result` dict, the
telemetry of a running svsdp-runtime (`RuntimeClient.take_telemetry()`, a
list of Telemetry samples) or a mapping of equally long arrays named as the
logs name them (t_s, x_m, x_ref_m, v_ref_mps, pA_Pa, pB_Pa, state,
q_av_ref_m3ps, q_bv_ref_m3ps; a criterion needs only its own). Limits are
SI (m, Pa, m^3/s, deg, dB).

On failure the AssertionError says when and how far, the worst violation
first, e.g.

    tracking error 0.620 mm at t = 2.130 s exceeds 0.500 mm (state TRACKING; ...)

On success a helper returns the worst sample it saw (a `Worst`), so that a
test can print its margin.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np

from ..control.controller import STATES as STATE_NAMES

ENABLED_STATES = ("READY", "TRACKING", "HOLD")
MOTION_MARGINS = (45.0, 6.0)                 # phase margin [deg], gain margin [dB]
LEVEL_MARGINS = (50.0, 10.0)
MOTION_PRESSURES_PA = (4.0e5, 30.0e5)
LEVEL_PRESSURES_PA = (4.0e5, 30.0e5, 100.0e5)

__all__ = ["Worst", "signals", "move_segments", "assert_completed", "assert_tracking_error",
           "assert_pressure_floor", "assert_valve_flows_nonnegative", "assert_margins", "assert_load_held"]


@dataclasses.dataclass(frozen=True)
class Worst:
    """The worst sample of a criterion: its time, value, the limit, and the
    controller state there (None when the source has none)."""
    what: str
    t_s: float
    value: float
    limit: float
    state: str | None = None
    index: int | None = None


# ---- sources -------------------------------------------------------------------

_LOG = ("t_s", "x_m", "pA_Pa", "pB_Pa")
_CONTROLLER = ("x_ref_m", "v_ref_mps", "state", "q_av_ref_m3ps", "q_bv_ref_m3ps")
_TELEMETRY = {"t_s": "t_s", "x_m": "x_m", "x_ref_m": "x_ref_m", "v_ref_mps": "xdot_ref_mps", "pA_Pa": "pA_Pa",
              "pB_Pa": "pB_Pa", "state": "state"}


def signals(source) -> dict[str, np.ndarray]:
    """The arrays the criteria read, from any source (see the module doc)."""
    if hasattr(source, "result") and isinstance(getattr(source, "result"), Mapping):
        source = source.result                                    # a Run
    if isinstance(source, Mapping) and "log" in source:           # a run's result
        log, ctrl = source["log"], source.get("controller")
        out = {name: np.asarray(log[name]) for name in _LOG}
        if ctrl is not None:
            out.update({name: np.asarray(ctrl[name]) for name in _CONTROLLER if name in ctrl.dtype.names})
        return out
    if isinstance(source, np.ndarray) and source.dtype.names:
        out = {name: np.asarray(source[name]) for name in source.dtype.names}
    elif isinstance(source, Mapping):
        out = {str(name): np.asarray(value) for name, value in source.items()}
    elif isinstance(source, Sequence) and not isinstance(source, (str, bytes)):
        samples = list(source)                                     # telemetry samples
        if samples and not hasattr(samples[0], "t_s"):
            raise TypeError(f"a sequence of samples with t_s, x_m, ... expected, got {type(samples[0]).__name__}")
        out = {name: np.array([getattr(s, field) for s in samples], dtype=float if name != "state" else int)
               for name, field in _TELEMETRY.items() if not samples or hasattr(samples[0], field)}
    else:
        raise TypeError(f"cannot read signals from {type(source).__name__}: expected a Run, a run's result, "
                        "telemetry samples or a mapping of arrays")
    if "v_ref_mps" not in out and "xdot_ref_mps" in out:
        out["v_ref_mps"] = out["xdot_ref_mps"]
    return out


def _need(sig: dict, names, criterion: str) -> None:
    missing = [n for n in names if n not in sig]
    if missing:
        raise KeyError(f"{criterion} needs {', '.join(names)}; the source has no {', '.join(missing)}")
    if len(sig[names[0]]) == 0:
        raise AssertionError(f"{criterion}: the run has no samples")


def _state_name(sig: dict, k: int) -> str | None:
    if "state" not in sig:
        return None
    s = int(sig["state"][k])
    return STATE_NAMES[s] if 0 <= s < len(STATE_NAMES) else str(s)


def _state_mask(sig: dict, states) -> np.ndarray:
    n = len(sig["t_s"])
    if states is None or "state" not in sig:
        return np.ones(n, dtype=bool)
    codes = [STATE_NAMES.index(s) if isinstance(s, str) else int(s) for s in states]
    return np.isin(sig["state"], codes)


def _where(sig: dict, k: int) -> str:
    state = _state_name(sig, k)
    return f"t = {float(sig['t_s'][k]):.3f} s" + (f" (state {state})" if state else "")


def _first_and_count(bad: np.ndarray, t: np.ndarray, checked: int | None = None) -> str:
    """How many samples fail, and when the first did."""
    idx = np.flatnonzero(bad)
    of = f" of {checked} checked" if checked is not None else ""
    if len(idx) <= 1:
        return f"the only failing sample{of}"
    return f"{len(idx)}{of} samples fail, the first at t = {float(t[idx[0]]):.3f} s"


def _states_text(states) -> str:
    return "all samples" if states is None else "states " + ", ".join(str(s) for s in states)


# ---- run completion ----------------------------------------------------------

def assert_completed(run, final_state: str | None = "READY") -> None:
    """The scenario's sequence finished, the run ended in `final_state`
    (None: any but FAULT) without faults, and no NaN or inf was logged.
    Needs a Run (its summary)."""
    info, sig = run.summary, signals(run)
    t = sig["t_s"]
    problems = []
    if info.get("faults"):
        problems.append(f"faults {', '.join(info['faults'])} at the end")
    end = info.get("final_state")
    if end is not None and (end == "FAULT" or (final_state is not None and end != final_state)):
        problems.append(f"ended in {end}" + (f", not {final_state}" if final_state else "")
                        + f" at t = {float(t[-1]):.3f} s")
    if info.get("sequence_done") is False:
        problems.append("the scenario's sequence did not finish")
    if info.get("nan_detected"):
        problems.append(_first_nonfinite(run))
    if problems:
        states = sig.get("state")
        if states is not None and (states == STATE_NAMES.index("FAULT")).any():
            k = int(np.flatnonzero(states == STATE_NAMES.index("FAULT"))[0])
            problems.append(f"FAULT first at t = {float(t[k]):.3f} s")
        raise AssertionError(f"{info.get('scenario', 'run')}: " + "; ".join(problems))


def _first_nonfinite(run) -> str:
    first = None
    t = run.result["log"]["t_s"]
    for table in (run.result["log"], run.result.get("controller")):
        if table is None:
            continue
        for name in table.dtype.names:
            if table.dtype[name].kind != "f":
                continue
            bad = np.flatnonzero(~np.isfinite(table[name]))
            if bad.size and (first is None or bad[0] < first[0]):
                first = (int(bad[0]), name)
    if first is None:
        return "NaN or inf in the run"
    k, name = first
    return f"NaN or inf in {name} first at t = {float(t[k]):.3f} s"


# ---- tracking ------------------------------------------------------------------

def assert_tracking_error(source, max_error_m: float = 0.5e-3, *, states=ENABLED_STATES) -> Worst:
    """|x_ref - x| <= max_error_m over the samples in `states` (default the
    enabled states READY, TRACKING, HOLD, as the run summary's
    max_abs_tracking_error_m; None: every sample)."""
    sig = signals(source)
    _need(sig, ("t_s", "x_m", "x_ref_m"), "assert_tracking_error")
    t = sig["t_s"]
    idx = np.flatnonzero(_state_mask(sig, states))
    if idx.size == 0:
        raise AssertionError(f"tracking error: no sample in {_states_text(states)}")
    error = np.abs(sig["x_ref_m"][idx] - sig["x_m"][idx])
    error = np.where(np.isfinite(error), error, np.inf)
    k = int(idx[np.argmax(error)])
    worst = Worst("tracking error", float(t[k]), float(abs(sig["x_ref_m"][k] - sig["x_m"][k])), max_error_m,
                  _state_name(sig, k), k)
    bad = np.zeros(len(t), dtype=bool)
    bad[idx] = ~(error <= max_error_m)
    if bad.any():
        state = f"state {worst.state}; " if worst.state else ""
        raise AssertionError(
            f"tracking error {worst.value * 1e3:.3f} mm at t = {worst.t_s:.3f} s exceeds {max_error_m * 1e3:.3f} mm "
            f"({state}x_ref {float(sig['x_ref_m'][k]):.5f} m, x {float(sig['x_m'][k]):.5f} m; "
            f"{_first_and_count(bad, t)})")
    return worst


# ---- pressures -----------------------------------------------------------------

def move_segments(source) -> list[tuple[int, int]]:
    """(start, end) sample indices of each move: where the velocity
    reference is not 0, outside PRESSURIZING (end exclusive; a move still running at the end of the
    run ends with it)."""
    sig = signals(source)
    _need(sig, ("t_s", "v_ref_mps"), "move_segments")
    moving = sig["v_ref_mps"] != 0.0
    if "state" in sig:   # the PRESSURIZING strokes are no moves
        moving &= sig["state"] != STATE_NAMES.index("PRESSURIZING")
    moving = moving.astype(int)
    edges = list(np.flatnonzero(np.diff(moving)) + 1)
    starts = ([0] if moving[0] else []) + [int(i) for i in edges if moving[i]]
    ends = [int(i) for i in edges if not moving[i]] + ([len(moving)] if moving[-1] else [])
    return list(zip(starts, ends))


def _lower(sig: dict) -> tuple[np.ndarray, np.ndarray]:
    """The lower chamber pressure and which chamber it is (A or B)."""
    pa, pb = sig["pA_Pa"], sig["pB_Pa"]
    return np.minimum(pa, pb), np.where(pb < pa, "B", "A")


def assert_pressure_floor(source, floor_Pa: float = 25.0e5, *, settle_s: float = 0.5, move_floor_Pa: float = 5.0e5,
                          where=None) -> Worst:
    """The lower chamber pressure min(pA, pB) keeps off cavitation.

    Moves (default, fig. 9): at or above `floor_Pa` from `settle_s` after
    each move start to its end, and above `move_floor_Pa` throughout each
    move (None: that part is not checked). A move is where the velocity
    reference is not zero; a run without a move fails.

    where (fig. 7): a boolean mask of samples instead; the pressure is at or
    above `floor_Pa` at each of them (settle_s and move_floor_Pa unused).
    """
    sig = signals(source)
    _need(sig, ("t_s", "pA_Pa", "pB_Pa"), "assert_pressure_floor")
    t = sig["t_s"]
    lower, chamber = _lower(sig)

    def at(k):
        return f"{lower[k] / 1e5:.2f} bar (chamber {chamber[k]}) at t = {float(t[k]):.3f} s"

    def lowest(mask):
        idx = np.flatnonzero(mask)
        vals = np.where(np.isnan(lower[idx]), -np.inf, lower[idx])
        return int(idx[np.argmin(vals)])

    if where is not None:
        mask = np.asarray(where, dtype=bool)
        if mask.shape != t.shape:
            raise ValueError(f"where has shape {mask.shape}, the run {t.shape}")
        if not mask.any():
            raise AssertionError("pressure floor: `where` selects no sample")
        k = lowest(mask)
        bad = mask & ~(lower >= floor_Pa)
        if bad.any():
            state = _state_name(sig, k)
            raise AssertionError(f"lower chamber pressure {at(k)} is below {floor_Pa / 1e5:.2f} bar"
                                 + (f" (state {state})" if state else "")
                                 + f"; {_first_and_count(bad, t, int(mask.sum()))}")
        return Worst("lower chamber pressure", float(t[k]), float(lower[k]), floor_Pa, _state_name(sig, k), k)

    segments = move_segments(sig)
    if not segments:
        raise AssertionError("pressure floor: the run has no move (the velocity reference is never non-zero)")
    n = len(t)
    rows = np.arange(n)
    late_fail, move_fail = [], []         # (index, move number, start index)
    worst = None
    for number, (start, end) in enumerate(segments, 1):
        during = (rows >= start) & (rows < end)
        if move_floor_Pa is not None:
            k = lowest(during)
            if not lower[k] > move_floor_Pa:
                move_fail.append((k, number, start))
        late = during & (t >= t[start] + settle_s)
        if late.any():
            k = lowest(late)
            if worst is None or not lower[k] >= lower[worst]:
                worst = k
            if not lower[k] >= floor_Pa:
                late_fail.append((k, number, start))
    problems = []
    for fails, text in ((late_fail, f"is below {floor_Pa / 1e5:.2f} bar (from {settle_s:g} s after the move start)"),
                        (move_fail, f"is not above {(move_floor_Pa or 0) / 1e5:.2f} bar (throughout a move)")):
        if fails:
            k, number, start = min(fails, key=lambda f: -np.inf if np.isnan(lower[f[0]]) else lower[f[0]])
            others = f"; {len(fails)} of {len(segments)} moves fail" if len(fails) > 1 else ""
            problems.append(f"lower chamber pressure {at(k)} {text} in move {number} of {len(segments)} "
                            f"(started at t = {float(t[start]):.3f} s){others}")
    if problems:
        raise AssertionError("; ".join(problems))
    if worst is None:       # every move shorter than settle_s: report the lowest during the moves
        worst = lowest(np.isin(rows, np.concatenate([np.arange(s, e) for s, e in segments])))
    return Worst("lower chamber pressure", float(t[worst]), float(lower[worst]), floor_Pa, _state_name(sig, worst),
                 worst)


# ---- valves --------------------------------------------------------------------

def assert_valve_flows_nonnegative(source, *, min_flow_m3ps: float = 0.0, states=ENABLED_STATES) -> Worst:
    """Both valve flow references >= min_flow_m3ps over the samples in
    `states` (default the enabled states, as the run summary's
    min_valve_flow_ref_m3ps): with decoupling method 1 the valves only bleed
    a chamber to the tank, a negative reference asks for the impossible."""
    sig = signals(source)
    _need(sig, ("t_s", "q_av_ref_m3ps", "q_bv_ref_m3ps"), "assert_valve_flows_nonnegative")
    t = sig["t_s"]
    idx = np.flatnonzero(_state_mask(sig, states))
    if idx.size == 0:
        raise AssertionError(f"valve flows: no sample in {_states_text(states)}")
    results = []
    for valve, name in (("A", "q_av_ref_m3ps"), ("B", "q_bv_ref_m3ps")):
        q = sig[name][idx]
        k = int(idx[np.argmin(np.where(np.isnan(q), -np.inf, q))])
        bad = np.zeros(len(t), dtype=bool)
        bad[idx] = ~(q >= min_flow_m3ps)
        results.append((valve, name, k, bad))
    problems = []
    for valve, name, k, bad in sorted(results, key=lambda r: sig[r[1]][r[2]]):
        if bad.any():
            q = float(sig[name][k])
            problems.append(f"valve {valve} flow reference {q:.3g} m^3/s ({q * 6e4:.4g} l/min) at {_where(sig, k)} "
                            f"is below {min_flow_m3ps:g} m^3/s; {_first_and_count(bad, t)}")
    if problems:
        raise AssertionError("; ".join(problems))
    valve, name, k, _bad = min(results, key=lambda r: sig[r[1]][r[2]])
    return Worst(f"valve {valve} flow reference", float(t[k]), float(sig[name][k]), min_flow_m3ps,
                 _state_name(sig, k), k)


# ---- margins -------------------------------------------------------------------

def default_positions(stroke_m: float, n: int = 13) -> np.ndarray:
    """n positions from 1/14 to 13/14 of the stroke (0.05 .. 0.65 m of 0.7 m)."""
    return np.linspace(stroke_m / 14.0, stroke_m * 13.0 / 14.0, n)


def assert_margins(source, *, motion=MOTION_MARGINS, level=LEVEL_MARGINS,
                   motion_pressures_Pa=MOTION_PRESSURES_PA, level_pressures_Pa=LEVEL_PRESSURES_PA,
                   positions_m=None, delay_s: float | None = None, direction: int = 1,
                   require_stable: bool = True) -> dict:
    """Phase and gain margins of the motion and the level loop (the
    `svsdp analyze margins` table, svsdp.analysis.loops.margin_table) at or above
    motion = (deg, dB) at each of motion_pressures_Pa and level = (deg, dB)
    at each of level_pressures_Pa, at every position, and the closed loops
    stable (require_stable). A loop given as None is not checked.

    source: a margin table (margin_table's dict), a Run (its plant and
    controller configuration; the double build), or a (Plant, Controller)
    pair. positions_m default: 13 over the stroke (default_positions).
    Returns the table."""
    table = source if isinstance(source, Mapping) and "loops" in source else None
    if table is None:
        from ..analysis import loops

        if isinstance(source, tuple) and len(source) == 2:
            plant, ctrl = source
        elif hasattr(source, "plant_params") and hasattr(source, "controller_values"):
            from ..control.controller import Controller
            from ..sim.plant import Plant

            if source.controller_values is None:
                raise ValueError("assert_margins: an open-loop run has no controller")
            plant = Plant(source.plant_params)
            ctrl = Controller(source.plant_params, source.controller_values)
        else:
            raise TypeError(f"assert_margins: a margin table, a Run or (Plant, Controller) expected, "
                            f"got {type(source).__name__}")
        if positions_m is None:
            positions_m = default_positions(plant.params["cylinder.stroke"])
        pressures = sorted({float(p) for p in (motion_pressures_Pa if motion else ())}
                           | {float(p) for p in (level_pressures_Pa if level else ())})
        table = loops.margin_table(plant, ctrl, positions_m, pressures,
                                   loops.DEFAULT_DELAY_S if delay_s is None else delay_s, direction)
    problems = []
    for loop, limits, pressures in (("motion", motion, motion_pressures_Pa), ("level", level, level_pressures_Pa)):
        if not limits:
            continue
        pm_min, gm_min = limits
        rows = []
        for p0 in pressures:
            at_p = [r for r in table["loops"] if r["loop"] == loop and math.isclose(r["p0_Pa"], p0, rel_tol=1e-9)]
            if not at_p:
                problems.append(f"{loop} loop: the margin table has no row at {p0 / 1e5:g} bar")
            rows += at_p
        if not rows:
            continue

        def point(r):
            return f"x = {r['x_m']:.3f} m, p0 = {r['p0_Pa'] / 1e5:g} bar"

        def low(r, key):
            return -math.inf if math.isnan(r[key]) else r[key]

        failing = [r for r in rows if not (r["pm_deg"] >= pm_min and r["gm_dB"] >= gm_min
                                           and (r["closed_loop_stable"] or not require_stable))]
        count = f"{len(failing)} of {len(rows)} operating points of the {loop} loop fail"
        pm = min(rows, key=lambda r: low(r, "pm_deg"))
        gm = min(rows, key=lambda r: low(r, "gm_dB"))
        if not pm["pm_deg"] >= pm_min:
            problems.append(f"{loop} loop phase margin {pm['pm_deg']:.1f} deg at {point(pm)} is below {pm_min:g} deg "
                            f"(gain margin {pm['gm_dB']:.1f} dB there; {count})")
        if not gm["gm_dB"] >= gm_min:
            problems.append(f"{loop} loop gain margin {gm['gm_dB']:.1f} dB at {point(gm)} is below {gm_min:g} dB "
                            f"(phase margin {gm['pm_deg']:.1f} deg there; {count})")
        unstable = [r for r in rows if not r["closed_loop_stable"]]
        if require_stable and unstable:
            problems.append(f"{loop} loop closed-loop unstable at {point(unstable[0])}"
                            + (f" and {len(unstable) - 1} more operating points" if len(unstable) > 1 else ""))
    if problems:
        raise AssertionError("; ".join(problems))
    return table


# ---- load hold (paper section 9) ------------------------------------------------

def assert_load_held(run, *, max_drift_m: float = 0.1e-3, pressure_band_Pa: float = 2.0e5,
                     max_power_W: float | None = None) -> Worst:
    """A simulated run (svsdp.sim.run.Run) with a HOLD held its load: the
    position changed by at most max_drift_m over the hold window (hold
    request to resume request), both chamber pressures stayed within
    pressure_band_Pa (max - min) while the load-hold valves held (the whole
    window without hold valves), and, when given, the mean electrical input
    over the window was at most max_power_W. Returns the worst pressure
    band."""
    s = run.summary
    if not s.get("hold_window_s"):
        raise AssertionError("load hold: the run has no completed hold (a hold request and a resume request)")
    w0, w1 = s["hold_window_s"]
    if abs(s["hold_drift_m"]) > max_drift_m:
        raise AssertionError(f"load hold: drift {s['hold_drift_m'] * 1e3:+.3f} mm over the hold {w0:.3f}-{w1:.3f} s "
                             f"exceeds {max_drift_m * 1e3:.3f} mm")
    log, ctrl = run.result["log"], run.result["controller"]
    t = log["t_s"]
    inside = (t >= w0) & (t < w1)
    held = inside & (ctrl["hold_phase"] == 2)          # SVSDP_HOLD_PHASE_HELD
    part = held if held.any() else inside
    worst = None
    for name in ("pA_Pa", "pB_Pa"):
        p = log[name][part]
        band = float(np.ptp(p))
        idx = np.flatnonzero(part)
        k = int(idx[np.argmax(np.abs(p - p[0]))])
        if worst is None or band > worst.value:
            worst = Worst(f"{name} band during the hold", float(t[k]), band, pressure_band_Pa, "HOLD", k)
        if band > pressure_band_Pa:
            raise AssertionError(f"load hold: {name} moved over {band / 1e5:.2f} bar (limit "
                                 f"{pressure_band_Pa / 1e5:.2f} bar) while held, furthest from its start at "
                                 f"t = {float(t[k]):.3f} s ({float(log[name][k]) / 1e5:.2f} bar)")
    if max_power_W is not None and s["hold_power_W"] > max_power_W:
        raise AssertionError(f"load hold: mean input {s['hold_power_W']:.1f} W over the hold {w0:.3f}-{w1:.3f} s "
                             f"exceeds {max_power_W:.1f} W")
    return worst
