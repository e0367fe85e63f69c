"""`svsdp record`: the runtime's DDS topics, and raw CAN frames, into MCAP.

    svsdp record --out run.mcap [--duration S] [--until-stopped] [--can slcan:DEVICE]

Channels (JSON messages, JSON-schema schemas derived from the IdlStruct
fields of svsdp/io/dds_types.py: integer, number, string, boolean):

    /svsdp/telemetry   svsdp/telemetry  best effort (as the runtime writes it)
    /svsdp/status      svsdp/status     reliable, transient-local
    /svsdp/command     svsdp/command    reliable (a passive reader: sees what others send)
    /svsdp/setpoint    svsdp/setpoint   reliable (passive)
    /svsdp/can         raw frames (--can): id, extended, remote, dlc, data
                       (hex), name and decoded signals when the ID is in the DBC

log_time is the time the sample was taken from the reader (CAN: python-can's
receive timestamp), publish_time the writer's source timestamp. Non-finite
numbers (a NaN target of a non-MOVE_TO command) are written as null: JSON has
no NaN and Foxglove's JSON parser rejects it. Command.kind is an integer
(any value: the runtime rejects unknown ones) whose CommandKind names are
listed as anyOf constants, and `kind_name` holds the name ("?" when it is
none of them).

The readers are made before the runtime is seen, but the runtime does not
wait for readers: telemetry published before discovery has matched (the
first few cycles when the recorder starts first) is not received. Telemetry
is written by the runtime's DDS thread in bursts (it drains its queue at
least every 10 ms), so receive times come in bursts too: gaps are judged on
the cycle numbers (see analysis/report.py).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import pathlib
import queue
import signal
import sys
import threading
import time
import typing
from typing import Any, Callable, Optional

from .. import paths

TELEMETRY_CHANNEL = "/svsdp/telemetry"
STATUS_CHANNEL = "/svsdp/status"
COMMAND_CHANNEL = "/svsdp/command"
SETPOINT_CHANNEL = "/svsdp/setpoint"
CAN_CHANNEL = "/svsdp/can"
DDS_CHANNELS = (TELEMETRY_CHANNEL, STATUS_CHANNEL, COMMAND_CHANNEL, SETPOINT_CHANNEL)

_TAKE_BATCH = 512


# ---- schemas and messages -------------------------------------------------

def _enum_schema(enum) -> dict:
    return {"anyOf": [{"title": m.name, "const": int(m.value)} for m in enum] + [{"type": "integer"}],
            "description": f"enum {enum.__name__}"}


def _field_kind(hint, enum=None) -> tuple[str, dict]:
    """JSON-schema type of an IdlStruct field hint, and extra schema keys;
    enum: the enum an integer field's values belong to."""
    from cyclonedds.idl import IdlEnum

    if isinstance(hint, type) and issubclass(hint, IdlEnum):
        return "integer", _enum_schema(hint)
    if enum is not None:
        return "integer", _enum_schema(enum)
    base, extra = hint, {}
    if typing.get_origin(hint) is typing.Annotated:
        base, *meta = typing.get_args(hint)
        tag = meta[0] if meta else None
        if isinstance(tag, str):
            extra["description"] = tag                      # the IDL type: uint64, float64, ...
        else:
            bound = getattr(tag, "max_length", None)
            if bound is not None:
                extra["maxLength"] = int(bound)
                extra["description"] = f"string<{int(bound)}>"
    if base is bool:
        return "boolean", extra
    if base is int:
        return "integer", extra
    if base is float:
        return "number", extra
    if base is str:
        return "string", extra
    raise TypeError(f"no JSON-schema type for the IDL field type {hint!r}")


def _enum_of(cls, name: str, hint):
    """The enum of field `name` (an IdlEnum field, or an integer one listed
    in dds_types.ENUM_VALUED), or None."""
    from cyclonedds.idl import IdlEnum

    from .dds_types import ENUM_VALUED

    if isinstance(hint, type) and issubclass(hint, IdlEnum):
        return hint
    return ENUM_VALUED.get((cls.__name__, name))


def idl_fields(cls) -> list[tuple[str, str, dict]]:
    """(name, JSON type, extra schema keys) of an IdlStruct's fields, in IDL order."""
    hints = typing.get_type_hints(cls, include_extras=True)
    out = []
    for f in dataclasses.fields(cls):
        kind, extra = _field_kind(hints[f.name], _enum_of(cls, f.name, hints[f.name]))
        out.append((f.name, kind, extra))
    return out


def _enum_fields(cls) -> dict:
    """{field name: enum} of the enum-valued fields."""
    hints = typing.get_type_hints(cls, include_extras=True)
    found = {f.name: _enum_of(cls, f.name, hints[f.name]) for f in dataclasses.fields(cls)}
    return {name: enum for name, enum in found.items() if enum is not None}


def json_schema(cls, title: str) -> dict:
    """The JSON schema of an IdlStruct: one property per field (plus
    `<field>_name` for an enum field)."""
    props: dict[str, dict] = {}
    for name, kind, extra in idl_fields(cls):
        props[name] = {"type": kind, **extra}
        if "anyOf" in extra:
            props[name + "_name"] = {"type": "string", "description": f"name of {name}"}
    return {"title": title, "type": "object", "properties": props}


def _json_value(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


class _Encoder:
    """Sample of one IdlStruct -> JSON bytes (field order of the IDL)."""

    def __init__(self, cls):
        self.names = [f.name for f in dataclasses.fields(cls)]
        self.enums = _enum_fields(cls)

    def message(self, sample) -> dict:
        msg: dict[str, Any] = {}
        for name in self.names:
            v = getattr(sample, name)
            if name in self.enums:
                value = int(v.value) if hasattr(v, "value") else int(v)
                known = {int(m.value): m.name for m in self.enums[name]}
                msg[name] = value
                msg[name + "_name"] = known.get(value, "?")
            else:
                msg[name] = _json_value(v)
        return msg

    def encode(self, sample) -> bytes:
        return json.dumps(self.message(sample), allow_nan=False, separators=(",", ":")).encode()


def can_schema(db) -> dict:
    """Schema of /svsdp/can; `signals` lists every signal name of the DBC
    (a frame's message holds those of its frame)."""
    names = sorted({s.name for m in db.messages for s in m.signals}) if db is not None else []
    return {"title": "svsdp.CanFrame", "type": "object", "properties": {
        "id": {"type": "integer", "description": "arbitration id"},
        "extended": {"type": "boolean"},
        "remote": {"type": "boolean"},
        "error": {"type": "boolean", "description": "error frame"},
        "dlc": {"type": "integer"},
        "data": {"type": "string", "description": "payload, hex"},
        "name": {"type": "string", "description": "DBC frame name; empty when the ID is not in the DBC"},
        "decode_error": {"type": "string", "description": "why a DBC frame did not decode; empty when it did"},
        "signals": {"type": "object", "description": "decoded signals (physical values) of a DBC frame",
                    "properties": {n: {"type": "number"} for n in names}},
    }}


def can_message(db, msg) -> dict:
    data = bytes(msg.data or b"")
    out = {"id": int(msg.arbitration_id), "extended": bool(msg.is_extended_id), "remote": bool(msg.is_remote_frame),
           "error": bool(msg.is_error_frame), "dlc": int(msg.dlc), "data": data.hex(), "name": "",
           "decode_error": "", "signals": {}}
    if db is None or msg.is_error_frame or msg.is_remote_frame:
        return out
    try:
        frame = db.get_message_by_frame_id(msg.arbitration_id)
    except KeyError:
        return out
    if frame.is_extended_frame != bool(msg.is_extended_id):
        return out
    out["name"] = frame.name
    try:
        decoded = frame.decode(data, decode_choices=False)
        out["signals"] = {k: _json_value(float(v)) for k, v in decoded.items()}
    except Exception as exc:   # wrong length, bad data: cantools raises several kinds
        out["decode_error"] = str(exc)
    return out


# ---- configuration defaults -------------------------------------------------

def runtime_config_path(path: Optional[str | os.PathLike] = None) -> pathlib.Path:
    """The runtime's configuration: `path`, $SVSDP_CONFIG, or configs/runtime.yaml."""
    if path:
        return pathlib.Path(path)
    env = os.environ.get("SVSDP_CONFIG")
    return pathlib.Path(env) if env else paths.config_dir() / "runtime.yaml"


def runtime_defaults(path: Optional[str | os.PathLike] = None) -> dict:
    """domain_id, dds_config (the clients' configuration file), can_bitrate,
    stop_ramp_s (cycle.stop_time: how long the stop at exit may take),
    period_s, telemetry_decimation of a runtime.yaml (what the runtime uses)."""
    import yaml

    cfg_path = runtime_config_path(path)
    try:
        doc = yaml.safe_load(cfg_path.read_text())
    except FileNotFoundError:
        raise ValueError(f"runtime configuration {cfg_path} not found") from None

    def value(section, key, default=None):
        try:
            node = doc[section][key]
        except (KeyError, TypeError):
            return default
        return node["value"] if isinstance(node, dict) and "value" in node else node

    dds_config = str(paths.dds_client_config(doc.get("dds") or {}, cfg_path))
    return {"source": str(cfg_path), "domain_id": int(value("dds", "domain_id", 0)),
            "dds_config": dds_config, "can_bitrate": int(value("io", "can_bitrate", 1_000_000)),
            "stop_ramp_s": float(value("cycle", "stop_time", 0.5)),
            "period_s": float(value("cycle", "period", 1e-3)),
            "telemetry_decimation": int(value("dds", "telemetry_decimation", 1))}


def parse_can_spec(spec: str) -> tuple[str, str]:
    """'slcan:DEVICE' or 'socketcan:IFACE' -> (python-can interface, channel)."""
    kind, sep, channel = spec.partition(":")
    if not sep or kind not in ("slcan", "socketcan") or not channel:
        raise ValueError(f"--can: value '{spec}': expected slcan:DEVICE or socketcan:IFACE")
    return kind, channel


# ---- the recorder ---------------------------------------------------------

@dataclasses.dataclass
class RecordStats:
    counts: dict
    first_cycle: Optional[int] = None
    last_cycle: Optional[int] = None
    max_cycle_gap: int = 0
    final_status: Optional[dict] = None
    duration_s: float = 0.0


class Recorder:
    """DDS readers of the runtime's four topics (and a CAN bus) writing one MCAP file.

        with Recorder("run.mcap", domain_id=5, dds_config="configs/cyclonedds.xml") as rec:
            rec.run(duration_s=10)     # or until_stopped=True; rec.stop.set() from elsewhere ends it

    `ready` is set once the readers exist (a runtime started after that is
    matched as soon as discovery completes), `first_telemetry` once the
    first telemetry sample arrived (the progress callback is told so too).
    Not thread-safe apart from those and `stop` (an Event another thread or
    a signal handler may set).
    """

    def __init__(self, out: str | os.PathLike, domain_id: int, dds_config: Optional[str | os.PathLike] = None, *,
                 can: Optional[str] = None, can_bitrate: Optional[int] = 1_000_000,
                 dbc: Optional[str | os.PathLike] = None, metadata: Optional[dict] = None):
        self.out = pathlib.Path(out)
        self.domain_id = int(domain_id)
        self.dds_config = dds_config
        self.can_spec = can
        self.can_bitrate = can_bitrate
        self.dbc_path = pathlib.Path(dbc) if dbc else paths.config_dir() / "svsdp.dbc"
        self.metadata = dict(metadata or {})
        self.ready = threading.Event()
        self.first_telemetry = threading.Event()
        self.stop = threading.Event()
        self.stats = RecordStats(counts={c: 0 for c in DDS_CHANNELS})
        self._stream = None
        self._writer = None
        self._dds = None
        self._can_thread = None
        self._can_queue: "queue.Queue" = queue.Queue()
        self._can_error: Optional[BaseException] = None
        self._closed = True

    # -- set-up ------------------------------------------------------------
    def open(self) -> "Recorder":
        from mcap.writer import Writer

        from .dds_types import Command, Setpoint, Status, Telemetry

        self._closed = False
        try:
            self._stream = open(self.out, "wb")
            self._writer = Writer(self._stream, chunk_size=256 * 1024)
            self._writer.start(profile="", library="svsdp record")
            meta = {"domain_id": str(self.domain_id), "dds_config": str(self.dds_config or ""),
                    "can": self.can_spec or "", "started_unix_ns": str(time.time_ns())}
            meta.update({k: str(v) for k, v in self.metadata.items()})
            self._writer.add_metadata("svsdp.record", meta)
            types = {TELEMETRY_CHANNEL: (Telemetry, "svsdp.Telemetry", "svsdp/telemetry"),
                     STATUS_CHANNEL: (Status, "svsdp.Status", "svsdp/status"),
                     COMMAND_CHANNEL: (Command, "svsdp.Command", "svsdp/command"),
                     SETPOINT_CHANNEL: (Setpoint, "svsdp.Setpoint", "svsdp/setpoint")}
            self._channels: dict[str, int] = {}
            self._encoders: dict[str, _Encoder] = {}
            for topic, (cls, title, dds_topic) in types.items():
                schema_id = self._writer.register_schema(name=title, encoding="jsonschema",
                                                         data=json.dumps(json_schema(cls, title)).encode())
                self._channels[topic] = self._writer.register_channel(
                    topic=topic, message_encoding="json", schema_id=schema_id, metadata={"dds_topic": dds_topic})
                self._encoders[topic] = _Encoder(cls)
            if self.can_spec:
                self._open_can()
            self._open_dds()
        except BaseException:
            self.close()
            raise
        self.ready.set()
        return self

    def _open_can(self) -> None:
        import can
        import cantools

        interface, channel = parse_can_spec(self.can_spec)
        self._db = cantools.database.load_file(str(self.dbc_path)) if self.dbc_path.is_file() else None
        schema_id = self._writer.register_schema(name="svsdp.CanFrame", encoding="jsonschema",
                                                 data=json.dumps(can_schema(self._db)).encode())
        self._channels[CAN_CHANNEL] = self._writer.register_channel(
            topic=CAN_CHANNEL, message_encoding="json", schema_id=schema_id,
            metadata={"can": self.can_spec, "dbc": str(self.dbc_path) if self._db is not None else ""})
        self.stats.counts[CAN_CHANNEL] = 0
        if interface == "slcan":
            # sleep_after_open=0: python-can's default waits 2 s for adapters that reset on open
            self._bus = can.Bus(interface="slcan", channel=channel, bitrate=self.can_bitrate, sleep_after_open=0,
                                timeout=0.001)
        else:
            self._bus = can.Bus(interface="socketcan", channel=channel)
        self._can_stop = threading.Event()
        self._can_thread = threading.Thread(target=self._can_loop, name="svsdp-record-can", daemon=True)
        self._can_thread.start()

    def _can_loop(self) -> None:
        try:
            while not self._can_stop.is_set():
                msg = self._bus.recv(timeout=0.05)
                if msg is not None:
                    stamp = int(msg.timestamp * 1e9) if msg.timestamp else time.time_ns()
                    self._can_queue.put((stamp, msg))
        except BaseException as exc:   # the port went away: report it from the main loop
            self._can_error = exc

    def _open_dds(self) -> None:
        from cyclonedds.core import InstanceState, Policy, Qos, ReadCondition, SampleState, ViewState, WaitSet
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic
        from cyclonedds.util import duration

        from ..dds_client import _acquire_domain
        from .dds_types import (TOPIC_COMMAND, TOPIC_SETPOINT, TOPIC_STATUS, TOPIC_TELEMETRY, Command, Setpoint,
                                Status, Telemetry)

        _acquire_domain(self.domain_id, self.dds_config)
        self._dds = {"entities": []}
        dp = DomainParticipant(self.domain_id)
        ents = self._dds["entities"]
        ents.append(dp)
        reliable = Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1))
        spec = {TELEMETRY_CHANNEL: (TOPIC_TELEMETRY, Telemetry, Qos(
                    Policy.Reliability.BestEffort, Policy.Durability.Volatile, Policy.History.KeepLast(16384))),
                STATUS_CHANNEL: (TOPIC_STATUS, Status, Qos(
                    reliable, Policy.Durability.TransientLocal, Policy.History.KeepLast(256))),
                COMMAND_CHANNEL: (TOPIC_COMMAND, Command, Qos(
                    reliable, Policy.Durability.Volatile, Policy.History.KeepLast(4096))),
                SETPOINT_CHANNEL: (TOPIC_SETPOINT, Setpoint, Qos(
                    reliable, Policy.Durability.Volatile, Policy.History.KeepLast(4096)))}
        self._readers = {}
        self._waitset = WaitSet(dp)
        ents.append(self._waitset)
        any_state = SampleState.Any | ViewState.Any | InstanceState.Any
        self._conditions = []
        for channel, (name, cls, qos) in spec.items():
            topic = Topic(dp, name, cls)
            reader = DataReader(dp, topic, qos=qos)
            cond = ReadCondition(reader, any_state)
            self._waitset.attach(cond)
            ents.extend([topic, reader, cond])
            self._readers[channel] = (reader, cls)
            self._conditions.append(cond)
        self._duration = duration

    # -- recording ---------------------------------------------------------
    def _write(self, channel: str, log_time: int, publish_time: int, data: bytes) -> None:
        self._writer.add_message(channel_id=self._channels[channel], log_time=log_time, publish_time=publish_time,
                                 data=data)
        self.stats.counts[channel] += 1

    def poll(self, timeout_s: float = 0.05) -> int:
        """Wait up to timeout_s for samples, write what arrived; the number written."""
        if timeout_s > 0:
            self._waitset.wait(self._duration(seconds=timeout_s))
        written = 0
        for channel, (reader, cls) in self._readers.items():
            enc = self._encoders[channel]
            while True:
                raw = reader.take(N=_TAKE_BATCH)
                now = time.time_ns()
                for s in raw:
                    if not isinstance(s, cls):
                        continue            # invalid samples (a writer went away)
                    info = getattr(s, "sample_info", None)
                    src = int(info.source_timestamp) if info is not None and info.source_timestamp > 0 else now
                    self._write(channel, now, src, enc.encode(s))
                    written += 1
                    if channel == TELEMETRY_CHANNEL:
                        self._note_cycle(int(s.cycle))
                    elif channel == STATUS_CHANNEL and not s.running:
                        self.stats.final_status = enc.message(s)
                if len(raw) < _TAKE_BATCH:
                    break
        while True:
            try:
                stamp, msg = self._can_queue.get_nowait()
            except queue.Empty:
                break
            self._write(CAN_CHANNEL, stamp, stamp,
                        json.dumps(can_message(self._db, msg), allow_nan=False, separators=(",", ":")).encode())
            written += 1
        if self._can_error is not None:
            err, self._can_error = self._can_error, None
            raise RuntimeError(f"CAN {self.can_spec}: {err}") from err
        return written

    def _note_cycle(self, cycle: int) -> None:
        st = self.stats
        if st.first_cycle is None:
            st.first_cycle = cycle
            self.first_telemetry.set()
        elif st.last_cycle is not None and cycle > st.last_cycle:
            st.max_cycle_gap = max(st.max_cycle_gap, cycle - st.last_cycle)
        st.last_cycle = cycle if st.last_cycle is None else max(st.last_cycle, cycle)

    def run(self, duration_s: Optional[float] = None, until_stopped: bool = False, linger_s: float = 0.5,
            progress: Optional[Callable[[str], None]] = None, progress_period_s: float = 1.0) -> RecordStats:
        """Record until duration_s has passed, `stop` is set or (until_stopped)
        a final status (running false) arrived and linger_s more have passed
        (for the last telemetry, which travels separately)."""
        if self._closed:
            self.open()
        start = time.monotonic()
        end = start + duration_s if duration_s is not None and duration_s > 0 else math.inf
        stop_at = math.inf
        next_progress = start + progress_period_s
        announced = False
        while not self.stop.is_set():
            now = time.monotonic()
            if now >= end or now >= stop_at:
                break
            self.poll(min(0.05, max(0.0, min(end, stop_at) - now)))
            if progress is not None and not announced and self.stats.first_cycle is not None:
                announced = True       # the runtime's telemetry writer has matched this reader
                progress(f"svsdp record: telemetry from cycle {self.stats.first_cycle}")
            if until_stopped and self.stats.final_status is not None and stop_at == math.inf:
                stop_at = time.monotonic() + linger_s
            if progress is not None and time.monotonic() >= next_progress:
                next_progress += progress_period_s
                progress(self.progress_line(time.monotonic() - start))
        self.poll(0.0)
        self.stats.duration_s = time.monotonic() - start
        return self.stats

    def progress_line(self, elapsed_s: float) -> str:
        c = self.stats.counts
        parts = [f"{name.rsplit('/', 1)[-1]} {n}" for name, n in c.items()]
        cyc = f", cycle {self.stats.last_cycle}" if self.stats.last_cycle is not None else ""
        return f"record {elapsed_s:6.1f} s: " + ", ".join(parts) + cyc

    # -- end ---------------------------------------------------------------
    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self._can_thread is not None:
            self._can_stop.set()
            self._can_thread.join(timeout=2.0)
            try:
                self._bus.shutdown()
            except Exception:
                pass
            self._can_thread = None
        if self._dds is not None:
            from ..dds_client import _delete, _release_domain
            for cond in getattr(self, "_conditions", []):
                try:
                    self._waitset.detach(cond)
                except Exception:
                    pass
            for ent in reversed(self._dds["entities"]):
                _delete(ent)
            self._dds = None
            _release_domain(self.domain_id)
        if self._writer is not None:
            try:
                self._writer.finish()
            finally:
                self._writer = None
        if self._stream is not None:
            self._stream.close()
            self._stream = None

    def __enter__(self) -> "Recorder":
        if self._closed:
            self.open()
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# ---- command line ---------------------------------------------------------

def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, metavar="FILE.mcap", help="the MCAP file to write")
    p.add_argument("--duration", type=float, metavar="S", help="record this long (default: until stopped)")
    p.add_argument("--until-stopped", action="store_true",
                   help="stop once the runtime's final status (running false) has arrived")
    p.add_argument("--can", metavar="slcan:DEVICE",
                   help="also record the raw CAN frames (python-can): slcan:DEVICE or socketcan:IFACE")
    p.add_argument("--can-bitrate", type=int, metavar="BIT/S",
                   help="SLCAN bitrate (default: the runtime configuration's io.can_bitrate)")
    p.add_argument("--dbc", metavar="FILE", help="CAN database for decoding (default configs/svsdp.dbc)")
    p.add_argument("--config", metavar="RUNTIME.yaml",
                   help="runtime configuration whose DDS settings to use (default $SVSDP_CONFIG or "
                        "configs/runtime.yaml)")
    p.add_argument("--domain", type=int, metavar="N", help="DDS domain (default: the configuration's dds.domain_id)")
    p.add_argument("--dds-config", metavar="FILE",
                   help="Cyclone DDS XML (default: the configuration's dds.config, configs/cyclonedds.xml)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")


def cmd_record(args) -> int:
    defaults = runtime_defaults(args.config)
    domain = defaults["domain_id"] if args.domain is None else args.domain
    dds_config = args.dds_config if args.dds_config is not None else defaults["dds_config"]
    if not 0 <= domain <= 232:
        raise ValueError(f"--domain: value {domain}: expected 0 ... 232")
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        raise ValueError(f"--duration: value {args.duration}: expected seconds > 0")
    if args.can:
        parse_can_spec(args.can)
    if dds_config and not pathlib.Path(dds_config).is_file():
        raise ValueError(f"--dds-config: {dds_config} not found")
    say = (lambda line: None) if args.quiet else (lambda line: print(line, flush=True))
    rec = Recorder(args.out, domain, dds_config, can=args.can,
                   can_bitrate=args.can_bitrate or defaults["can_bitrate"], dbc=args.dbc,
                   metadata={"runtime_config": defaults["source"], "stop_ramp_s": defaults["stop_ramp_s"]})

    def on_signal(_sig, _frame):
        rec.stop.set()

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        try:
            rec.open()
        except Exception as exc:
            pathlib.Path(args.out).unlink(missing_ok=True)      # an empty log would only mislead
            if isinstance(exc, (ValueError, FileNotFoundError)):
                raise ValueError(str(exc)) from exc
            print(f"svsdp record: error: {type(exc).__name__}: {exc}", file=sys.stderr)
            return 2
        stopped = " or the runtime's final status" if args.until_stopped else ""
        say(f"svsdp record: domain {domain}, DDS config {dds_config or '(Cyclone defaults)'}"
            f"{', CAN ' + args.can if args.can else ''} -> {args.out} "
            f"({'%g s' % args.duration if args.duration else 'until Ctrl-C'}{stopped})")
        try:
            stats = rec.run(duration_s=args.duration, until_stopped=args.until_stopped, progress=say)
        except RuntimeError as exc:
            print(f"svsdp record: error: {exc}", file=sys.stderr)
            return 1
    finally:
        rec.close()
        for s, h in old.items():
            signal.signal(s, h)
    gap = f", largest telemetry cycle step {stats.max_cycle_gap}" if stats.last_cycle is not None else ""
    end = ", runtime's final status seen" if stats.final_status is not None else ""
    say(f"svsdp record: {stats.duration_s:.1f} s, " +
        ", ".join(f"{k} {v}" for k, v in stats.counts.items()) + gap + end + f" -> {args.out}")
    return 0
