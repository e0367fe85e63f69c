"""The emulated rig (svsdp.canopen.demo.build_rig + cosim.PlantCoupling) on an
SLCAN pty pair (ptybus.PtyPair, python-can's slcan interface) in a process
of its own, for a master on the other pty (svsdp-runtime --io
canopen:slcan:PTY).

Why a process: the relay, python-can's reader, python-canopen's callbacks
and the plant share one GIL; in a test process they would also share it
with the DDS client and pytest, and a thread waiting for the GIL answers a
SYNC late (measured: stalls of 25-50 ms, the runtime holding its inputs
for several cycles). Here the rig's threads are alone, at SCHED_FIFO
``sched_priority`` when given (ignored when refused; the tests put it above
the runtime's cycle, which it only answers), so that an answer is late
mostly when the machine itself stalls.

    with RigProcess(x0_m=0.30, period_s=0.005) as rig:
        ... svsdp-runtime --io canopen:slcan:{rig.runtime_pty} ...
        rig.call("drive", "inject_fault", 0x2310)
        rig.get("drive", "state")
        log = rig.log()           # the relay's (time.monotonic(), "rt" | "peer", bytes)
"""
from __future__ import annotations

import multiprocessing
import os
import sys

NODE_IDS = {"drive": 1, "position": 2, "io": 3}   # tests/data/canopen-emulators.yaml


def _target(rig: dict, dotted: str):
    """rig["drive"] and "node.nmt.stop_heartbeat" -> the bound attribute."""
    name, _, path = dotted.partition(":")
    obj = rig[name]
    for part in path.split(".") if path else ():
        obj = getattr(obj, part)
    return obj


def _serve(conn, options: dict) -> None:
    import canopen

    from .demo import build_rig
    from .ptybus import PtyPair

    prio = options.pop("sched_priority")
    if prio > 0:
        try:   # the threads created from here on inherit it
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(prio))
        except OSError:
            pass
    sys.setswitchinterval(0.0005)   # a thread waiting for the GIL gets it within 0.5 ms, not 5 ms
    start_nodes = options.pop("start_nodes")
    pair = PtyPair()
    net = canopen.Network()
    net.connect(interface="slcan", channel=pair.peer_pty, bitrate=1000000)
    drive, pos, io, coupling = build_rig(net, NODE_IDS["drive"], NODE_IDS["position"], NODE_IDS["io"],
                                         with_plant=True, **options)
    rig = {"drive": drive, "position": pos, "io": io, "coupling": coupling, "pair": pair}
    for name in start_nodes:
        rig[name].start()
    coupling.start()
    conn.send(pair.runtime_pty)
    try:
        while True:
            msg = conn.recv()
            if msg[0] == "close":
                break
            try:
                if msg[0] == "call":
                    result = _target(rig, msg[1])(*msg[2])
                elif msg[0] == "get":
                    result = _target(rig, msg[1])
                elif msg[0] == "log":
                    result = (list(pair.log), list(coupling.answer_s), coupling.syncs)
                else:
                    raise ValueError(f"RigProcess: unknown request {msg[0]!r}")
                conn.send(("ok", result))
            except Exception as exc:     # to the caller, the rig goes on
                conn.send(("error", repr(exc)))
    finally:
        coupling.stop()
        for node in (drive, pos, io):
            if node._running:
                node.stop()
        net.disconnect()
        pair.close()
        try:
            conn.send(("closed", None))
        except OSError:
            pass


class RigProcess:
    """The emulated rig in a child process; ``runtime_pty`` is the master's end.

    x0_m, pA0_Pa, pB0_Pa: the plant's initial state (pressures default to
    tank pressure); period_s: plant time per SYNC; start_nodes: the nodes
    that boot (a missing one never does); sched_priority: SCHED_FIFO of the
    rig's threads, 0 for none."""

    def __init__(self, x0_m: float, *, pA0_Pa: float | None = None, pB0_Pa: float | None = None,
                 period_s: float = 0.005, start_nodes=("drive", "position", "io"), sched_priority: int = 0,
                 start_timeout_s: float = 30.0):
        ctx = multiprocessing.get_context("spawn")    # no fork of a process with threads (DDS)
        self._conn, child = ctx.Pipe()
        options = {"x0_m": x0_m, "pA0_Pa": pA0_Pa, "pB0_Pa": pB0_Pa, "period_s": period_s,
                   "start_nodes": tuple(start_nodes), "sched_priority": int(sched_priority)}
        self._proc = ctx.Process(target=_serve, args=(child, options), daemon=True, name="canopen-rig")
        self._proc.start()
        child.close()
        try:
            if not self._conn.poll(start_timeout_s):
                raise EOFError
            self.runtime_pty = self._conn.recv()
        except EOFError:
            self._proc.kill()
            self._proc.join()
            raise RuntimeError(f"RigProcess: the rig did not start within {start_timeout_s} s (exit code "
                               f"{self._proc.exitcode}; its traceback is on stderr)") from None

    def _request(self, *msg):
        self._conn.send(msg)
        status, result = self._conn.recv()
        if status != "ok":
            raise RuntimeError(f"RigProcess {msg[:2]}: {result}")
        return result

    def call(self, target: str, *args):
        """Call ``target`` ("drive:inject_fault", "position:node.nmt.stop_heartbeat", or
        "drive" and the method as the first arg) in the rig; its return value."""
        if ":" not in target:
            target, args = f"{target}:{args[0]}", args[1:]
        return self._request("call", target, args)

    def get(self, node: str, attr: str):
        """An attribute of a rig object ("drive", "state")."""
        return self._request("get", f"{node}:{attr}")

    def log(self):
        """(relay log, per-SYNC answer times in s, SYNCs handled) so far."""
        return self._request("log")

    def close(self) -> None:
        if self._proc.is_alive():
            try:
                self._conn.send(("close",))
                self._conn.poll(10.0) and self._conn.recv()
            except (OSError, EOFError):
                pass
        self._proc.join(timeout=10.0)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join()
        self._conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
