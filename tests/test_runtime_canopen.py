"""svsdp-runtime --io canopen:slcan:PTY (runtime/src/rt_io_canopen.c).

A silent bus: the runtime opens the slave end of a pty where nothing
answers. It must reset the network, wait for the boot-ups, give up after
the boot timeout naming every missing node (stderr and the summary's
io_status), and never send a PDO: no RPDO of the drive at all (so no
controlword 0x0F, no target velocity), only the SLCAN set-up lines and NMT
commands. The frames are parsed from the pty by hand (SLCAN 't' lines)."""
import os
import pathlib
import types
import pty
import select
import time
import tty

import pytest

from svsdp.testing.runtime import start_runtime

DRIVE_RPDO = 0x201       # configs/canopen.yaml nodes.drive.rpdo[0].cob_id
IO_RPDO = 0x203
NODES = ("drive (node 1)", "position (node 2)", "io (node 3)")


def parse_slcan(data: bytes):
    """(id, bytes) of every standard data frame line 'tIIILDD..'."""
    frames = []
    for line in data.replace(b"\n", b"\r").split(b"\r"):
        if line[:1] == b"t" and len(line) >= 5:
            ident, dlc = int(line[1:4], 16), int(line[4:5], 16)
            frames.append((ident, bytes.fromhex(line[5:5 + 2 * dlc].decode())))
    return frames


@pytest.fixture
def silent_pty():
    master, slave = pty.openpty()
    tty.setraw(slave)
    yield master, os.ttyname(slave)
    os.close(master)
    os.close(slave)


def test_silent_bus_reports_missing_nodes_and_never_enables(tmp_path, silent_pty):
    master, name = silent_pty
    rt = start_runtime(tmp_path / "rt", f"canopen:slcan:{name}", duration_s=3.0)
    data = b""
    try:
        rt.client.send_command("ENABLE")                           # an operator asks: nothing may move
        deadline = time.monotonic() + 20.0
        while rt.running() and time.monotonic() < deadline:
            if select.select([master], [], [], 0.05)[0]:
                data += os.read(master, 65536)
        rc = rt.wait(10.0)
        while select.select([master], [], [], 0.05)[0]:
            data += os.read(master, 65536)
        summary = rt.summary()
        stderr = rt.stderr
    finally:
        rt.close()
    assert rc == 0
    frames = parse_slcan(data)
    assert (0x000, bytes([0x82, 0x00])) in frames                 # NMT reset communication, all nodes
    for ident, payload in frames:
        assert ident == 0x000, f"only NMT commands on a silent bus, got 0x{ident:03X} {payload.hex()}"
        if ident == DRIVE_RPDO:                                    # (never reached: kept as the safety statement)
            assert int.from_bytes(payload[0:2], "little") & 0x0F != 0x0F
            assert int.from_bytes(payload[2:6], "little", signed=True) == 0
    status = summary["io_status"]
    assert "phase failed" in status and "no boot-up" in status
    for node in NODES:
        assert node in status and node in stderr
    assert summary["final_state"] == "DISABLED"
    assert summary["faults"] == 0 or "DRIVE" not in summary["fault_reasons"]


# ------------------------------------------------------------------------------------------------
# End to end: the python-canopen emulators (harness/svsdp/canopen) and the plant (cosim.py) on the
# far end of an SLCAN pty pair (svsdp.canopen.ptybus: python-can's slcan interface on one pty, the
# runtime on the other). The runtime at 5 ms (Python's emulators cannot follow a 1 kHz SYNC; 5 ms
# runs, 10 ms makes the loop with the emulators' delay unstable in pressurization), a SYNC every
# cycle. The supervisor is relaxed for the emulated bus's delay (the speed feedback is one SYNC + the
# emulators' Python latency + the plant thread's 5 ms behind): speed_deviation 60 rad/s for 0.3 s,
# crosscheck window 5 mm, following error 20 mm, pressurize timeout 20 s, drive enable timeout 1 s
# (the stepper's three transitions take a SYNC round trip each), io.input_timeout_periods 20 (100 ms: a Python
# emulator's TPDO may come tens of ms late); the design's crossover ratios lowered (motion 0.1,
# level 0.03); a slower move (v_max 0.05 m/s, a_max 0.25 m/s^2). The plant runs in the emulators'
# wall-clock thread on a shared 2-CPU machine: its jitter is what the relaxed limits absorb.

PERIOD_S = 0.005
EMULATOR_OVERRIDES = {"controller": {"supervisor.speed_deviation": 60.0, "supervisor.speed_deviation_time": 0.3,
                                     "supervisor.crosscheck_displacement": 5.0e-3,
                                     "supervisor.following_error_max": 0.02, "supervisor.pressurize_timeout": 20.0,
                                     "supervisor.drive_enable_timeout": 1.0,
                                     "trajectory.v_max": 0.05, "trajectory.a_max": 0.25,
                                     "design.motion_crossover_ratio": 0.1, "design.level_crossover_ratio": 0.03}}
CANOPEN_YAML = pathlib.Path(__file__).parent / "data" / "canopen-emulators.yaml"
X0_M, TARGET_M = 0.30, 0.35


@pytest.fixture
def rig(tmp_path):
    canopen = pytest.importorskip("canopen")
    from svsdp.canopen.demo import build_rig
    from svsdp.canopen.ptybus import PtyPair

    pair = PtyPair()
    net = canopen.Network()
    net.connect(interface="slcan", channel=pair.peer_pty, bitrate=1000000)
    drive, pos, io, coupling = build_rig(net, 1, 2, 3, with_plant=True, x0_m=X0_M)
    for node in (drive, pos, io):
        node.start()
    coupling.start()
    rt = start_runtime(tmp_path / "rt", f"canopen:slcan:{pair.runtime_pty}", args=["--canopen", CANOPEN_YAML],
                       edits={"cycle.period": PERIOD_S, "io.input_timeout_periods": 20,
                              "realtime.sched_priority": 0},
                       overrides=EMULATOR_OVERRIDES, timeout_s=30.0)
    yield types.SimpleNamespace(rt=rt, pair=pair, drive=drive, pos=pos, io=io, coupling=coupling)
    rt.close()
    coupling.stop()
    for node in (drive, pos, io):
        if node._running:
            node.stop()
    net.disconnect()
    pair.close()


def controlwords(frames):
    """(time, controlword, target velocity) of the drive's RPDO."""
    return [(t, int.from_bytes(d[0:2], "little"), int.from_bytes(d[2:6], "little", signed=True))
            for t, i, d in frames if i == DRIVE_RPDO]


def test_emulated_rig_boots_enables_moves_and_disables_in_order(rig):
    from svsdp.canopen.ptybus import slcan_frames

    rt = rig.rt
    rt.client.wait_for(lambda s: "DRIVE" not in s.stale_inputs and s.stale_inputs == "", 20.0)
    rt.client.send_command("ENABLE")
    status = rt.client.wait_for(lambda s: s.state_name in ("READY", "FAULT"), 40.0)
    assert status.state_name == "READY", status.fault_reasons
    rt.client.send_command("MOVE_TO", TARGET_M)
    rt.client.wait_for(lambda s: s.state_name == "TRACKING", 5.0)
    status = rt.client.wait_for(lambda s: s.state_name in ("READY", "FAULT"), 20.0)
    assert status.state_name == "READY", status.fault_reasons
    time.sleep(1.0)                                                     # holding: settled
    assert rt.client.latest_status().state_name == "READY"
    x_end_m = rig.pos.get_raw(0x6004) * 1e-6
    assert rt.stop() == 0
    summary = rt.summary()
    assert summary["final_state"] == "DISABLED" and summary["fault_reasons"] == []
    print(f"canopen e2e: x_end {x_end_m * 1e3:.3f} mm (target {TARGET_M * 1e3:.0f} mm), max tracking error "
          f"{summary['max_abs_tracking_error_m'] * 1e3:.3f} mm, rx {summary['rx_frames']} tx {summary['tx_frames']}")
    assert abs(x_end_m - TARGET_M) < 5e-3                               # arrived within 5 mm
    assert summary["max_abs_tracking_error_m"] < 20e-3                  # the relaxed following_error_max

    sent, received = slcan_frames(rig.pair.log, "rt"), slcan_frames(rig.pair.log, "peer")
    start = next(t for t, i, d in sent if i == 0 and d == bytes([0x01, 0x00]))       # NMT start, all nodes
    reset = next(t for t, i, d in sent if i == 0 and d == bytes([0x82, 0x00]))
    assert reset < start
    for node_id in (1, 2, 3):                                                        # every boot-up seen first
        assert any(i == 0x700 + node_id and d == b"\x00" and reset < t < start for t, i, d in received)
    cws = controlwords(sent)
    first_enable = next(t for t, cw, v in cws if cw & 0x0F == 0x0F)
    for node_id in (1, 2, 3):                                                        # operational before it
        assert any(i == 0x700 + node_id and d == b"\x05" and start < t < first_enable for t, i, d in received)
    for tpdo in (0x181, 0x182, 0x183):                                               # every input arrived
        assert any(i == tpdo and start < t < first_enable for t, i, d in received)
    assert all(v == 0 for t, cw, v in cws if t < first_enable)                       # no speed before it
    order = [cw for t, cw, v in cws if t < first_enable]
    assert 0x06 in order and 0x07 in order and order.index(0x06) < order.index(0x07)  # 2 shutdown, 3 switch on
    last_enable = max(t for t, cw, v in cws if cw == 0x0F)
    after = [(cw, v) for t, cw, v in cws if t > last_enable]
    assert after and after[0] == (0x07, 0)                                           # 5 disable operation ...
    assert any(cw == 0x06 for cw, v in after) and all(v == 0 for cw, v in after)     # ... then 8 shutdown
    assert rig.drive.state == "READY TO SWITCH ON"


def test_encoder_heartbeat_loss_faults_naming_it_with_safe_outputs(rig):
    from svsdp.canopen.ptybus import slcan_frames

    rt = rig.rt
    rt.client.wait_for(lambda s: s.stale_inputs == "", 20.0)
    rt.client.send_command("ENABLE")
    status = rt.client.wait_for(lambda s: s.state_name in ("READY", "FAULT"), 40.0)
    assert status.state_name == "READY", status.fault_reasons
    t_loss = time.monotonic()
    rig.pos.stop()                                     # the encoder falls silent: no heartbeat, no TPDO
    status = rt.client.wait_for(lambda s: s.state_name == "FAULT", 5.0)
    assert "STALE_INPUT" in status.fault_reasons.split(","), status.fault_reasons
    time.sleep(0.6)                                    # past the consumer time (0.35 s)
    rt.stop()
    summary = rt.summary()
    assert "heartbeat lost or not operational: position (node 2)" in summary["io_status"]
    assert "position (node 2)" in rt.stderr
    sent = slcan_frames(rig.pair.log, "rt")
    late = [(cw, v) for t, cw, v in controlwords(sent) if t > t_loss + 0.5]
    assert late and all(cw & 0x0F != 0x0F and v == 0 for cw, v in late)             # disabled, no speed
    valves = [d for t, i, d in sent if i == IO_RPDO and t > t_loss + 0.5]
    assert valves and all(d == bytes(4) for d in valves)                            # safe valve commands 0


def test_drive_emcy_faults_and_is_reset_only_on_reset_fault(rig):
    from svsdp.canopen.ptybus import slcan_frames

    rt = rig.rt
    rt.client.wait_for(lambda s: s.stale_inputs == "", 20.0)
    rt.client.send_command("ENABLE")
    status = rt.client.wait_for(lambda s: s.state_name in ("READY", "FAULT"), 40.0)
    assert status.state_name == "READY", status.fault_reasons
    t_fault = time.monotonic()
    rig.drive.inject_fault(0x2310)                      # EMCY 0x2310, fault reaction active, fault
    status = rt.client.wait_for(lambda s: s.state_name == "FAULT", 5.0)
    assert "DRIVE_FAULT" in status.fault_reasons.split(","), status.fault_reasons
    time.sleep(1.0)
    assert rig.drive.state == "FAULT"                   # no fault reset without the operator's RESET_FAULT
    sent = slcan_frames(rig.pair.log, "rt")
    late = [(cw, v) for t, cw, v in controlwords(sent) if t > t_fault + 0.3]
    assert late and all(cw == 0 and v == 0 for cw, v in late)
    t_reset = time.monotonic()
    rt.client.send_command("RESET_FAULT")
    deadline = time.monotonic() + 5.0
    while rig.drive.state == "FAULT" and time.monotonic() < deadline:
        time.sleep(0.05)
    assert rig.drive.state != "FAULT"                   # 15 fault reset: the rising edge of bit 7
    sent = slcan_frames(rig.pair.log, "rt")
    cws = [cw for t, cw, v in controlwords(sent) if t > t_reset]
    assert 0x80 in cws and cws.index(0x80) > 0 and cws[cws.index(0x80) - 1] & 0x80 == 0
    time.sleep(0.3)
    rt.client.send_command("RESET_FAULT")               # the controller's own latch, now the drive is clear
    rt.client.wait_for(lambda s: s.state_name == "DISABLED", 5.0)
    rt.stop()
    summary = rt.summary()
    assert "emcy 1 (last node 1 code 0x2310)" in summary["io_status"], summary["io_status"]
