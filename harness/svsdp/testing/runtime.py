"""Running build/bin/svsdp-runtime in a test: its configuration, the process,
a DDS client, and for SLCAN the drive and sensors on the other end of the
bus. The pytest plugin (svsdp.testing.pytest_plugin, fixture `svsdp_runtime`) is a
thin layer over this; it works without pytest as well:

    with start_runtime(tmp_dir, io="sim") as rt:
        rt.client.send_command("ENABLE")
        rt.client.wait_for(lambda s: s.state_name == "READY", 15.0)
        rt.stop()
        print(rt.summary()["commands_accepted"])
"""
from __future__ import annotations

import itertools
import json
import os
import pathlib
import shutil
import signal
import subprocess
import time
from typing import Any, Callable

import yaml

from .. import config, paths

# the CPU of the runtime's cycle and the SLCAN rig in the end-to-end tests
RIG_CPU = (os.cpu_count() or 1) - 1
# The input timeout over SLCAN in tests (configs/runtime.yaml: 3 periods).
# Even with the lock-step rig on the cycle's CPU, a pty hands every frame
# through a kernel worker thread (normal priority), and a shared VM stalls
# a vCPU for milliseconds now and then: a frame can be late by more than
# 3 ms, which the runtime rightly calls stale. The tests check the
# reactions relative to the configured timeout.
SLCAN_INPUT_TIMEOUT_PERIODS = 20

# runtime.yaml keys that name files, resolved against the folder of that file
FILE_KEYS = (("io", "dbc"), ("sim", "plant"), ("controller", "plant"), ("controller", "config"), ("dds", "config"))


def runtime_binary(path: str | os.PathLike | None = None) -> pathlib.Path:
    """The svsdp-runtime executable: `path` (a file, or a name on PATH), else
    $SVSDP_RUNTIME, else build/bin/svsdp-runtime of this checkout, else the
    one on PATH."""
    if path:
        found = path if pathlib.Path(path).is_file() else shutil.which(str(path))
        if not found:
            raise FileNotFoundError(f"svsdp-runtime not found at {path}")
        return pathlib.Path(found).resolve()
    for candidate in (os.environ.get("SVSDP_RUNTIME"), paths.REPO_ROOT / "build" / "bin" / "svsdp-runtime",
                      shutil.which("svsdp-runtime")):
        if candidate and pathlib.Path(candidate).is_file():
            return pathlib.Path(candidate).resolve()
    raise FileNotFoundError("svsdp-runtime not found: build it (make) or name it (--svsdp-runtime PATH, "
                            "$SVSDP_RUNTIME)")


_domain_counter = itertools.count()


def next_domain_id() -> int:
    """A DDS domain id for the next runtime of this process (1..230): five
    in turn per process, the process picks one of 46 groups by its pid, so
    that neither a runtime started before nor a parallel test run is met."""
    return 1 + (os.getpid() % 46) * 5 + next(_domain_counter) % 5


def _set(doc: dict, key, value) -> None:
    """Set `key` ("section.key" or a (section, key) tuple) of a runtime.yaml
    tree: a quantity's value, or the plain value."""
    parts = list(key) if isinstance(key, tuple) else str(key).split(".")
    node = doc
    for part in parts[:-1]:
        if not isinstance(node, dict) or part not in node:
            raise KeyError(f"runtime config: no key {'.'.join(parts)}")
        node = node[part]
    last = parts[-1]
    if not isinstance(node, dict) or last not in node:
        raise KeyError(f"runtime config: no key {'.'.join(parts)}")
    if isinstance(node[last], dict) and "value" in node[last]:
        node[last]["value"] = value
    else:
        node[last] = value


def _with_overrides(path: pathlib.Path, overrides: dict | None, directory: pathlib.Path, name: str) -> pathlib.Path:
    """`path` itself, or a copy with --set overrides applied when there are any."""
    if not overrides:
        return path
    tree = config.apply_overrides(config.load_yaml(path), overrides, path)
    out = directory / name
    out.write_text(yaml.safe_dump(tree, sort_keys=False))
    return out


def write_runtime_config(directory: str | os.PathLike, *, base: str | os.PathLike | None = None,
                         plant_yaml: str | os.PathLike | None = None,
                         controller_yaml: str | os.PathLike | None = None, overrides: dict | None = None,
                         domain_id: int | None = None, duration_s: float | None = 0.0,
                         autostart: bool | None = False, edits: dict | None = None,
                         name: str = "runtime.yaml") -> pathlib.Path:
    """A runtime.yaml for one test in `directory`: `base` (default
    configs/runtime.yaml) with its file references made absolute; the
    simulated plant and the controller's design plant set to `plant_yaml`,
    the controller config to `controller_yaml` (each with the plant /
    controller --set overrides, as copies in `directory`); DDS on `domain_id`;
    cycle.duration = duration_s (0: until stopped; None: as in base);
    program_autostart = autostart (None: as in base); then `edits`
    {"section.key": value} (or {(section, key): value}) applied."""
    directory = pathlib.Path(directory)
    base = pathlib.Path(base or paths.config_dir() / "runtime.yaml")
    doc = config.load_yaml(base)
    for section, key in FILE_KEYS:
        value = doc.get(section, {}).get(key)
        if value:
            doc[section][key] = str((base.parent / value).resolve())
    doc["program"] = str((base.parent / doc["program"]).resolve())  # the scenario of the built-in program
    overrides = overrides or {}
    unknown = set(overrides) - {"plant", "controller"}
    if unknown:
        raise config.ConfigError("--set", sorted(unknown)[0], "the runtime takes plant and controller overrides")
    plant = pathlib.Path(plant_yaml or doc["sim"]["plant"]).resolve()
    plant = _with_overrides(plant, overrides.get("plant"), directory, "plant.yaml")
    doc["sim"]["plant"] = doc["controller"]["plant"] = str(plant)
    ctrl = pathlib.Path(controller_yaml or doc["controller"]["config"]).resolve()
    doc["controller"]["config"] = str(_with_overrides(ctrl, overrides.get("controller"), directory,
                                                      "controller.yaml"))
    if domain_id is not None:
        _set(doc, "dds.domain_id", int(domain_id))
    if duration_s is not None:
        _set(doc, "cycle.duration", float(duration_s))
    if autostart is not None:
        doc["program_autostart"] = bool(autostart)
    for key, value in (edits or {}).items():
        _set(doc, key, value)
    path = directory / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def quantity_value(node: Any) -> Any:
    return node["value"] if isinstance(node, dict) and "value" in node else node


class RuntimeHandle:
    """A started svsdp-runtime: .process (Popen; stdout/stderr go to files in
    the test's folder), .client (svsdp.dds_client.RuntimeClient on the
    runtime's domain), .config_path, .summary_path, .domain_id, .io; for
    SLCAN also .rig (svsdp.io.rig.Rig: the plant on the far end of the bus,
    report() gives its state, inject() its faults).
    stop() ends it as SIGINT/SIGTERM would; summary() is its --summary JSON;
    close() (also on leaving a `with`) ends everything it started."""

    def __init__(self, process: subprocess.Popen, client, *, config_path: pathlib.Path,
                 summary_path: pathlib.Path, stdout_path: pathlib.Path, stderr_path: pathlib.Path,
                 domain_id: int, io: str, rig=None, files=()):
        self.process, self.client = process, client
        self.config_path, self.summary_path = config_path, summary_path
        self.stdout_path, self.stderr_path = stdout_path, stderr_path
        self.domain_id, self.io = domain_id, io
        self.rig = rig
        self._files = list(files)
        self.returncode: int | None = None
        self._closed = False

    @property
    def stdout(self) -> str:
        return self.stdout_path.read_text(errors="replace")

    @property
    def stderr(self) -> str:
        return self.stderr_path.read_text(errors="replace")

    def running(self) -> bool:
        return self.process.poll() is None

    def stop(self, sig: int = signal.SIGTERM, timeout_s: float = 30.0) -> int:
        """Signal the runtime (a controlled stop: it ramps down, writes its
        summary and exits); its exit code. A runtime that has ended already
        is not signalled."""
        if self.process.poll() is None:
            self.process.send_signal(sig)
            try:
                self.process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
                raise AssertionError(f"svsdp-runtime did not stop within {timeout_s} s of signal {sig}; killed. "
                                     f"stderr: {self.stderr[-2000:]}") from None
        self.returncode = self.process.returncode
        return self.returncode

    def wait(self, timeout_s: float) -> int:
        """Wait for a runtime with a duration to end by itself; its exit code."""
        try:
            self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            raise AssertionError(f"svsdp-runtime still running after {timeout_s} s") from None
        self.returncode = self.process.returncode
        return self.returncode

    def summary(self) -> dict:
        """The runtime's --summary JSON; stops the runtime first if it runs."""
        if self.process.poll() is None:
            self.stop()
        if not self.summary_path.is_file():
            raise AssertionError(f"svsdp-runtime wrote no summary (exit {self.process.returncode}); "
                                 f"stderr: {self.stderr[-2000:]}")
        return json.loads(self.summary_path.read_text())

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self.client.close()
        finally:
            if self.process.poll() is None:
                self.process.kill()
            self.process.wait()
            self.returncode = self.process.returncode
            if self.rig is not None:
                self.rig.close()
            for f in self._files:
                f.close()

    def __enter__(self) -> "RuntimeHandle":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def start_runtime(directory: str | os.PathLike, io: str = "sim", *, binary: str | os.PathLike | None = None,
                  base_config: str | os.PathLike | None = None, plant_yaml=None, controller_yaml=None,
                  overrides: dict | None = None, duration_s: float | None = 0.0, autostart: bool | None = False,
                  edits: dict | None = None, initial: tuple[float, float, float] | None = None,
                  args=(), domain_id: int | None = None, dds_config: str | os.PathLike | None = None,
                  ready: Callable | None = None, timeout_s: float = 20.0, silent: bool = False) -> RuntimeHandle:
    """Start svsdp-runtime with a configuration written into `directory`
    (write_runtime_config) and a DDS client on its own domain, and wait until
    its status says it runs (`ready`, a predicate on Status; default running,
    and for SLCAN also > 100 frames received).

    io: "sim" (the runtime simulates the plant) or "slcan": the deterministic
    rig (svsdp.io.rig.Rig) plays drive, valves and sensors with the configured
    plant from `initial` (x_m, pA_Pa, pB_Pa; default the initial state of
    the program's scenario), lock-stepped with the runtime's frames, on a pty the
    runtime opens (--io slcan:PTY), with io.input_timeout_periods =
    SLCAN_INPUT_TIMEOUT_PERIODS unless `edits` set it; silent: the rig sends no feedback until rt.rig.inject("talk")
    (a bus where nothing answers). Anything else is passed as --io as it is."""
    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    binary = runtime_binary(binary)
    domain_id = next_domain_id() if domain_id is None else int(domain_id)
    edits = dict(edits or {})
    slcan = io == "slcan"
    if slcan and not any(k in (("realtime", "cpu"), "realtime.cpu") for k in edits):
        edits["realtime.cpu"] = RIG_CPU  # the rig shares the cycle's CPU (svsdp.io.rig.Rig)
    if slcan and not any(k in (("io", "input_timeout_periods"), "io.input_timeout_periods") for k in edits):
        edits["io.input_timeout_periods"] = SLCAN_INPUT_TIMEOUT_PERIODS
    cfg = write_runtime_config(directory, base=base_config, plant_yaml=plant_yaml, controller_yaml=controller_yaml,
                               overrides=overrides, domain_id=domain_id, duration_s=duration_s, autostart=autostart,
                               edits=edits)
    doc = yaml.safe_load(cfg.read_text())
    summary_path = directory / "summary.json"
    stdout_path, stderr_path = directory / "runtime.stdout", directory / "runtime.stderr"
    rig = None
    io_arg = io
    started: list = []
    try:
        if slcan:
            from ..io.rig import Rig

            cpu = int(quantity_value(doc["realtime"]["cpu"]))
            rig = Rig(cfg, initial=initial, silent=silent, cpu=cpu if cpu >= 0 else None)
            started.append(rig)
            io_arg = f"slcan:{rig.pty}"
        out, err = open(stdout_path, "w"), open(stderr_path, "w")
        started += [out, err]
        proc = subprocess.Popen([str(binary), "--config", str(cfg), "--io", io_arg, "--summary", str(summary_path),
                                 *map(str, args)], stdout=out, stderr=err, text=True)
    except BaseException:
        for thing in reversed(started):
            thing.close()
        raise
    from ..dds_client import RuntimeClient

    try:
        client = RuntimeClient(domain_id, dds_config or paths.dds_client_config(doc["dds"], cfg))
    except BaseException:
        proc.kill()
        proc.wait()
        for thing in reversed(started):
            thing.close()
        raise
    handle = RuntimeHandle(proc, client, config_path=cfg, summary_path=summary_path, stdout_path=stdout_path,
                           stderr_path=stderr_path, domain_id=domain_id, io="slcan" if slcan else io, rig=rig,
                           files=[out, err])
    if ready is None:
        ready = (lambda s: s.running and s.rx_frames > 100) if slcan and not silent else (lambda s: s.running)
    deadline = time.monotonic() + timeout_s
    try:
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"svsdp-runtime exited with {proc.returncode} at start; stderr: "
                                   f"{handle.stderr[-2000:]}")
            try:
                client.wait_for(ready, min(1.0, max(0.0, deadline - time.monotonic())))
                break
            except TimeoutError:
                if time.monotonic() >= deadline:
                    last = client.latest_status()
                    raise RuntimeError(f"svsdp-runtime not ready within {timeout_s} s (domain {domain_id}); "
                                       f"last status: {last}; stderr: {handle.stderr[-2000:]}") from None
    except BaseException:
        handle.close()
        raise
    return handle
