"""The DDS bridge (runtime/src/rt_dds.c) without the runtime: build/tests/dds_echo
(runtime/tests/dds_echo.c, a fake 1 kHz cycle around the bridge) against the
Python client (harness/svsdp/dds_client.py) over loopback with
configs/cyclonedds.xml, each test in a domain of its own.

dds_echo puts "echo <id> <kind> <target_m>" of the newest command into
status.last_rejection, the number of commands into status.commands_accepted,
the number of setpoints into telemetry.x_ref_m and status.rx_frames, the
newest setpoint into telemetry.x_m. Every wait here has a timeout."""
from __future__ import annotations

import itertools
import math
import os
import pathlib
import queue
import re
import signal
import subprocess
import threading
import time
import typing

import pytest

from svsdp.io import dds_types
from svsdp.dds_client import CommandKind, RuntimeClient

ROOT = pathlib.Path(__file__).resolve().parents[1]
ECHO = ROOT / "build" / "tests" / "dds_echo"
DDS_XML = ROOT / "configs" / "cyclonedds.xml"
IDL = ROOT / "configs" / "svsdp.idl"

needs_echo = pytest.mark.skipif(not ECHO.exists(), reason=f"{ECHO.relative_to(ROOT)} is not built")

_ids = itertools.count()


@pytest.fixture
def domain_id() -> int:
    """A domain of this test's own: from the pid (parallel runs, xdist workers
    are processes) and a counter (tests of one run). 1 ... 230 (Cyclone's
    port mapping ends at 232)."""
    return 1 + (os.getpid() * 37 + next(_ids)) % 230


class Echo:
    """build/tests/dds_echo in a subprocess; stdout lines through a thread."""

    def __init__(self, domain: int, *args: str):
        self.cmd = [str(ECHO), "--domain", str(domain), "--config", str(DDS_XML), *args]
        self.proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.lines: "queue.Queue[str]" = queue.Queue()
        self.stdout: typing.List[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.stdout.append(line.rstrip("\n"))
            self.lines.put(line.rstrip("\n"))

    def wait_line(self, prefix: str, timeout_s: float) -> str:
        deadline = time.monotonic() + timeout_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"{self.cmd}: no line '{prefix}...' within {timeout_s} s: {self.stdout} "
                                   f"(rc {self.proc.poll()})")
            try:
                line = self.lines.get(timeout=min(left, 0.1))
            except queue.Empty:
                continue
            if line.startswith(prefix):
                return line

    def wait_exit(self, timeout_s: float) -> int:
        rc = self.proc.wait(timeout=timeout_s)
        self._reader.join(timeout=2)
        return rc

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)
        self._reader.join(timeout=2)
        for f in (self.proc.stdout, self.proc.stderr):
            if f:
                f.close()


@pytest.fixture
def start_echo(domain_id):
    started: typing.List[Echo] = []

    def start(*args: str) -> Echo:
        e = Echo(domain_id, *args)
        started.append(e)
        e.wait_line("ready", 10)
        return e

    yield start
    for e in started:
        e.stop()


@pytest.fixture
def client(domain_id):
    c = RuntimeClient(domain_id, DDS_XML)
    yield c
    c.close()


def parse_echo(text: str):
    m = re.fullmatch(r"echo (\d+) (-?\d+) (\S+)", text)
    assert m, text
    return int(m.group(1)), int(m.group(2)), float(m.group(3))


def same_float(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


# ---- the Python mirror of the IDL ----------------------------------------

IDL_TO_PY = {"unsigned long long": "uint64", "unsigned long": "uint32", "long": "int32", "double": "float64",
             "boolean": "bool", "CommandKind": "CommandKind"}  # string<N> stays string<N>


def idl_structs() -> dict:
    text = re.sub(r"//[^\n]*", "", IDL.read_text())
    out = {}
    for name, body in re.findall(r"@final\s+struct\s+(\w+)\s*\{(.*?)\};", text, re.S):
        out[name] = re.findall(r"^\s*([\w<> ]+?)\s+(\w+)\s*;", body, re.M)
    return out


def py_type_name(t) -> str:
    if t is bool:
        return "bool"
    if t is CommandKind:
        return "CommandKind"
    meta = getattr(t, "__metadata__", None)
    if meta:
        m = meta[0]
        return f"string<{m.max_length}>" if hasattr(m, "max_length") else str(m)
    return str(t)


def test_python_types_mirror_the_idl():
    structs = idl_structs()
    assert set(structs) == {"Telemetry", "Status", "Command", "Setpoint"}, "every struct @final in the IDL"
    for name, members in structs.items():
        cls = getattr(dds_types, name)
        assert cls.__idl_typename__ == f"svsdp::{name}"
        assert cls.__idl_annotations__.get("extensibility") == "final"
        py = list(typing.get_type_hints(cls, include_extras=True).items())
        assert [n for n, _ in py] == [n for _, n in members], name
        for (pname, ptype), (itype, _) in zip(py, members):
            expected = IDL_TO_PY.get(itype.strip(), itype.strip())
            assert py_type_name(ptype) == expected, f"{name}.{pname}: {itype} vs {ptype}"
    text = re.sub(r"//[^\n]*", "", IDL.read_text())
    enum = re.search(r"enum\s+CommandKind\s*\{(.*?)\};", text, re.S).group(1)
    names = [n.strip() for n in enum.split(",") if n.strip()]
    assert [(k.name, k.value) for k in CommandKind] == [(n, i) for i, n in enumerate(names)]
    assert CommandKind.__idl_typename__ == "svsdp::CommandKind"


def test_types_round_trip():
    st = dds_types.Status(cycle=7, t_s=0.5, state=3, state_name="TRACKING", faults=0, fault_reasons="",
                          rt_active=True, running=True, overruns=1, latency_p50_s=1e-5, latency_p99_s=2e-5,
                          latency_p999_s=3e-5, latency_max_s=4e-5, exec_max_s=5e-6, rx_frames=1, tx_frames=2,
                          unknown_id=0, wrong_dlc=0, out_of_range=0, malformed=0, overflow=0, input_timeouts=0,
                          commands_accepted=4, commands_rejected=1, last_command_id=9,
                          last_rejection="9 MOVE_TO: out of range", command_rejections="TARGET_BEYOND_LIMIT=1",
                          setpoints_accepted=2, setpoints_rejected=1, last_setpoint_rejection="3 nan m: TARGET_INVALID",
                          stale_inputs="POSITION", drive_status=1, fault_cycle=12, fault_time_s=1234.5)
    assert dds_types.Status.deserialize(st.serialize()) == st
    cmd = dds_types.Command(id=1, kind=CommandKind.COMMAND_MOVE_TO.value, target_m=0.25)
    assert dds_types.Command.deserialize(cmd.serialize()) == cmd


# ---- without a runtime: nothing hangs ------------------------------------

def test_send_without_runtime_times_out(client):
    t0 = time.monotonic()
    with pytest.raises(TimeoutError):
        client.send_command("ENABLE", match_timeout_s=0.3)
    with pytest.raises(TimeoutError):
        client.send_setpoint(0.1, match_timeout_s=0.3)
    assert client.latest_status(timeout_s=0.3) is None
    with pytest.raises(TimeoutError):
        client.wait_for(lambda s: True, timeout_s=0.3)
    assert time.monotonic() - t0 < 5


# ---- through the bridge --------------------------------------------------

@needs_echo
@pytest.mark.parametrize("decimation", [10, 1])
def test_telemetry_decimated(client, start_echo, decimation):
    start_echo("--duration", "6", "--decimation", str(decimation))
    assert client.wait_matched(10), "the bridge's endpoints were not discovered"
    client.wait_telemetry(1, 5)
    time.sleep(0.3)
    client.take_telemetry()
    t0 = time.monotonic()
    time.sleep(2.0)
    samples = client.take_telemetry()
    elapsed = time.monotonic() - t0
    cycles = [s.cycle for s in samples]
    assert cycles, "no telemetry"
    assert all(c % decimation == 0 for c in cycles), "only every Nth cycle"
    assert cycles == sorted(cycles) and len(set(cycles)) == len(cycles)
    span = (cycles[-1] - cycles[0]) // decimation + 1
    assert len(cycles) >= 0.98 * span, f"best effort on loopback lost {span - len(cycles)} of {span}"
    rate = len(cycles) / elapsed
    assert 0.6 * 1000 / decimation <= rate <= 1.3 * 1000 / decimation, f"{rate:.1f} samples/s"


@needs_echo
def test_status_is_transient_local(domain_id, start_echo):
    # one status only (at cycle 0): a reader created later can only have it
    # from the writer's history
    echo = start_echo("--duration", "30", "--status-ms", "1000000")
    time.sleep(0.5)
    created_ns = time.time_ns()
    with RuntimeClient(domain_id, DDS_XML) as late:
        st = late.latest_status(timeout_s=10)
        assert st is not None, "the late reader did not get the last status"
        assert st.cycle == 0 and st.running and st.state_name == "ECHO"
        assert st.sample_info.source_timestamp < created_ns, "written before the reader existed"
        # and a stop (SIGTERM) publishes the final status before the exit
        echo.proc.send_signal(signal.SIGTERM)
        assert echo.wait_exit(15) == 0
        final = late.wait_for(lambda s: not s.running, timeout_s=5)
        assert final.state_name == "STOPPED" and final.cycle > 0


@needs_echo
def test_commands_come_back_in_the_status(client, start_echo):
    start_echo("--duration", "20")
    assert client.wait_matched(10)
    cases = [(CommandKind.COMMAND_ENABLE, math.nan), (CommandKind.COMMAND_MOVE_TO, 0.125),
             (CommandKind.COMMAND_MOVE_TO, math.nan), (CommandKind.COMMAND_MOVE_TO, 1e9),
             (CommandKind.COMMAND_MOVE_TO, -math.inf), (CommandKind.COMMAND_HOLD, math.nan),
             (CommandKind.COMMAND_RESUME, math.nan), (CommandKind.COMMAND_START_TRAJECTORY, math.nan),
             (CommandKind.COMMAND_RESET_FAULT, math.nan), (CommandKind.COMMAND_DISABLE, 5e-324),
             (CommandKind.COMMAND_STOP, math.nan), (CommandKind.COMMAND_QUICK_STOP, math.nan), (99, 0.5)]
    stops = {CommandKind.COMMAND_DISABLE, CommandKind.COMMAND_STOP, CommandKind.COMMAND_QUICK_STOP,
             CommandKind.COMMAND_HOLD}
    for kind, target in cases:
        cid = client.send_command(kind, target)
        st = client.wait_for(lambda s: s.last_command_id == cid, timeout_s=5)
        value = kind if isinstance(kind, int) else kind.value
        if kind in stops:   # through the stop word: the kind and the id, no target
            assert st.last_rejection == f"echo {cid} {value} stop"
            continue
        got_id, got_kind, got_target = parse_echo(st.last_rejection)
        assert (got_id, got_kind) == (cid, value)   # an unknown kind arrives as it is (the cycle rejects it)
        assert same_float(got_target, target), (st.last_rejection, target)
    st = client.wait_for(lambda s: s.commands_accepted == len(cases), timeout_s=5)
    assert st.running


@needs_echo
def test_command_burst_is_delivered_in_order(client, start_echo):
    start_echo("--duration", "20")
    assert client.wait_matched(10)
    n = 300  # more than the bridge's queue (64): the rest waits in the reader
    ids = [client.send_command(CommandKind.COMMAND_MOVE_TO, 0.001 * i, id=1000 + i) for i in range(n)]
    st = client.wait_for(lambda s: s.commands_accepted >= n, timeout_s=10)
    assert st.commands_accepted == n and st.commands_rejected == 0, "every command once"
    assert st.last_command_id == ids[-1], "in order: the last one last"
    assert parse_echo(st.last_rejection)[:2] == (ids[-1], CommandKind.COMMAND_MOVE_TO.value)


@needs_echo
def test_rate_limit_per_writer_and_stops_never_limited(client, domain_id, start_echo):
    """dds.command_rate_limit: a writer gets a burst of 10, then the rate;
    the rest is counted (commands_rejected here), never queued. A stop
    command in the middle of the flood still arrives, and another writer
    has a budget of its own."""
    start_echo("--duration", "20", "--rate-limit", "20")
    assert client.wait_matched(10)
    start = time.monotonic()
    n = 200
    for i in range(n):
        client.send_command(CommandKind.COMMAND_RESUME, id=1 + i)
        if i == n // 2:
            client.send_command(CommandKind.COMMAND_DISABLE, id=5000)
    elapsed = time.monotonic() - start
    st = client.wait_for(lambda s: s.commands_accepted + s.commands_rejected >= n + 1, timeout_s=10)
    popped = st.commands_accepted - 1                    # the DISABLE came through the stop word
    assert 10 <= popped <= 10 + 20 * elapsed + 2, (popped, elapsed)
    assert st.commands_rejected == n - popped
    other = RuntimeClient(domain_id, DDS_XML)
    try:
        assert other.wait_matched(10)
        for i in range(5):
            other.send_command(CommandKind.COMMAND_RESUME, id=9000 + i)
        st = client.wait_for(lambda s: s.last_command_id == 9004, timeout_s=5)
        assert st.commands_rejected == n - popped        # a fresh writer's five all passed
    finally:
        other.close()


def test_the_runtimes_built_in_loopback_configuration_is_configs_cyclonedds_xml():
    """dds.scope loopback uses a configuration compiled into the runtime;
    the clients use configs/cyclonedds.xml: the two must say the same."""
    text = (ROOT / "runtime" / "src" / "rt_dds.c").read_text()
    macro = re.search(r"#define RT_DDS_LOOPBACK_XML(.*?)\n\n", text, re.S).group(1)
    built_in = "".join(re.findall(r'"((?:[^"\\]|\\.)*)"', macro)).replace('\\"', '"')
    xml = re.sub(r"<!--.*?-->", "", DDS_XML.read_text(), flags=re.S)
    xml = re.sub(r"<\?xml[^>]*\?>", "", xml)
    assert re.sub(r">\s+<", "><", xml.strip()) == built_in


@needs_echo
def test_setpoints_arrive(client, start_echo):
    start_echo("--duration", "20", "--decimation", "10")
    assert client.wait_matched(10)
    # The setpoint reader keeps the newest 8 (rt_dds.c SETPOINT_HISTORY: the
    # newest win when the cycle falls behind), so a burst of at most 8 must
    # arrive whole however long the machine stalls: 5 bursts of 8, each sent
    # once the last one is counted.
    n, burst = 40, 8
    last = None

    def counted_at_least(count):
        nonlocal last
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:
            tel = client.wait_telemetry(1, 0.2)
            if tel:
                last = tel[-1]
                if last.x_ref_m >= count:
                    return
            client.take_telemetry()

    for first in range(0, n, burst):
        for i in range(first, first + burst):
            client.send_setpoint(0.01 * i)
        counted_at_least(first + burst)
        assert last is not None and last.x_ref_m == first + burst, f"setpoints counted: {last and last.x_ref_m}"
    assert last.x_m == pytest.approx(0.01 * (n - 1))
    st = client.wait_for(lambda s: s.rx_frames == n, timeout_s=5)
    assert st.running


@needs_echo
def test_final_status_after_the_program_ends(client, start_echo):
    echo = start_echo("--duration", "1.5")
    assert client.wait_matched(10)
    assert echo.wait_exit(20) == 0
    done = echo.wait_line("done", 5)
    assert "write_errors 0" in done, done
    client.poll()
    st = client.latest_status()
    assert st is not None and not st.running, st
    assert st.cycle == 1500 and st.state_name == "STOPPED"
    assert any(s.running for s in client.statuses), "the periodic ones came before"
