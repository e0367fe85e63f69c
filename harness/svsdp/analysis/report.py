"""`svsdp report`: figures in the paper's style and a summary, from an MCAP log.

    svsdp report run.mcap --out DIR

Two kinds of log:

* `svsdp record` (channel /svsdp/telemetry, optionally /svsdp/status): the
  runtime's telemetry. DIR/fig9-tracking.png: (a) position and reference in
  mm, (b) tracking error in mm (READY, TRACKING, HOLD; not the stop ramp),
  (c) chamber pressures in bar, (d) the controller's decoupled flows QL and
  QH in L/min: the telemetry carries the valve *commands* and QL/QH, not the
  valve flow references of the paper's fig. 9 (d). DIR/fig7-level.png: (a)
  valve commands in %, (b) chamber pressures in bar, (c)
  load flow QL in L/min, (d) velocity: the reference and the one
  differentiated from the position (the telemetry has no measured velocity).
  DIR/drive.png: state, motor speed and its reference, the level variable pH
  and its reference. The controlled stop is shaded grey.
* `svsdp simulate --mcap` (channels /svsdp/plant and /svsdp/controller): the
  harness's own figures (plots.tracking_figure, plots.level_figure).

DIR/summary.json is recomputed from the log. For a telemetry log, as the
runtime computes its summary: max_abs_tracking_error_m over READY, TRACKING
and HOLD outside the controlled stop; min_pA_Pa, min_pB_Pa over every
sample; cycles; final_state; state_at_stop; the counters and latency
figures of the final status (running false) when the log has it. The runtime
accumulates over every cycle while telemetry comes every
dds.telemetry_decimation-th cycle: the figures are exact only at decimation
1 with no sample lost (`log` in the summary says what was lost). The stop
ramp is not marked in the telemetry; it is found as the trailing samples
STOPPING (the QUICK_STOP at exit) or with the safe valve commands of the
disabled drive (those of the last sample), at most stop_ramp_s (the
runtime's cycle.stop_time) + 2 periods long, and only
when the log has the runtime's end (the final status, or a last state
DISABLED or FAULT). A log cut off (recorder killed) is read up to the cut. For a simulate log: the harness summary's keys that
the log allows (closed_loop.summary; `not_in_log` lists the others).
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import struct
from typing import Optional

import numpy as np

from ..control.controller import STATES  # svsdp_state_t names, from the library

TELEMETRY = "/svsdp/telemetry"
STATUS = "/svsdp/status"
PLANT = "/svsdp/plant"
CONTROLLER = "/svsdp/controller"

ENABLED = (2, 3, 4)                                                           # READY, TRACKING, HOLD

TELEMETRY_FIELDS = ("cycle", "t_s", "x_m", "x_ref_m", "xdot_ref_mps", "pA_Pa", "pB_Pa", "pH_Pa", "pH_ref_Pa",
                    "wm_radps", "wm_ref_radps", "valve_a_cmd", "valve_b_cmd", "ql_m3ps", "qh_m3ps", "state")
STATUS_FIELDS = ("cycle", "state_name", "running")
PLANT_FIELDS = ("t_s", "x_m", "xdot_mps", "pA_Pa", "pB_Pa")
CONTROLLER_FIELDS = ("x_ref_m", "xdot_ref_mps", "ql_m3ps", "q_av_ref_m3ps", "q_bv_ref_m3ps", "valve_a_cmd",
                     "valve_b_cmd", "state", "faults")

# counters of the final status that the runtime's summary has under the same name
STATUS_SUMMARY_KEYS = ("overruns", "latency_p50_s", "latency_p99_s", "latency_p999_s", "latency_max_s",
                       "exec_max_s", "rt_active", "faults", "rx_frames", "tx_frames", "unknown_id", "wrong_dlc",
                       "out_of_range", "malformed", "overflow", "input_timeouts", "commands_accepted",
                       "commands_rejected", "last_rejection")


class ReportError(ValueError):
    """The log cannot be reported on (it names what is missing)."""


def _bad_mcap_errors() -> tuple:
    from mcap.exceptions import McapError
    return (McapError, ValueError, EOFError, struct.error)   # what the mcap reader raises on bad bytes


_BAD_MCAP = _bad_mcap_errors()


# ---- reading ----------------------------------------------------------------

class Log:
    """An MCAP file's JSON channels: topic -> messages (dicts, file order)
    and log times; the schema properties of each channel. A file that was
    not finished (the recorder killed: no summary section, a cut-off last
    record) is read record by record up to where it ends (`truncated`)."""

    def __init__(self, path: str | pathlib.Path):
        self.path = pathlib.Path(path)
        self.truncated = False
        self._clear()
        try:
            self._read_indexed()
        except ReportError:
            raise
        except FileNotFoundError:
            raise ReportError(f"{self.path}: no such file") from None
        except _BAD_MCAP as exc:
            self._clear()
            try:
                self._read_stream()
            except ReportError:
                raise
            except _BAD_MCAP:
                pass
            if not any(self.messages.values()):
                raise ReportError(f"{self.path}: not a readable MCAP file ({type(exc).__name__}: {exc})") from None
            self.truncated = True

    def _clear(self) -> None:
        self.messages: dict[str, list[dict]] = {}
        self.log_times: dict[str, list[int]] = {}
        self.schema_fields: dict[str, Optional[set]] = {}
        self.channel_metadata: dict[str, dict] = {}
        self.metadata: dict[str, dict] = {}

    def _read_indexed(self) -> None:
        from mcap.reader import make_reader

        with open(self.path, "rb") as stream:
            reader = make_reader(stream)
            summary = reader.get_summary()
            if summary is not None:
                for ch in summary.channels.values():
                    self._channel(ch, summary.schemas.get(ch.schema_id))
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                self._channel(channel, schema)
                self._message(channel, message)
            for rec in reader.iter_metadata():
                self.metadata[rec.name] = dict(rec.metadata)

    def _read_stream(self) -> None:
        from mcap.records import Channel, Message, Metadata, Schema
        from mcap.stream_reader import StreamReader

        schemas, channels = {}, {}
        with open(self.path, "rb") as stream:
            for rec in StreamReader(stream).records:       # raises where the file is cut off
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                    self._channel(rec, schemas.get(rec.schema_id))
                elif isinstance(rec, Message) and rec.channel_id in channels:
                    self._message(channels[rec.channel_id], rec)
                elif isinstance(rec, Metadata):
                    self.metadata[rec.name] = dict(rec.metadata)

    def _message(self, channel, message) -> None:
        if channel.message_encoding != "json":
            return
        try:
            data = json.loads(message.data)
        except ValueError as exc:
            raise ReportError(f"{self.path}: {channel.topic}: a message is not JSON: {exc}") from None
        self.messages[channel.topic].append(data)
        self.log_times[channel.topic].append(int(message.log_time))

    def _channel(self, channel, schema) -> None:
        topic = channel.topic
        if topic in self.messages:
            return
        self.messages[topic] = []
        self.log_times[topic] = []
        self.channel_metadata[topic] = dict(channel.metadata or {})
        fields = None
        if schema is not None and schema.encoding == "jsonschema":
            try:
                fields = set(json.loads(schema.data).get("properties", {}))
            except ValueError:
                fields = None
        self.schema_fields[topic] = fields

    @property
    def topics(self) -> list[str]:
        return sorted(self.messages)

    def require(self, topic: str, fields) -> list[str]:
        """What `topic` lacks of `fields` (schema and messages), as phrases."""
        if topic not in self.messages:
            return [f"channel {topic}"]
        problems = []
        if not self.messages[topic]:
            problems.append(f"messages on {topic}")
        have = self.schema_fields.get(topic)
        if self.messages[topic]:
            first = set(self.messages[topic][0])
            have = first if have is None else have & first
        missing = [f for f in fields if have is not None and f not in have]
        if missing:
            problems.append(f"fields {', '.join(missing)} of {topic}")
        return problems

    def column(self, topic: str, name: str, dtype=float) -> np.ndarray:
        values = [m.get(name) for m in self.messages[topic]]
        if dtype is float:
            return np.array([np.nan if v is None else v for v in values], dtype=float)
        return np.array(values, dtype=dtype)


def load(path: str | pathlib.Path) -> tuple[str, Log]:
    """The kind of log ('record' or 'simulate') and its contents; ReportError
    naming the missing channels or fields."""
    log = Log(path)
    if TELEMETRY in log.messages:
        problems = log.require(TELEMETRY, TELEMETRY_FIELDS)
        if STATUS in log.messages and log.messages[STATUS]:
            problems += log.require(STATUS, STATUS_FIELDS)
        if problems:
            raise ReportError(f"{log.path}: a `svsdp record` log needs " + "; ".join(problems))
        return "record", log
    if PLANT in log.messages or CONTROLLER in log.messages:
        problems = log.require(PLANT, PLANT_FIELDS) + log.require(CONTROLLER, CONTROLLER_FIELDS)
        if problems:
            raise ReportError(f"{log.path}: a `svsdp simulate` log needs " + "; ".join(problems)
                              + (" (an open-loop run has no controller channel: nothing to report on)"
                                 if CONTROLLER not in log.messages else ""))
        return "simulate", log
    have = ", ".join(log.topics) or "none"
    raise ReportError(f"{log.path}: missing channel {TELEMETRY} (a `svsdp record` log) or channels {PLANT} and "
                      f"{CONTROLLER} (a `svsdp simulate --mcap` log); channels in the file: {have}")


# ---- telemetry (svsdp record) ----------------------------------------------

def telemetry_arrays(log: Log) -> dict[str, np.ndarray]:
    """The telemetry columns sorted by cycle, duplicates dropped."""
    cycles = log.column(TELEMETRY, "cycle", dtype=np.int64)
    order = np.argsort(cycles, kind="stable")
    keep = np.ones(len(order), dtype=bool)
    keep[1:] = np.diff(cycles[order]) != 0
    order = order[keep]
    cols = {name: log.column(TELEMETRY, name)[order] for name in TELEMETRY_FIELDS if name not in ("cycle", "state")}
    cols["cycle"] = cycles[order]
    cols["state"] = log.column(TELEMETRY, "state", dtype=np.int64)[order]
    cols["log_time_ns"] = np.array(log.log_times[TELEMETRY], dtype=np.int64)[order]
    return cols


def _final_status(log: Log) -> tuple[Optional[dict], bool]:
    statuses = log.messages.get(STATUS) or []
    for s in reversed(statuses):
        if s.get("running") is False:
            return s, True
    if statuses:
        return max(statuses, key=lambda s: s.get("cycle", -1)), False
    return None, False


def stop_ramp_mask(tel: dict, runtime_ended: bool, stop_ramp_s: float, period_s: float) -> np.ndarray:
    """The samples of the controlled stop (see the module text)."""
    n = len(tel["cycle"])
    mask = np.zeros(n, dtype=bool)
    if n == 0 or not runtime_ended:
        return mask
    va, vb = tel["valve_a_cmd"], tel["valve_b_cmd"]
    safe_a, safe_b = va[-1], vb[-1]
    same = ((va == safe_a) & (vb == safe_b)) | (tel["state"] == STATES.index("STOPPING"))
    k = n
    while k > 0 and same[k - 1]:
        k -= 1
    limit = tel["t_s"][-1] - stop_ramp_s - 2 * period_s
    idx = np.arange(n)
    mask[(idx >= k) & (tel["t_s"] >= limit)] = True
    return mask


def record_summary(log: Log, stop_ramp_s: float = 0.2) -> tuple[dict, dict]:
    """The runtime summary's figures recomputed from a `svsdp record` log, and
    the arrays the figures use."""
    tel = telemetry_arrays(log)
    cycles, t, state = tel["cycle"], tel["t_s"], tel["state"]
    steps = np.diff(cycles)
    decimation = int(np.gcd.reduce(steps)) if steps.size else 1
    decimation = max(decimation, 1)
    if steps.size and np.any(np.diff(t) > 0):
        period_s = float(f"{np.median(np.diff(t) / steps):.12g}")
    else:
        period_s = math.nan
    final, final_seen = _final_status(log)
    last_state = int(state[-1])
    # the runtime leaves its loop only DISABLED or FAULT, after the stop ramp
    runtime_ended = final_seen or last_state in (STATES.index("DISABLED"), STATES.index("FAULT"))
    ramp = stop_ramp_mask(tel, runtime_ended, stop_ramp_s, period_s if math.isfinite(period_s) else 0.0)
    enabled = np.isin(state, ENABLED)
    counted = enabled & ~ramp
    error = tel["x_ref_m"] - tel["x_m"]
    lost = int(np.sum(steps // decimation - 1)) if steps.size else 0
    log_gaps = np.diff(np.sort(tel["log_time_ns"])) * 1e-9
    first_cycle = int(cycles[0])

    info: dict = {"source": "svsdp record", "file": str(log.path)}
    if final_seen:
        info["cycles"] = int(final["cycle"])
    else:
        info["cycles"] = int(cycles[-1]) + 1       # at least; a later end is not in the log
    info["period_s"] = period_s
    info["max_abs_tracking_error_m"] = float(np.max(np.abs(error[counted]))) if counted.any() else math.nan
    info["rms_tracking_error_m"] = float(np.sqrt(np.mean(error[counted] ** 2))) if counted.any() else math.nan
    info["min_pA_Pa"] = float(np.nanmin(tel["pA_Pa"]))
    info["min_pB_Pa"] = float(np.nanmin(tel["pB_Pa"]))
    info["max_pA_Pa"] = float(np.nanmax(tel["pA_Pa"]))
    info["max_pB_Pa"] = float(np.nanmax(tel["pB_Pa"]))
    info["final_state"] = final["state_name"] if final_seen else _state_name(last_state)
    before = np.flatnonzero(~ramp)
    if ramp.any() and before.size:
        info["state_at_stop"] = _state_name(int(state[before[-1]]))
    if final is not None:
        for key in STATUS_SUMMARY_KEYS:
            if key in final:
                info[key] = final[key]
        info["fault_reasons"] = [r for r in str(final.get("fault_reasons", "")).split(",") if r]
    info["log"] = {
        "telemetry_samples": int(len(cycles)),
        "telemetry_decimation": decimation,
        "first_cycle": first_cycle,
        "last_cycle": int(cycles[-1]),
        "missing_samples": lost + (first_cycle // decimation),
        "max_cycle_step": int(steps.max()) if steps.size else 0,
        "max_log_time_gap_s": float(log_gaps.max()) if log_gaps.size else 0.0,
        "status_samples": len(log.messages.get(STATUS, [])),
        "final_status": bool(final_seen),
        "runtime_end_in_log": bool(runtime_ended),
        "stop_ramp_samples": int(ramp.sum()),
        "exact": bool(decimation == 1 and lost == 0 and first_cycle == 0 and final_seen),
        "channels": {topic: len(msgs) for topic, msgs in log.messages.items()},
    }
    not_in_log = ["skipped_cycles", "exec_p999_s", "io"]
    if final is None:
        not_in_log += list(STATUS_SUMMARY_KEYS) + ["fault_reasons"]
    if not ramp.any():
        not_in_log.append("state_at_stop")
    info["not_in_log"] = not_in_log
    tel["error_m"] = np.where(counted, error, np.nan)
    tel["stop_ramp"] = ramp
    return info, tel


def _state_name(k: int) -> str:
    return STATES[k] if 0 <= k < len(STATES) else f"STATE_{k}"


def _shade_stop(axes, t, ramp) -> None:
    """Grey the controlled stop (excluded from the tracking error)."""
    if ramp.any():
        for ax in axes.flat:
            ax.axvspan(t[ramp][0], t[ramp][-1], color="0.85", alpha=0.6, lw=0, zorder=0)


def record_figures(out_dir: pathlib.Path, title: str, tel: dict) -> list[pathlib.Path]:
    from . import plots

    t = tel["t_s"]
    written = []
    # fig. 9 layout
    fig, axes = plots.figure()
    plots.position_panel(axes[0, 0], t, tel["x_ref_m"], tel["x_m"])
    plots.error_panel(axes[0, 1], t, tel["error_m"])
    plots.pressure_panel(axes[1, 0], t, tel["pA_Pa"], tel["pB_Pa"], "(c) chamber pressures")
    plots.lines(axes[1, 1], t, [(tel["ql_m3ps"] * 6e4, "$Q_L$", "C0"), (tel["qh_m3ps"] * 6e4, "$Q_H$", "C1")],
                "flow [L/min]", "(d) load and level flow references")
    _shade_stop(axes, t, tel["stop_ramp"])
    path = out_dir / "fig9-tracking.png"
    plots.finish(fig, axes, title, path)
    written.append(path)
    # fig. 7 layout (telemetry has no measured velocity: it is derived from x)
    fig, axes = plots.figure()
    plots.valve_command_panel(axes[0, 0], t, tel["valve_a_cmd"], tel["valve_b_cmd"])
    plots.pressure_panel(axes[0, 1], t, tel["pA_Pa"], tel["pB_Pa"], "(b) chamber pressures")
    plots.load_flow_panel(axes[1, 0], t, tel["ql_m3ps"])
    velocity = [(tel["xdot_ref_mps"] * 1e3, r"$\dot{x}_{ref}$", "k--")]
    if len(t) > 2:
        velocity.append((np.gradient(tel["x_m"], t) * 1e3, r"$\dot{x}$ (from $x$)", "C0"))
    plots.lines(axes[1, 1], t, velocity, plots.velocity_label(), "(d) cylinder velocity")
    _shade_stop(axes, t, tel["stop_ramp"])
    path = out_dir / "fig7-level.png"
    plots.finish(fig, axes, title, path)
    written.append(path)
    # drive: state, motor speed, level pressure
    fig, axes = plots.plt.subplots(3, 1, figsize=(11, 8), sharex=True, squeeze=False)
    axes[0, 0].step(t, tel["state"], where="post")
    axes[0, 0].set_yticks(range(len(STATES)), STATES, fontsize=8)
    axes[0, 0].set_title("(a) supervisor state")
    plots.lines(axes[1, 0], t, [(tel["wm_ref_radps"], r"$\omega_{m,ref}$", "k--"), (tel["wm_radps"], r"$\omega_m$", "C0")],
                "speed [rad/s]", "(b) motor speed")
    plots.lines(axes[2, 0], t, [(tel["pH_ref_Pa"] / 1e5, r"$p_{H,ref}$", "k--"), (tel["pH_Pa"] / 1e5, "$p_H$", "C0")],
                "pressure [bar]", "(c) level pressure and its reference")
    _shade_stop(axes, t, tel["stop_ramp"])
    path = out_dir / "drive.png"
    axes[0, 0].grid(True, alpha=0.3)
    plots.finish(fig, axes[1:], title, path)      # (the x label under the last row only)
    written.append(path)
    return written


# ---- svsdp simulate logs ----------------------------------------------------

def simulate_arrays(log: Log) -> tuple[np.ndarray, np.ndarray]:
    """Structured arrays in the field names of plots.py: the plant log and the
    controller outputs (xdot_ref_mps -> v_ref_mps)."""
    n = min(len(log.messages[PLANT]), len(log.messages[CONTROLLER]))
    plant_names = sorted(log.schema_fields.get(PLANT) or set(log.messages[PLANT][0]))
    plant = np.zeros(n, dtype=[(name, "f8") for name in plant_names])
    for name in plant_names:
        plant[name] = log.column(PLANT, name)[:n]
    ctrl_names = sorted(log.schema_fields.get(CONTROLLER) or set(log.messages[CONTROLLER][0]))
    ints = {"state", "faults", "flags"}
    dtype = [("v_ref_mps" if name == "xdot_ref_mps" else name, "i8" if name in ints else "f8") for name in ctrl_names]
    ctrl = np.zeros(n, dtype=dtype)
    for name in ctrl_names:
        col = log.column(CONTROLLER, name)[:n]
        ctrl["v_ref_mps" if name == "xdot_ref_mps" else name] = np.nan_to_num(col) if name in ints else col
    return plant, ctrl


def simulate_summary(log: Log) -> tuple[dict, np.ndarray, np.ndarray]:
    """closed_loop.summary's keys that the log allows."""
    plant, ctrl = simulate_arrays(log)
    meta = log.channel_metadata.get(PLANT, {})
    enabled = np.isin(ctrl["state"], ENABLED)
    error = ctrl["x_ref_m"] - plant["x_m"]
    moving = ctrl["v_ref_mps"] != 0.0
    valve_refs = np.concatenate([ctrl["q_av_ref_m3ps"][enabled], ctrl["q_bv_ref_m3ps"][enabled]])
    numeric = [n for n in plant.dtype.names] + [n for n in ctrl.dtype.names if ctrl.dtype[n].kind == "f"]
    nan = any(not np.all(np.isfinite(plant[n] if n in plant.dtype.names else ctrl[n])) for n in numeric)
    fault_bits = int(ctrl["faults"][-1])
    try:
        from ..control.controller import fault_names
        faults = fault_names(fault_bits)
    except Exception:      # the controller binding is not built: the bits
        faults = [f"bit{i}" for i in range(32) if fault_bits & (1 << i)]
    info = {
        "source": "svsdp simulate",
        "file": str(log.path),
        "scenario": meta.get("scenario", ""),
        "sim_time_s": float(plant["t_s"][-1]),
        "min_pA_Pa": float(np.min(plant["pA_Pa"])),
        "min_pB_Pa": float(np.min(plant["pB_Pa"])),
        "max_pA_Pa": float(np.max(plant["pA_Pa"])),
        "max_pB_Pa": float(np.max(plant["pB_Pa"])),
        "final_x_m": float(plant["x_m"][-1]),
        "nan_detected": bool(nan),
        "max_abs_tracking_error_m": float(np.max(np.abs(error[enabled]))) if enabled.any() else math.nan,
        "rms_tracking_error_m": float(np.sqrt(np.mean(error[enabled] ** 2))) if enabled.any() else math.nan,
        "min_valve_flow_ref_m3ps": float(np.min(valve_refs)) if valve_refs.size else math.nan,
        "min_chamber_pressure_while_moving_Pa":
            float(np.min(np.minimum(plant["pA_Pa"], plant["pB_Pa"])[moving])) if moving.any() else math.nan,
        "final_state": _state_name(int(ctrl["state"][-1])),
        "faults": faults,
        "log": {"samples": int(len(plant)), "channels": {t: len(m) for t, m in log.messages.items()}},
        "not_in_log": ["wall_time_s", "realtime_factor", "plant_step_s", "cavitation_events", "refusals",
                       "sequence_done", "design"],
    }
    if set(POWER_FIELDS) <= set(plant.dtype.names):
        info.update(energy_from_log(plant, ctrl))
    return info, plant, ctrl


POWER_FIELDS = ("electrical_power_W", "hydraulic_output_power_W", "copper_loss_W", "pump_power_W")
HOLD_FIELDS = ("p_line_a_Pa", "p_line_b_Pa", "hold_a_opening", "hold_b_opening")


def hold_window_from_states(t: np.ndarray, state: np.ndarray) -> Optional[tuple[float, float]]:
    """The first HOLD: from its first sample to the first sample after it (a
    run's hold window runs from the hold request to the resume request, and
    the controller reports HOLD from the request's cycle on)."""
    hold = np.flatnonzero(state == STATES.index("HOLD"))
    if hold.size == 0:
        return None
    end = hold[0] + int(np.argmax(np.diff(np.append(hold, -1)) != 1)) + 1
    return (float(t[hold[0]]), float(t[end])) if end < len(t) else None


def energy_from_log(plant: np.ndarray, ctrl: np.ndarray) -> dict:
    """svsdp.energy.metrics's keys recomputed from a log with the power fields."""
    from ..energy import metrics as energy

    window = hold_window_from_states(plant["t_s"], ctrl["state"])
    return energy.summary(plant["t_s"], plant["electrical_power_W"], plant["hydraulic_output_power_W"],
                          plant["x_m"], window,
                          {"copper_loss_W": plant["copper_loss_W"], "pump_power_W": plant["pump_power_W"]})


# ---- the report -------------------------------------------------------------

def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.generic):
        return _json_safe(value.item())
    return value


def report(path: str | pathlib.Path, out_dir: str | pathlib.Path, stop_ramp_s: Optional[float] = None,
           figures: bool = True) -> dict:
    """Write DIR/summary.json and the figures; the summary (with 'figures')."""
    kind, log = load(path)
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    title = pathlib.Path(path).name
    written: list[pathlib.Path] = []
    if kind == "record":
        if stop_ramp_s is None:
            meta = log.metadata.get("svsdp.record", {})
            try:
                stop_ramp_s = float(meta["stop_ramp_s"])
            except (KeyError, ValueError):
                from ..io.record import runtime_defaults
                stop_ramp_s = runtime_defaults()["stop_ramp_s"]
        info, tel = record_summary(log, stop_ramp_s)
        info["log"]["stop_ramp_s"] = stop_ramp_s
        if figures:
            written = record_figures(out, f"{title}: svsdp-runtime telemetry", tel)
    else:
        info, plant, ctrl = simulate_summary(log)
        if figures:
            from . import plots
            name = info["scenario"] or title
            written = [out / "fig9-tracking.png", out / "fig7-level.png"]
            plots.tracking_figure(written[0], f"{name} (from {title})", plant, ctrl)
            plots.level_figure(written[1], f"{name} (from {title})", plant, ctrl)
            if "energy_in_J" in info:      # fig. 10b: input and output power
                written.append(out / "fig10-power.png")
                plots.power_figure(written[-1], f"{name} (from {title})", plant["t_s"], ctrl["x_ref_m"],
                                   [("SvSDP", plant["x_m"])],
                                   [("SvSDP", plant["electrical_power_W"], plant["hydraulic_output_power_W"])])
            if info.get("hold_window_s") and set(HOLD_FIELDS) <= set(plant.dtype.names):   # figs. 11 and 14
                written.append(out / "fig11-14-load-hold.png")
                plots.load_hold_figure(written[-1], f"{name} (from {title})", plant, ctrl, info["hold_window_s"])
    info["log"]["truncated"] = log.truncated
    info["figures"] = [str(p) for p in written]
    (out / "summary.json").write_text(json.dumps(_json_safe(info), indent=2) + "\n")
    return info


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("mcap", metavar="FILE.mcap", help="a log of `svsdp record` or of `svsdp simulate --mcap`")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the PNG figures and summary.json")
    p.add_argument("--stop-ramp", type=float, metavar="S",
                   help="the runtime's cycle.stop_ramp (default: as recorded, else configs/runtime.yaml)")
    p.add_argument("--no-figures", action="store_true", help="summary.json only")


def cmd_report(args) -> int:
    info = report(args.mcap, args.out, stop_ramp_s=args.stop_ramp, figures=not args.no_figures)
    err = info.get("max_abs_tracking_error_m")
    parts = [f"{info['source']} log {args.mcap}"]
    if "cycles" in info:
        lg = info["log"]
        parts.append(f"{info['cycles']} cycles, {lg['telemetry_samples']} telemetry samples "
                     f"(decimation {lg['telemetry_decimation']}, {lg['missing_samples']} missing)")
    if err is not None and math.isfinite(err):
        parts.append(f"max tracking error {err * 1e3:.3f} mm")
    parts.append(f"min pA {info['min_pA_Pa'] / 1e5:.2f} bar, min pB {info['min_pB_Pa'] / 1e5:.2f} bar, "
                 f"final state {info['final_state']}")
    print(": ".join(parts[:1]) + ": " + "; ".join(parts[1:]))
    for f in info["figures"] + [str(pathlib.Path(args.out) / "summary.json")]:
        print(f"  {f}")
    return 0
