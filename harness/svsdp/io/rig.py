"""The deterministic SLCAN rig (build/tests/slcan_rig, runtime/tests/slcan_rig.c)
from Python: the drive, valves and sensors of configs/svsdp.dbc with the
plant on a pty, stepped one control period per DriveCommand frame of the
runtime (lock-step), with fault injection.

The rig answers every command with a JSON line; injections take effect with
the runtime's next DriveCommand ("effect" event, CLOCK_MONOTONIC ns, the
runtime's clock too) and the first DriveCommand with Enable = 0 after it is
the "safe" event. The python-can bench (svsdp.io.can_bench) stays for
protocol-level tests, where its timing does not matter."""
from __future__ import annotations

import json
import os
import pathlib
import queue
import subprocess
import threading
import time

from .. import paths

RIG = paths.REPO_ROOT / "build" / "tests" / "slcan_rig"


class Rig:
    """`slcan_rig --config CONFIG` as a process; .pty is the path for the
    runtime's --io slcan:PTY. cpu: the runtime's realtime.cpu (the rig then
    answers when the cycle sleeps and shares whatever delays that CPU).
    close() (or `with`) ends it."""

    def __init__(self, config: str | os.PathLike, *, silent: bool = False, initial=None, priority: int = 70,
                 cpu: int | None = None, binary: str | os.PathLike | None = None):
        binary = pathlib.Path(binary or os.environ.get("SVSDP_RIG") or RIG)
        if not binary.exists():
            raise FileNotFoundError(f"{binary} is not built (make {binary.relative_to(paths.REPO_ROOT)})")
        cmd = [str(binary), "--config", str(config), "--priority", str(priority)]
        if silent:
            cmd.append("--silent")
        if cpu is not None:
            cmd += ["--cpu", str(int(cpu))]
        if initial is not None:
            x0, pa, pb = initial
            cmd += ["--x0", repr(float(x0)), "--pa", repr(float(pa)), "--pb", repr(float(pb))]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, bufsize=1)
        self.events: "queue.Queue[dict]" = queue.Queue()
        self.log: list[dict] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        ready = self.wait_event("ready", 10.0)
        self.pty = ready["pty"]

    def _read(self) -> None:
        for line in self.proc.stdout:
            try:
                event = json.loads(line)
            except json.JSONDecodeError:
                continue
            self.log.append(event)
            self.events.put(event)

    def wait_event(self, name: str, timeout_s: float = 5.0) -> dict:
        """The next event called `name` (others before it are skipped)."""
        deadline = time.monotonic() + timeout_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                err = self.proc.stderr.read() if self.proc.poll() is not None else ""
                raise TimeoutError(f"slcan_rig: no '{name}' event within {timeout_s} s {err}")
            try:
                event = self.events.get(timeout=left)
            except queue.Empty:
                continue
            if event.get("event") == name:
                return event

    def send(self, line: str) -> None:
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def inject(self, line: str, timeout_s: float = 5.0) -> dict:
        """An injection ("silent", "drop position", "freeze position",
        "pressure_a 350e5", "drive_fault 1", "power_stage 0", "garbage N");
        returns the "effect" event (t_ns: when the runtime's next
        DriveCommand arrived and the changed frames went out)."""
        self._drain()
        self.send(line)
        self.wait_event("inject", timeout_s)
        return self.wait_event("effect", timeout_s)

    def wait_safe(self, timeout_s: float = 5.0) -> dict:
        """The "safe" event after the last injection: the first DriveCommand
        with Enable = 0 (t_ns, frames after the effect, its speed and
        valve commands)."""
        return self.wait_event("safe", timeout_s)

    def report(self, timeout_s: float = 5.0) -> dict:
        self._drain()
        self.send("report")
        return self.wait_event("report", timeout_s)

    def clear(self) -> None:
        self._drain()
        self.send("clear")
        self.wait_event("clear")

    def _drain(self) -> None:
        while True:
            try:
                self.events.get_nowait()
            except queue.Empty:
                return

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self.send("quit")
                self.proc.wait(timeout=5)
            except (BrokenPipeError, OSError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait()
        self._reader.join(timeout=5)         # it ends at the process's EOF
        for stream in (self.proc.stdin, self.proc.stdout, self.proc.stderr):
            try:
                stream.close()
            except OSError:
                pass

    def __enter__(self) -> "Rig":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
