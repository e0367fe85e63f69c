"""svsdp-runtime --io canopen:slcan:PTY (runtime/src/rt_io_canopen.c).

A silent bus (below); then end to end against the python-canopen emulators
and the plant in lock-step: the fig. 9 program and the faults (the second
part's comment).

A silent bus: the runtime opens the slave end of a pty where nothing
answers. It must reset the network, wait for the boot-ups, give up after
the boot timeout naming every missing node (stderr and the summary's
io_status), and never send a PDO: no RPDO of the drive at all (so no
controlword 0x0F, no target velocity), only the SLCAN set-up lines and NMT
commands. The frames are parsed from the pty by hand (SLCAN 't' lines)."""
import os
import pathlib
import pty
import select
import time
import tty

import pytest
import yaml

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
# End to end: the runtime against the python-canopen emulators and the plant (svsdp.canopen: the
# drive, the encoder, the I/O module, cosim.PlantCoupling) on an SLCAN pty pair, the rig in a
# process of its own (svsdp.canopen.rigproc.RigProcess: python-can's slcan interface, SCHED_FIFO
# RIG_PRIORITY, above the runtime's cycle, which it only answers). The plant steps one cycle period
# per SYNC (lock-step: plant time = the runtime's SYNC count) and the TPDOs of the new state go out
# at once.
#
# The cycle: 10 ms with a SYNC every cycle (tests/data/canopen-emulators.yaml). At 5 ms the rig
# answered 1.5 % of the SYNCs after the runtime's next read (69 of 4192 in a fig. 9 run, at
# SCHED_FIFO; 25 % without it and with the rig in the test's process), and one input held for a
# cycle at 0.125 m/s trips the 1 mm position cross-check (POSITION_FROZEN); at 10 ms most fig. 9 runs
# hold no input (docs/real-rig.md, the spread). The controller's limits are the shipped ones; set
# for the emulated bus: cycle.period 10 ms (shipped 1 ms), the SYNC every cycle (shipped every 2 x
# 1 ms), the heartbeat consumer time 0.35 s (shipped 0.25 s), io.input_timeout_periods 10 (shipped
# 3) and, for the program's ENABLE that comes while the network boots, io.enable_wait 10 s
# (shipped 0.5 s).

PERIOD_S = 0.010
RIG_PRIORITY = 90                  # above the runtime cycle (configs/runtime.yaml: 80): the rig only answers its SYNC
CANOPEN_YAML = pathlib.Path(__file__).parent / "data" / "canopen-emulators.yaml"
INPUT_TIMEOUT_PERIODS = 10         # shipped 3 (configs/runtime.yaml): a 40 ms stall of this shared VM made a fig. 9 run STALE_INPUT
EDITS = {"cycle.period": PERIOD_S, "io.input_timeout_periods": INPUT_TIMEOUT_PERIODS}
REACTION_MARGIN_S = 20 * PERIOD_S  # a noisy machine's delay on top of a detection time (as the SLCAN tests)
FIG9 = yaml.safe_load((pathlib.Path(__file__).parents[1] / "configs" / "scenarios" / "fig9-tracking.yaml").read_text())
X_FIG9_M, PA0_PA, PB0_PA = (float(FIG9["initial"][k]["value"]) for k in ("position", "pressure_a", "pressure_b"))
FIG9_LAST_TARGET_M = [s for s in FIG9["sequence"] if s.get("request") == "move"][-1]["target"]["value"]
X0_M, TARGET_M = 0.30, 0.35        # the fault tests' move; at rest with fig. 9's initial pressures (pA = alpha pB)
FIG9_ABS_MAX_M = 0.5e-3            # the criterion
FIG9_SIM_MATCH_M = 0.05e-3         # CANopen vs --io sim at the same cycle: 50 position counts
_NODES = yaml.safe_load(CANOPEN_YAML.read_text())["nodes"]
HB_CONSUMER_S = _NODES["position"]["heartbeat_consumer_time"]["value"]
SYNC_CYCLES = yaml.safe_load(CANOPEN_YAML.read_text())["bus"]["sync_period_cycles"]["value"]
TPDOS = (0x181, 0x182, 0x183)
EMCY_DRIVE = 0x081
HEARTBEAT_POSITION = 0x702


@pytest.fixture
def emulated(tmp_path):
    """make(start_nodes=..., **start_runtime kwargs) -> (rig, runtime), both closed at the end."""
    pytest.importorskip("canopen")
    from svsdp.canopen.rigproc import RigProcess

    made = []

    def make(x0_m=X0_M, start_nodes=("drive", "position", "io"), args=(), edits=None, **kwargs):
        rig = RigProcess(x0_m, pA0_Pa=PA0_PA, pB0_Pa=PB0_PA, period_s=PERIOD_S, start_nodes=start_nodes,
                         sched_priority=RIG_PRIORITY)
        made.append(rig)
        rt = start_runtime(tmp_path / f"rt{len(made)}", f"canopen:slcan:{rig.runtime_pty}",
                           args=["--canopen", CANOPEN_YAML, *args], edits={**EDITS, **(edits or {})},
                           timeout_s=30.0, **kwargs)
        made.append(rt)
        return rig, rt

    yield make
    for thing in reversed(made):
        thing.close()


def frames_of(rig):
    from svsdp.canopen.ptybus import slcan_frames
    log, answer_s, syncs = rig.log()
    return slcan_frames(log, "rt"), slcan_frames(log, "peer"), log, answer_s, syncs


def controlwords(frames):
    """(time, controlword, target velocity) of the drive's RPDO."""
    return [(t, int.from_bytes(d[0:2], "little"), int.from_bytes(d[2:6], "little", signed=True))
            for t, i, d in frames if i == DRIVE_RPDO]


def is_safe(cw, v):
    """The drive's RPDO asks for no operation and no speed (docs/safety.md STOP 0)."""
    return cw & 0x0F != 0x0F and v == 0


def reaction(sent, t_effect):
    """The first safe drive RPDO after ``t_effect`` (time.monotonic()): its time after t_effect in s;
    checks that every later RPDO is safe too and the valve setpoints 0 (supervisor.safe_valve_*_cmd)."""
    after = [(t, cw, v) for t, cw, v in controlwords(sent) if t > t_effect]
    t_safe = next(t for t, cw, v in after if is_safe(cw, v))
    assert all(is_safe(cw, v) for t, cw, v in after if t >= t_safe)
    valves = [d for t, i, d in sent if i == IO_RPDO and t >= t_safe]
    assert valves and all(d == bytes(4) for d in valves)
    return t_safe - t_effect


def enable_ready(rt):
    rt.client.wait_for(lambda s: s.stale_inputs == "", 20.0)
    rt.client.send_command("ENABLE")
    status = rt.client.wait_for(lambda s: s.state_name in ("READY", "FAULT"), 20.0)
    assert status.state_name == "READY", status.fault_reasons


def moving(rt):
    """MOVE_TO TARGET_M, and 0.2 s into it (accelerating at a_max 0.5 m/s^2)."""
    rt.client.send_command("MOVE_TO", TARGET_M)
    rt.client.wait_for(lambda s: s.state_name == "TRACKING", 5.0)
    time.sleep(0.2)


FIG9_ATTEMPTS = 3


def fig9_over_canopen(directory):
    """One fig. 9 run over CANopen: (summary, x_end_m, sent, received, late answers, SYNCs, answer_s)."""
    from svsdp.canopen.ptybus import late_answers
    from svsdp.canopen.rigproc import RigProcess

    with RigProcess(X_FIG9_M, pA0_Pa=PA0_PA, pB0_Pa=PB0_PA, period_s=PERIOD_S, sched_priority=RIG_PRIORITY) as rig:
        rt = start_runtime(directory, f"canopen:slcan:{rig.runtime_pty}", args=["--canopen", CANOPEN_YAML,
                           "--autostart"], duration_s=FIG9["duration"]["value"] + 2.0,
                           edits={**EDITS, "io.enable_wait": 10.0}, timeout_s=30.0)
        try:
            rt.wait(60.0)
            summary = rt.summary()
        finally:
            rt.close()
        x_end_m = rig.get("position", "x_m")
        state = rig.get("drive", "state")
        sent, received, log, answer_s, syncs = frames_of(rig)
    return summary, x_end_m, state, sent, received, late_answers(log, TPDOS), syncs, answer_s


def test_fig9_over_canopen_boots_in_order_tracks_as_the_simulated_path_and_disables_in_order(tmp_path):
    """The fig. 9 program (--autostart) over CANopen against the same program and cycle through --io
    sim: max tracking error at most FIG9_ABS_MAX_M and within FIG9_SIM_MATCH_M of the simulated path's
    (the CANopen path adds the bus's quantization: 1 um, 1250 Pa, 0.001 rpm, and the drive emulator's
    speed model). The lock-step holds only while every answer comes before the runtime's next cycle and
    the runtime skips no cycle: a run that misses the criterion when the machine broke that premise
    (the summary's held_input_cycles: a cycle without the TPDO of the SYNC before, or skipped_cycles)
    is tried again, at most FIG9_ATTEMPTS times; a miss without such a stall fails at once, and when
    the stalls broke every attempt the test is skipped with their figures (the machine decided it)."""
    pytest.importorskip("canopen")
    sim = start_runtime(tmp_path / "sim", "sim", duration_s=FIG9["duration"]["value"], autostart=True,
                        edits={"cycle.period": PERIOD_S})
    try:
        stalls = []                                        # the attempts whose lock-step the machine broke
        for attempt in range(1, FIG9_ATTEMPTS + 1):
            summary, x_end_m, drive_state, sent, received, late, syncs, answer_s = fig9_over_canopen(
                tmp_path / f"co{attempt}")
            if attempt == 1:
                assert sim.wait(60.0) == 0
                ref = sim.summary()
            err_m, ref_m = summary["max_abs_tracking_error_m"], ref["max_abs_tracking_error_m"]
            print(f"canopen fig9 at {PERIOD_S * 1e3:.0f} ms, attempt {attempt}: max tracking error "
                  f"{err_m * 1e3:.4f} mm (--io sim {ref_m * 1e3:.4f} mm), x_end {x_end_m * 1e3:.3f} mm, faults "
                  f"{summary['fault_reasons']}, held input cycles {summary['held_input_cycles']} (late in the "
                  f"relay log {late}) of {syncs} SYNCs, skipped cycles "
                  f"{summary['skipped_cycles']}, rig answer p50 {sorted(answer_s)[len(answer_s) // 2] * 1e3:.2f} ms "
                  f"max {max(answer_s) * 1e3:.2f} ms")
            met = (summary["fault_reasons"] == [] and summary["state_at_stop"] == "READY"
                   and err_m <= FIG9_ABS_MAX_M and abs(err_m - ref_m) <= FIG9_SIM_MATCH_M)
            assert late <= summary["held_input_cycles"]          # a late answer is a held input
            if met or (summary["held_input_cycles"] == 0 and summary["skipped_cycles"] == 0):
                break
            stalls.append(f"attempt {attempt}: {summary['held_input_cycles']} held input cycles, "
                          f"{summary['skipped_cycles']} skipped, faults {summary['fault_reasons']}")
    finally:
        sim.close()
    if not met and len(stalls) == FIG9_ATTEMPTS:
        # the premise (every answer before the next cycle) broke in every attempt: the machine, not the
        # code under test, decided them; a miss with the premise kept fails below
        pytest.skip("the machine stalled the Python rig in every attempt: " + "; ".join(stalls))
    assert ref["fault_reasons"] == [] and ref["state_at_stop"] == "READY"
    assert summary["fault_reasons"] == [] and summary["state_at_stop"] == "READY", summary["io_status"]
    assert summary["final_state"] == "DISABLED"
    assert abs(x_end_m - FIG9_LAST_TARGET_M) < FIG9_ABS_MAX_M                       # the program ran to its end
    assert err_m <= FIG9_ABS_MAX_M
    assert abs(err_m - ref_m) <= FIG9_SIM_MATCH_M

    start = next(t for t, i, d in sent if i == 0 and d == bytes([0x01, 0x00]))       # NMT start, all nodes
    reset = next(t for t, i, d in sent if i == 0 and d == bytes([0x82, 0x00]))
    assert reset < start
    for node_id in (1, 2, 3):                                                        # every boot-up seen first
        assert any(i == 0x700 + node_id and d == b"\x00" and reset < t < start for t, i, d in received)
    cws = controlwords(sent)
    first_enable = next(t for t, cw, v in cws if cw & 0x0F == 0x0F)
    for node_id in (1, 2, 3):                                                        # operational before it
        assert any(i == 0x700 + node_id and d == b"\x05" and start < t < first_enable for t, i, d in received)
    for tpdo in TPDOS:                                                               # every input arrived
        assert any(i == tpdo and start < t < first_enable for t, i, d in received)
    assert all(v == 0 for t, cw, v in cws if t < first_enable)                       # no speed before it
    order = [cw for t, cw, v in cws if t < first_enable]
    assert 0x06 in order and 0x07 in order and order.index(0x06) < order.index(0x07)  # 2 shutdown, 3 switch on
    last_enable = max(t for t, cw, v in cws if cw == 0x0F)
    after = [(cw, v) for t, cw, v in cws if t > last_enable]
    assert after and after[0] == (0x07, 0)                                           # 5 disable operation ...
    assert any(cw == 0x06 for cw, v in after) and all(v == 0 for cw, v in after)     # ... then 8 shutdown
    assert drive_state == "READY TO SWITCH ON"


def test_missing_node_at_boot_is_named_and_nothing_is_enabled(emulated):
    """The I/O module never boots: after the boot timeout (2 s, RT_CO_BOOT_TIMEOUT_S) the start-up
    fails naming it; no NMT start, no PDO, an ENABLE is refused."""
    rig, rt = emulated(start_nodes=("drive", "position"))
    deadline = time.monotonic() + 10.0
    while "phase failed" not in rt.stderr and time.monotonic() < deadline:
        time.sleep(0.01)
    t_failed = time.monotonic()
    rt.client.send_command("ENABLE")
    time.sleep(1.0)                                          # past io.enable_wait 0.5 s
    assert rt.stop() == 0
    summary = rt.summary()
    sent, received, *_ = frames_of(rig)
    reset = next(t for t, i, d in sent if i == 0 and d == bytes([0x82, 0x00]))
    detected_s = t_failed - reset
    print(f"canopen missing node: failed {detected_s:.3f} s after the reset communication (boot timeout 2.0 s)")
    assert "phase failed; no boot-up within 2.0 s: missing io (node 3)" in summary["io_status"]
    assert "drive (node 1)" not in summary["io_status"] and "io (node 3)" in rt.stderr
    assert 1.95 <= detected_s <= 2.0 + 0.1 + REACTION_MARGIN_S   # the relay's delay of the reset; the 100 ms status tick
    assert not any(i == 0 and d[0] == 0x01 for t, i, d in sent)                     # never started
    assert not any(i in (DRIVE_RPDO, IO_RPDO) for t, i, d in sent)                  # no controlword, no valve
    assert summary["commands_rejected"] >= 1 and "INPUTS_NOT_READY" in summary["command_rejections"]
    assert summary["final_state"] == "DISABLED"


def test_encoder_heartbeat_loss_faults_naming_it_after_the_consumer_time(emulated):
    """The encoder's heartbeat stops, its PDO goes on: STALE_INPUT once the last heartbeat is older
    than the consumer time, the node named, safe outputs."""
    rig, rt = emulated()
    enable_ready(rt)
    rig.call("position:node.nmt.stop_heartbeat")
    status = rt.client.wait_for(lambda s: s.state_name == "FAULT", 5.0)
    assert "STALE_INPUT" in status.fault_reasons.split(","), status.fault_reasons
    time.sleep(0.3)
    rt.stop()
    summary = rt.summary()
    sent, received, *_ = frames_of(rig)
    t_hb = max(t for t, i, d in received if i == HEARTBEAT_POSITION)
    react_s = reaction(sent, t_hb)
    print(f"canopen heartbeat loss: safe {react_s * 1e3:.1f} ms after the last heartbeat "
          f"(consumer time {HB_CONSUMER_S * 1e3:.0f} ms)")
    assert HB_CONSUMER_S - PERIOD_S <= react_s <= HB_CONSUMER_S + REACTION_MARGIN_S
    assert any(i == 0x182 and t > t_hb + HB_CONSUMER_S for t, i, d in received)      # the PDO went on
    assert "heartbeat lost or not operational: position (node 2)" in summary["io_status"]
    assert "position (node 2)" in rt.stderr


def test_position_pdo_that_stops_faults_stale_input_after_the_input_timeout(emulated):
    """The encoder's TPDO stops, its heartbeat goes on: STALE_INPUT (POSITION) once the last position is
    older than (io.input_timeout_periods + sync_period_cycles) periods; no heartbeat fault."""
    rig, rt = emulated()
    enable_ready(rt)
    rig.call("position:silence_tpdos")
    status = rt.client.wait_for(lambda s: s.state_name == "FAULT", 5.0)
    assert "STALE_INPUT" in status.fault_reasons.split(",") and "POSITION" in status.stale_inputs, status
    time.sleep(0.3)
    rt.stop()
    summary = rt.summary()
    sent, received, *_ = frames_of(rig)
    t_last = max(t for t, i, d in received if i == 0x182)
    react_s = reaction(sent, t_last)
    timeout_s = (INPUT_TIMEOUT_PERIODS + SYNC_CYCLES) * PERIOD_S
    print(f"canopen position PDO stops: safe {react_s * 1e3:.1f} ms after the last position TPDO "
          f"(input timeout {timeout_s * 1e3:.0f} ms)")
    assert timeout_s - PERIOD_S <= react_s <= timeout_s + REACTION_MARGIN_S
    assert any(i == HEARTBEAT_POSITION and t > t_last + 0.2 for t, i, d in received)  # the heartbeat went on
    assert "heartbeat lost" not in summary["io_status"]
    assert "TPDO timed out (heartbeat fine): position (node 2)" in summary["io_status"], summary["io_status"]


def test_drive_emcy_during_a_move_faults_and_is_reset_only_on_reset_fault(emulated):
    """An EMCY 0x2310 (over-current) of the drive while it moves: DRIVE_FAULT, safe outputs within the
    margin of the EMCY's arrival; the drive stays in FAULT until RESET_FAULT sends the rising edge of
    bit 7 (15 fault reset)."""
    rig, rt = emulated()
    enable_ready(rt)
    moving(rt)
    rig.call("drive:inject_fault", 0x2310)               # EMCY, fault reaction active, fault
    status = rt.client.wait_for(lambda s: s.state_name == "FAULT", 5.0)
    assert "DRIVE_FAULT" in status.fault_reasons.split(","), status.fault_reasons
    time.sleep(1.0)
    assert rig.get("drive", "state") == "FAULT"          # no fault reset without the operator's RESET_FAULT
    sent, received, *_ = frames_of(rig)
    t_emcy = next(t for t, i, d in received if i == EMCY_DRIVE and d[:2] == bytes([0x10, 0x23]))
    t_cmd, cw, v = [c for c in controlwords(sent) if c[0] < t_emcy][-1]
    assert cw == 0x0F and abs(v) * 1.0471975511965976e-04 > 10.0                     # moving: > 10 rad/s
    react_s = reaction(sent, t_emcy)
    print(f"canopen drive EMCY during a move: safe {react_s * 1e3:.1f} ms after the EMCY")
    assert react_s <= REACTION_MARGIN_S
    assert all(cw == 0 and v == 0 for t, cw, v in controlwords(sent) if t > t_emcy + REACTION_MARGIN_S)
    t_reset = time.monotonic()
    rt.client.send_command("RESET_FAULT")
    deadline = time.monotonic() + 5.0
    while rig.get("drive", "state") == "FAULT" and time.monotonic() < deadline:
        time.sleep(0.05)
    assert rig.get("drive", "state") != "FAULT"          # 15 fault reset: the rising edge of bit 7
    sent, *_ = frames_of(rig)
    cws = controlwords(sent)
    k = next(k for k, (t, cw, v) in enumerate(cws) if t > t_reset and cw == 0x80)
    assert cws[k - 1][1] & 0x80 == 0                    # a rising edge
    time.sleep(0.3)
    rt.client.send_command("RESET_FAULT")                # the controller's own latch, now the drive is clear
    rt.client.wait_for(lambda s: s.state_name == "DISABLED", 5.0)
    rt.stop()
    summary = rt.summary()
    assert "emcy 1 (last node 1 code 0x2310)" in summary["io_status"], summary["io_status"]


def test_drive_dropping_out_of_operation_enabled_faults_and_is_not_re_enabled(emulated):
    """The drive leaves OPERATION ENABLED by itself during a move (its power stage lost, no fault, no
    EMCY): DRIVE_NOT_READY, safe outputs within the margin of the statusword's arrival, and the
    runtime never asks for enable operation again."""
    rig, rt = emulated()
    enable_ready(rt)
    moving(rt)
    rig.call("drive:drop_out")
    status = rt.client.wait_for(lambda s: s.state_name == "FAULT", 5.0)
    assert "DRIVE_NOT_READY" in status.fault_reasons.split(","), status.fault_reasons
    time.sleep(0.5)
    rt.stop()
    sent, received, *_ = frames_of(rig)
    enabled = [t for t, i, d in received if i == 0x181 and int.from_bytes(d[:2], "little") & 0x6F == 0x27]
    t_drop = next(t for t, i, d in received if i == 0x181 and t > enabled[0]
                  and int.from_bytes(d[:2], "little") & 0x6F != 0x27)
    react_s = reaction(sent, t_drop)
    print(f"canopen drive drop-out: safe {react_s * 1e3:.1f} ms after the statusword left operation enabled")
    assert react_s <= REACTION_MARGIN_S
    assert not any(cw & 0x0F == 0x0F for t, cw, v in controlwords(sent) if t > t_drop + REACTION_MARGIN_S)
    assert rig.get("drive", "state") != "OPERATION ENABLED"
