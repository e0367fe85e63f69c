"""End to end over SLCAN: svsdp-runtime on one end of a pseudo-terminal
pair, the harness on the other as drive and sensors (python-can `slcan`,
frames coded with cantools from configs/svsdp.dbc, the plant stepped by one
control period per received DriveCommand frame), commands over DDS.

Relaxed for a Python peer on a shared machine: the input timeout is 20
periods instead of 3 (the 1 ms period itself is kept: the load-pressure loop
needs it). Tracking criterion: at most 1 mm (fig. 9 asks 0.5 mm of the
in-process loop; the bench adds the Python peer's jitter to the loop)."""
import math
import time

import pytest

from runtime_util import CONFIGS, domain_id, start_runtime, stop, summary, write_config
from svsdp.can_bench import CanBench, open_pty_pair
from svsdp.dds_client import RuntimeClient
from svsdp.plant import Plant, load_params
from svsdp.testing import DriveAndSensors


def wait_state(client, name, timeout_s):
    """Wait for a controller state; on a timeout, say where the runtime is."""
    try:
        return client.wait_for(lambda s: s.state_name == name, timeout_s)
    except TimeoutError:
        last = client.latest_status()
        raise AssertionError(f"no {name} within {timeout_s} s; last status: "
                             f"{last.state_name if last else None} {last.fault_reasons if last else ''}") from None


@pytest.fixture
def rig(tmp_path):
    pair = open_pty_pair()
    runtime_path, harness_path = pair
    plant = Plant(load_params(CONFIGS / "plant.yaml"))
    plant.reset(0.30, 17.3e5, 25.0e5)
    bench = CanBench(harness_path)
    peer = DriveAndSensors(bench, plant)
    peer.start()
    cfg = write_config(tmp_path, {("cycle", "duration"): 0.0, ("io", "input_timeout_periods"): 20})
    cfg.write_text(cfg.read_text().replace("program_autostart: true", "program_autostart: false"))
    out = tmp_path / "summary.json"
    proc = start_runtime(["--config", str(cfg), "--io", f"slcan:{runtime_path}", "--summary", str(out)])
    client = RuntimeClient(domain_id(), CONFIGS / "cyclonedds.xml")
    try:
        client.wait_for(lambda s: s.running and s.rx_frames > 100, 20.0)
        yield proc, client, peer, out
    finally:
        client.close()
        peer.running = False
        peer.join(timeout=5)
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        bench.close()
        pair.close()


def test_enable_move_and_disable_through_the_bus(rig):
    proc, client, peer, out = rig
    client.send_command("ENABLE")
    wait_state(client, "READY", 30.0)
    client.take_telemetry()
    client.send_command("MOVE_TO", 0.40)
    wait_state(client, "TRACKING", 5.0)
    wait_state(client, "READY", 30.0)
    telemetry = client.take_telemetry()
    moving = [t for t in telemetry if t.state == 3]
    assert len(moving) > 50
    worst = max(abs(t.x_ref_m - t.x_m) for t in moving)
    print(f"worst tracking error over SLCAN: {worst * 1e3:.3f} mm")
    assert worst <= 1e-3, worst
    assert abs(peer.plant.outputs["x_m"] - 0.40) < 1e-3   # the rig really moved
    status = client.latest_status()
    assert status.faults == 0 and status.wrong_dlc == 0 and status.malformed == 0
    client.send_command("DISABLE")
    wait_state(client, "DISABLED", 5.0)
    code, stdout, stderr = stop(proc)
    assert code == 0, stdout + stderr
    info = summary(out)
    assert info["io"] == "slcan" and info["rx_frames"] > 3000 and info["tx_frames"] > 2000


def test_sensor_frames_stop_fault_with_safe_commands(rig):
    proc, client, peer, out = rig
    client.send_command("ENABLE")
    wait_state(client, "READY", 30.0)
    client.send_command("MOVE_TO", 0.50)
    wait_state(client, "TRACKING", 5.0)
    time.sleep(0.2)
    stopped = time.monotonic()
    peer.feedback = False
    status = wait_state(client, "FAULT", 5.0)
    assert time.monotonic() - stopped < 1.0
    assert "EXTERNAL" in status.fault_reasons and "STALE_INPUT" in status.fault_reasons
    assert status.input_timeouts >= 1
    time.sleep(0.1)
    # the command frames on the bus carry the safe values
    cmd = peer.last_command
    assert cmd["enable"] == 0 and cmd["wm_ref_radps"] == 0.0
    assert cmd["valve_a_cmd"] == 0.0 and cmd["valve_b_cmd"] == 0.0   # configs/controller.yaml safe commands
    # sensors back: the fault stays latched until reset
    peer.feedback = True
    time.sleep(0.2)
    assert client.latest_status(1.0).state_name == "FAULT"
    client.send_command("RESET_FAULT")
    wait_state(client, "DISABLED", 5.0)
    code, stdout, stderr = stop(proc)
    assert code == 0, stdout + stderr


def test_malformed_lines_and_wrong_dlc_are_counted_and_survived(rig):
    proc, client, peer, out = rig
    before = client.latest_status(2.0)
    bench = peer.bench
    for line in (b"garbage\r", b"t18\r", b"tXYZ300\r", b"t1800\r"):
        bench.send_raw(line)
    bench.send_frame(0x181, b"\x01\x02")          # ChamberPressures with DLC 2
    bench.send_frame(0x7F0, b"\x00" * 8)          # an ID the DBC does not define
    after = client.wait_for(lambda s: s.wrong_dlc > before.wrong_dlc and s.unknown_id > before.unknown_id
                            and s.malformed >= before.malformed + 3, 5.0)
    assert after.state_name == "DISABLED" and after.running
    client.send_command("ENABLE")
    wait_state(client, "READY", 30.0)      # still works
    code, _stdout, _stderr = stop(proc)
    assert code == 0
    assert math.isfinite(summary(out)["min_pA_Pa"])
