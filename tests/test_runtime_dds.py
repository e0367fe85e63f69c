"""svsdp-runtime --io sim commanded over DDS (loopback Cyclone config):
enable, move, NaN and out-of-range and not-allowed commands rejected with a
reason, setpoints, telemetry, the final status."""
import math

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
    telemetry = client.take_telemetry()
    assert telemetry, "no telemetry"
    assert abs(telemetry[-1].x_m - 0.30) < 1e-3 and abs(telemetry[-1].x_ref_m - 0.30) < 1e-9
    assert done.faults == 0 and done.commands_rejected == rejected

    # a setpoint stream: each sample becomes a move when READY (the newest wins)
    client.send_setpoint(0.25)
    client.wait_for(state_is("TRACKING"), 5.0)
    client.wait_for(state_is("READY"), 15.0)
    assert abs(client.take_telemetry()[-1].x_ref_m - 0.25) < 1e-9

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
