"""CAN bench for end-to-end tests of the runtime's slcan driver.

The runtime (``svsdp-runtime --io slcan:PATH``) opens one end of a serial
link; the bench opens the other end with python-can's ``slcan`` interface and
plays the drive, the valve amplifiers and the sensors of configs/svsdp.dbc:
it reads DriveCommand, ValveCommand, HoldValveCommand (the PVLH load-hold
valves, every 10 ms) and RuntimeStatus and sends DriveFeedback,
ChamberPressures and Position, encoded and decoded with cantools from the
same DBC. ``command()`` gives the last commands as plant inputs and
``advance(plant, ...)`` steps a svsdp.sim.plant.Plant with them.

The link: a pseudo-terminal has only one path (its slave, /dev/pts/N); the
master is a bare file descriptor (reopening /proc/self/fd/N of a master
opens a *new* pty). Two programs that each want a path therefore get two
ptys joined by a relay process that copies master <-> master (what
``socat pty,raw,echo=0 pty,raw,echo=0`` does). Both slaves are raw
(tty.setraw: no echo, no CR/NL translation) and stay open in this process,
so that either side may close and reopen its end without the relay seeing
EIO.

python-can 4.6.1 ``slcanBus`` on such a link (it is written for an adapter):

* the constructor sleeps ``sleep_after_open`` seconds (default 2) before
  talking: pass ``sleep_after_open=0``;
* with ``bitrate=1_000_000`` it writes ``C\\r S8\\r \\r O\\r O\\r`` (close,
  bitrate, an empty data-bitrate command, open twice: ``set_bitrate`` opens
  and the constructor opens again); without a bitrate only ``O\\r``; at
  ``shutdown()`` ``C\\r``. It never waits for the replies (``\\r`` / BEL), so
  a peer that does not answer (the runtime is a host too) is fine;
* ``recv()`` reads byte by byte up to ``\\r`` or BEL and parses only
  t/T/r/R/d/D/b/B lines; other lines (an OK ``\\r``, ``z``) give no message,
  and with ``timeout=0`` recv() returns None on such a line even when more
  follow (``drain`` below keeps reading while bytes are waiting). A
  malformed frame line raises ValueError inside python-can, so the bench
  never parses garbage it did not make; ``send_raw`` bypasses python-can for
  fault injection;
* ``send()`` writes one line with a blocking write (``write_timeout`` =
  the send timeout, None: blocking).
"""
from __future__ import annotations

import os
import pathlib
import subprocess
import sys
import time
import tty
from collections.abc import Mapping
from typing import Any

import can
import cantools

ROOT = pathlib.Path(__file__).resolve().parents[3]
DEFAULT_DBC = ROOT / "configs" / "svsdp.dbc"

COMMAND_FRAMES = ("DriveCommand", "ValveCommand", "RuntimeStatus", "HoldValveCommand")
FEEDBACK_FRAMES = ("DriveFeedback", "ChamberPressures", "Position")

# The load-hold valve commands before the first HoldValveCommand frame:
# open, what svsdp.sim.plant.Plant.advance assumes (and what a drive without
# PVLH valves sends).
HOLD_VALVE_DEFAULT = 1.0


# The relay runs in its own process: in this one it would compete for the
# GIL with python-can's byte-by-byte reads (measured: 88 us per frame alone,
# ~470 us with an in-process relay thread and the runtime at 1 kHz).
_RELAY = r"""
import errno, os, select, sys
a, b = int(sys.argv[1]), int(sys.argv[2])
for fd in (a, b):
    os.set_blocking(fd, False)
other = {a: b, b: a}
pending = {a: bytearray(), b: bytearray()}
while True:
    rfds = [fd for fd in (a, b) if len(pending[other[fd]]) < 65536] + [0]
    wfds = [fd for fd in (a, b) if pending[fd]]
    r, w, _ = select.select(rfds, wfds, [])
    if 0 in r:
        break                      # the parent closed our stdin
    for fd in r:
        try:
            pending[other[fd]] += os.read(fd, 65536)
        except OSError as e:
            if e.errno not in (errno.EAGAIN, errno.EINTR, errno.EIO):
                raise
    for fd in w:
        try:
            del pending[fd][:os.write(fd, pending[fd])]
        except OSError as e:
            if e.errno not in (errno.EAGAIN, errno.EINTR):
                raise
"""


class PtyPair:
    """Two raw pseudo-terminals joined by a relay process.

    ``runtime_path`` is for the runtime (``--io slcan:PATH``), ``harness_path``
    for the bench (python-can ``channel``). Unpacks as
    ``(runtime_path, harness_path)``; close() (or ``with``) stops the relay.
    """

    def __init__(self) -> None:
        m_rt, self._s_rt = os.openpty()
        m_h, self._s_h = os.openpty()
        for fd in (self._s_rt, self._s_h):
            tty.setraw(fd)
        self.runtime_path = os.ttyname(self._s_rt)
        self.harness_path = os.ttyname(self._s_h)
        try:
            self._relay = subprocess.Popen([sys.executable, "-c", _RELAY, str(m_rt), str(m_h)],
                                           stdin=subprocess.PIPE, pass_fds=(m_rt, m_h))
        finally:
            os.close(m_rt)
            os.close(m_h)
        self._closed = False

    def __iter__(self):
        return iter((self.runtime_path, self.harness_path))

    def __enter__(self) -> "PtyPair":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._relay.stdin.close()
        try:
            self._relay.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            self._relay.kill()
            self._relay.wait()
        for fd in (self._s_rt, self._s_h):
            try:
                os.close(fd)
            except OSError:
                pass

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass


def open_pty_pair() -> PtyPair:
    """A raw pty link; ``runtime_side_path, harness_side_path = link``.
    Keep the returned object: close() (or dropping it) ends the relay."""
    return PtyPair()


def _clip(signal, value: float) -> float:
    lo = signal.minimum if signal.minimum is not None else value
    hi = signal.maximum if signal.maximum is not None else value
    return min(max(value, lo), hi)


class CanBench:
    """The drive and the sensors on the far end of the runtime's SLCAN link.

    ``received`` holds the last decoded signals of every DBC frame the
    runtime sent (by frame name), ``counts`` how many of each arrived,
    ``unknown`` the frames not in the DBC, ``last_cycle_of`` the bench's step
    count at each frame's arrival.
    """

    def __init__(self, channel: str, dbc_path: str | os.PathLike = DEFAULT_DBC,
                 bitrate: int | None = 1_000_000, serial_timeout_s: float = 0.001) -> None:
        self.db = cantools.database.load_file(str(dbc_path))
        self.bus = can.Bus(interface="slcan", channel=channel, bitrate=bitrate,
                           sleep_after_open=0, timeout=serial_timeout_s)
        self.received: dict[str, dict[str, float]] = {}
        self.counts: dict[str, int] = {m.name: 0 for m in self.db.messages}
        self.history: dict[str, list[dict[str, float]]] = {name: [] for name in COMMAND_FRAMES}
        self.keep_history = False
        self.unknown: list[can.Message] = []
        self.decode_errors: list[tuple[can.Message, str]] = []
        self.steps = 0

    # -- receiving -------------------------------------------------------
    def drain(self, timeout_s: float = 0.0, max_msgs: int = 10000) -> list[can.Message]:
        """The frames that have arrived (waiting up to timeout_s for the
        first one, at most max_msgs); decoded ones are stored in ``received``.
        Returns once nothing more is waiting: python-can's recv() would
        otherwise follow a 1 kHz stream for ever (each recv waits up to the
        serial timeout for the next byte)."""
        msgs: list[can.Message] = []
        port = self.bus.serialPortOrig
        deadline = time.monotonic() + timeout_s
        while len(msgs) < max_msgs:
            if msgs and port.in_waiting == 0:
                break                         # caught up
            msg = self.bus.recv(timeout=0.0 if msgs else max(0.0, deadline - time.monotonic()))
            if msg is not None:
                msgs.append(msg)
                self._store(msg)
            elif port.in_waiting == 0 and (msgs or time.monotonic() >= deadline):
                break                         # (a non-frame line ends recv() early: go on)
        return msgs

    def wait_for(self, name: str, count: int = 1, timeout_s: float = 2.0) -> dict[str, float]:
        """Drain until `count` more `name` frames arrived; their last signals."""
        target = self.counts[name] + count
        deadline = time.monotonic() + timeout_s
        while self.counts[name] < target:
            if time.monotonic() > deadline:
                raise TimeoutError(f"{name}: {self.counts[name] - target + count} of {count} frames "
                                   f"within {timeout_s} s")
            self.drain(timeout_s=0.01)
        return self.received[name]

    def _store(self, msg: can.Message) -> None:
        try:
            frame = self.db.get_message_by_frame_id(msg.arbitration_id)
        except KeyError:
            self.unknown.append(msg)
            return
        if msg.is_extended_id != frame.is_extended_frame:
            self.unknown.append(msg)
            return
        try:
            signals = frame.decode(bytes(msg.data), decode_choices=False)
        except Exception as e:  # wrong length, bad data
            self.decode_errors.append((msg, str(e)))
            return
        self.received[frame.name] = signals
        self.counts[frame.name] += 1
        if self.keep_history and frame.name in self.history:
            self.history[frame.name].append(signals)

    def command(self) -> dict[str, float] | None:
        """The last command as plant inputs ({enable, wm_ref_radps,
        valve_a_cmd, valve_b_cmd, hold_valve_a_cmd, hold_valve_b_cmd}), or
        None before the first DriveCommand and ValveCommand. The load-hold
        valve commands come from the last HoldValveCommand (sent every 10 ms
        only), HOLD_VALVE_DEFAULT (1.0, open) until one has arrived."""
        dc, vc = self.received.get("DriveCommand"), self.received.get("ValveCommand")
        if dc is None or vc is None:
            return None
        hv = self.received.get("HoldValveCommand")
        hold_a = float(hv["HoldValveA"]) if hv is not None else HOLD_VALVE_DEFAULT
        hold_b = float(hv["HoldValveB"]) if hv is not None else HOLD_VALVE_DEFAULT
        return {"enable": int(dc["Enable"]), "wm_ref_radps": float(dc["SpeedRef"]),
                "valve_a_cmd": float(vc["ValveA"]), "valve_b_cmd": float(vc["ValveB"]),
                "hold_valve_a_cmd": hold_a, "hold_valve_b_cmd": hold_b}

    @staticmethod
    def advance(plant: Any, cmd: Mapping[str, float] | None, load_force_N: float, n_steps: int) -> None:
        """Step a svsdp.sim.plant.Plant by n_steps with a command() (one control
        period): the speed reference only while Enable is set (0 otherwise),
        the valve commands, and the load-hold valve commands as the
        hold_valve_a_cmd / hold_valve_b_cmd keywords of Plant.advance
        (HOLD_VALVE_DEFAULT when cmd lacks them). cmd None (no command
        yet): motor stopped, valves closed, load-hold valves open."""
        cmd = cmd or {}
        wm = float(cmd.get("wm_ref_radps", 0.0)) if cmd.get("enable") else 0.0
        plant.advance(wm, float(cmd.get("valve_a_cmd", 0.0)), float(cmd.get("valve_b_cmd", 0.0)),
                      load_force_N, n_steps,
                      hold_valve_a_cmd=float(cmd.get("hold_valve_a_cmd", HOLD_VALVE_DEFAULT)),
                      hold_valve_b_cmd=float(cmd.get("hold_valve_b_cmd", HOLD_VALVE_DEFAULT)))

    # -- sending -----------------------------------------------------------
    def encode(self, name: str, strict: bool = True, **signals: float) -> bytes:
        """cantools encode; strict=False lets out-of-range values through
        (fault injection; values beyond the raw type still fail)."""
        return self.db.get_message_by_name(name).encode(signals, strict=strict, scaling=True)

    def send(self, name: str, strict: bool = True, **signals: float) -> None:
        frame = self.db.get_message_by_name(name)
        data = self.encode(name, strict=strict, **signals)
        self.bus.send(can.Message(arbitration_id=frame.frame_id, is_extended_id=frame.is_extended_frame,
                                  data=data))

    def send_frame(self, arbitration_id: int, data: bytes, extended: bool = False,
                   remote: bool = False, dlc: int | None = None) -> None:
        """Any frame, e.g. a known ID with the wrong length or an unknown ID."""
        self.bus.send(can.Message(arbitration_id=arbitration_id, is_extended_id=extended,
                                  is_remote_frame=remote, data=None if remote else data,
                                  dlc=dlc if dlc is not None else len(data)))

    def send_raw(self, data: bytes) -> None:
        """Raw bytes on the serial line (malformed lines, BEL, overflow)."""
        self.bus.serialPortOrig.write(data)
        self.bus.serialPortOrig.flush()

    def send_feedback(self, x_m: float, pA_Pa: float, pB_Pa: float, wm_radps: float,
                      torque_Nm: float = 0.0, status: int = 0, clip: bool = True) -> None:
        """DriveFeedback, ChamberPressures, Position from one state. Values
        are clipped to the DBC ranges (a sensor saturates) unless clip=False."""
        def value(frame: str, sig: str, v: float) -> float:
            return _clip(self.db.get_message_by_name(frame).get_signal_by_name(sig), v) if clip else v
        self.send("DriveFeedback", strict=clip, Speed=value("DriveFeedback", "Speed", wm_radps),
                  Torque=value("DriveFeedback", "Torque", torque_Nm), Status=int(status))
        self.send("ChamberPressures", strict=clip, PressureA=value("ChamberPressures", "PressureA", pA_Pa),
                  PressureB=value("ChamberPressures", "PressureB", pB_Pa))
        self.send("Position", strict=clip, Position=value("Position", "Position", x_m))

    @staticmethod
    def state_of(plant: Any) -> dict[str, float]:
        """x_m, pA_Pa, pB_Pa, wm_radps, torque_Nm, status from a
        svsdp.sim.plant.Plant (its outputs) or a mapping with those keys
        (torque_Nm or motor_torque_Nm, drive_status optional)."""
        out = plant.outputs if hasattr(plant, "outputs") else plant
        if not isinstance(out, Mapping):
            raise TypeError("step(plant): a svsdp.sim.plant.Plant or a mapping of x_m, pA_Pa, pB_Pa, wm_radps")
        torque = out.get("torque_Nm", out.get("motor_torque_Nm", 0.0))
        status = int(out.get("drive_status", 0))
        if "drive_limited" in out and out["drive_limited"]:
            status |= 0x04
        return {"x_m": float(out["x_m"]), "pA_Pa": float(out["pA_Pa"]), "pB_Pa": float(out["pB_Pa"]),
                "wm_radps": float(out["wm_radps"]), "torque_Nm": float(torque), "status": status}

    def step(self, plant: Any, timeout_s: float = 0.0) -> dict[str, float] | None:
        """One bench cycle: read the runtime's frames (waiting up to
        timeout_s for the first), send DriveFeedback, ChamberPressures and
        Position from the plant's state, return the last command
        (command(): {enable, wm_ref_radps, valve_a_cmd, valve_b_cmd,
        hold_valve_a_cmd, hold_valve_b_cmd}, None before the first). The
        caller advances the plant with it (``advance``). Status bit 0
        (power stage enabled) follows the last DriveCommand.Enable."""
        self.drain(timeout_s)
        s = self.state_of(plant)
        cmd = self.command()
        status = s["status"] | (0x01 if cmd and cmd["enable"] else 0)
        self.send_feedback(s["x_m"], s["pA_Pa"], s["pB_Pa"], s["wm_radps"], s["torque_Nm"], status)
        self.steps += 1
        return cmd

    def close(self) -> None:
        try:
            self.bus.shutdown()
        except Exception:
            pass

    def __enter__(self) -> "CanBench":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
