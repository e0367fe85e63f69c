"""svsdp-runtime --io sim commanded over DDS (loopback Cyclone config):
enable, move, NaN and out-of-range and not-allowed commands rejected with a
reason, setpoints, telemetry, the final status."""
import math
import time

import pytest

from runtime_util import CONFIGS, domain_id, start_runtime, stop, summary, write_config
from svsdp.dds_client import RuntimeClient


@pytest.fixture
def runtime_and_client(tmp_path):
    cfg = write_config(tmp_path, {("cycle", "duration"): 0.0})
    # commands, not the built-in program, drive this run
    text = cfg.read_text().replace("program_autostart: true", "program_autostart: false")
    cfg.write_text(text)
    out = tmp_path / "summary.json"
    proc = start_runtime(["--config", str(cfg), "--io", "sim", "--summary", str(out)])
    client = RuntimeClient(domain_id(), CONFIGS / "cyclonedds.xml")
    try:
        client.wait_for(lambda s: s.running, 20.0)
        yield proc, client, out
    finally:
        client.close()
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def state_is(name):
    return lambda s: s.state_name == name


def ready_telemetry(client, timeout_s=5.0):
    """The first telemetry sample in READY (telemetry is best effort and may
    trail the status by a few samples)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        client.wait_telemetry(1, 0.2)
        held = client.take_telemetry()
        if held and held[-1].state == 2:
            return held[-1]
    raise AssertionError("no telemetry in READY")


def test_commands_over_dds_move_the_cylinder(runtime_and_client):
    proc, client, out = runtime_and_client
    assert client.latest_status(5.0).state_name == "DISABLED"
    client.send_command("ENABLE")
    client.wait_for(state_is("READY"), 15.0)

    # rejected, never applied: NaN, out of range, not allowed in READY, unknown program state
    for kind, target, reason in (("MOVE_TO", math.nan, "TARGET_INVALID"), ("MOVE_TO", 5.0, "TARGET_BEYOND_LIMIT"),
                                 ("RESUME", math.nan, "NOT_IN_THIS_STATE")):
        cid = client.send_command(kind, target)
        status = client.wait_for(lambda s, cid=cid: s.last_command_id == cid and str(cid) in s.last_rejection, 5.0)
        assert reason in status.last_rejection and kind in status.last_rejection
        assert status.state_name == "READY"
    rejected = client.latest_status().commands_rejected
    assert rejected >= 3

    client.send_command("MOVE_TO", 0.30)
    client.wait_for(state_is("TRACKING"), 5.0)
    done = client.wait_for(state_is("READY"), 15.0)
    last = ready_telemetry(client)
    assert abs(last.x_m - 0.30) < 1e-3 and abs(last.x_ref_m - 0.30) < 1e-9
    assert done.faults == 0 and done.commands_rejected == rejected

    # a setpoint stream: each sample becomes a move when READY (the newest wins)
    client.send_setpoint(0.25)
    client.wait_for(state_is("TRACKING"), 5.0)
    client.wait_for(state_is("READY"), 15.0)
    assert abs(ready_telemetry(client).x_ref_m - 0.25) < 1e-9

    client.send_command("DISABLE")
    client.wait_for(state_is("DISABLED"), 5.0)
    code, stdout, stderr = stop(proc)
    assert code == 0, stdout + stderr
    final = client.wait_for(lambda s: not s.running, 10.0)
    assert final.state_name == "DISABLED"
    info = summary(out)
    assert info["commands_rejected"] == rejected and info["commands_accepted"] == 3   # ENABLE, MOVE_TO, DISABLE
    assert "TARGET_INVALID" in info["last_rejection"] or "NOT_IN_THIS_STATE" in info["last_rejection"]
    assert info["setpoints_accepted"] == 1 and info["setpoints_rejected"] == 0
    assert "TARGET_BEYOND_LIMIT=1" in info["command_rejections"] and "TARGET_INVALID=1" in info["command_rejections"]


def test_telemetry_is_decimated(runtime_and_client):
    _proc, client, _out = runtime_and_client
    samples = client.wait_telemetry(50, 10.0)
    cycles = [s.cycle for s in samples]
    assert all(c % 10 == 0 for c in cycles)       # dds.telemetry_decimation: 10
    assert cycles == sorted(cycles)


def test_unknown_command_kinds_are_counted_with_their_reason(runtime_and_client):
    _proc, client, _out = runtime_and_client
    for kind in (9, 42, -1):
        cid = client.send_command(kind)
        status = client.wait_for(lambda s, cid=cid: s.last_command_id == cid and str(cid) in s.last_rejection, 5.0)
        assert status.last_rejection == f"{cid} ?: UNKNOWN_COMMAND"
    assert "UNKNOWN_COMMAND=3" in client.latest_status().command_rejections
    assert client.latest_status().state_name == "DISABLED"


def test_setpoints_that_cannot_be_a_move_are_counted_with_their_reason(runtime_and_client):
    _proc, client, _out = runtime_and_client
    cases = ((math.nan, "TARGET_INVALID"), (math.inf, "TARGET_INVALID"), (-math.inf, "TARGET_INVALID"),
             (0.9, "TARGET_BEYOND_LIMIT"), (0.01, "TARGET_BEYOND_LIMIT"),
             (0.30, "NOT_IN_THIS_STATE"))                          # a valid one, but the drive is DISABLED
    for i, (x, reason) in enumerate(cases):
        seq = client.send_setpoint(x)
        status = client.wait_for(lambda s, i=i: s.setpoints_rejected == i + 1, 5.0)
        assert status.last_setpoint_rejection.startswith(f"{seq} ") and reason in status.last_setpoint_rejection
    assert client.latest_status().setpoints_accepted == 0
    assert client.latest_status().state_name == "DISABLED"


def test_quick_stop_and_stop_over_dds(runtime_and_client):
    proc, client, out = runtime_and_client
    client.send_command("ENABLE")
    client.wait_for(state_is("READY"), 15.0)
    client.send_command("MOVE_TO", 0.5)
    client.wait_for(state_is("TRACKING"), 5.0)
    client.send_command("STOP")                                    # STOP 2: decelerate, stay enabled
    client.wait_for(state_is("STOPPING"), 5.0)
    ready = client.wait_for(state_is("READY"), 5.0)
    assert ready.faults == 0
    assert abs(ready_telemetry(client).x_ref_m - 0.5) > 0.01      # the move was given up
    client.send_command("MOVE_TO", 0.2)
    client.wait_for(state_is("TRACKING"), 5.0)
    client.send_command("QUICK_STOP")                              # STOP 1: decelerate, then disabled
    client.wait_for(state_is("DISABLED"), 5.0)
    code, stdout, stderr = stop(proc)
    assert code == 0, stdout + stderr
    assert summary(out)["commands_accepted"] == 5    # ENABLE, MOVE_TO, STOP, MOVE_TO, QUICK_STOP
