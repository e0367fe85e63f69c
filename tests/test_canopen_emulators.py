"""The CANopen device emulators (harness/svsdp/canopen/) against
python-canopen's own master side: BaseNode402 drives the CiA 402 drive
through its power state machine, RemoteNode PDO maps decode the encoder's
and the I/O module's PDOs from the same EDS files. One in-process bus per
test (python-can's virtual interface), SYNC at 20 ms, generous timeouts."""
import configparser
import logging
import math
import time
import uuid

import pytest

canopen = pytest.importorskip("canopen")
from canopen.profiles.p402 import BaseNode402  # noqa: E402

from svsdp.canopen import analog_io, drive as drive_mod, position  # noqa: E402
from svsdp.canopen.node import eds_path  # noqa: E402

SYNC_S = 0.02
DRIVE_ID, POSITION_ID, IO_ID = 5, 6, 7


def wait_until(predicate, timeout_s=2.0, step_s=0.01):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(step_s)
    return predicate()


@pytest.fixture
def networks():
    """(master, emulator): two canopen.Networks on one virtual CAN channel."""
    channel = f"svsdp-{uuid.uuid4().hex}"
    master, emulated = canopen.Network(), canopen.Network()
    master.connect(interface="virtual", channel=channel)
    emulated.connect(interface="virtual", channel=channel)
    yield master, emulated
    master.sync.stop()
    master.disconnect()
    emulated.disconnect()


@pytest.mark.parametrize("name, profile, io_bits", [("drive-cia402.eds", 402, 0x0002),
                                                    ("position-cia406.eds", 406, 0x0008),
                                                    ("analog-io-cia401.eds", 401, 0x000C)])
def test_eds_loads_without_warnings_with_the_mandatory_objects(name, profile, io_bits, caplog):
    path = eds_path(name)
    with caplog.at_level(logging.WARNING, logger="canopen"):
        od = canopen.import_od(str(path), 3)
    assert [r.getMessage() for r in caplog.records] == []
    for index in (0x1000, 0x1001, 0x1018):
        assert index in od
    assert od[0x1000].default & 0xFFFF == profile
    assert od[0x1000].default >> 16 == io_bits
    assert od[0x1018][0].default == 4
    eds = configparser.RawConfigParser(inline_comment_prefixes=(";",))
    eds.read(path)
    listed = {int(eds["MandatoryObjects"][k], 0) for k in eds["MandatoryObjects"] if k != "supportedobjects"}
    assert listed == {0x1000, 0x1001, 0x1018}
    for section in ("OptionalObjects", "ManufacturerObjects"):   # every object listed exists
        for key in eds[section]:
            if key != "supportedobjects":
                assert int(eds[section][key], 0) in od


def start_drive_master(master, emulated):
    """The drive emulator booted, BaseNode402 on the master side with its PDOs
    read and saved back over SDO (TPDO2 remapped: mode display first, every
    second SYNC), RPDO1 sent every SYNC, the node OPERATIONAL."""
    node = BaseNode402(DRIVE_ID, str(eds_path("drive-cia402.eds")))
    master.add_node(node)
    frames = []
    master.subscribe(0x700 + DRIVE_ID, lambda can_id, data, ts: frames.append(bytes(data)))
    drv = drive_mod.Drive(emulated, DRIVE_ID)
    drv.start()
    assert node.nmt.wait_for_heartbeat(timeout=2.0) == "PRE-OPERATIONAL"
    assert frames[0] == b"\x00"                      # the boot-up message came first
    node.tpdo.read()
    node.rpdo.read()
    node.tpdo[2].clear()
    node.tpdo[2].add_variable(0x6061)
    node.tpdo[2].add_variable(0x6077)
    node.tpdo[2].trans_type = 2
    node.tpdo.save()
    node.rpdo.save()
    node.setup_402_state_machine(read_pdos=False)
    node.rpdo[1].start(SYNC_S)
    master.sync.start(SYNC_S)
    assert node.tpdo[1].wait_for_reception(timeout=0.5) is None   # no PDOs before OPERATIONAL
    node.nmt.state = "OPERATIONAL"
    assert node.tpdo[1].wait_for_reception(timeout=1.0) is not None
    assert node.nmt.wait_for_heartbeat(timeout=2.0) == "OPERATIONAL"
    return node, drv


def test_base_node402_drives_the_drive_through_its_state_machine(networks):
    master, emulated = networks
    node, drv = start_drive_master(master, emulated)
    try:
        assert wait_until(lambda: node.state == "SWITCH ON DISABLED")
        node.op_mode = "CYCLIC SYNCHRONOUS VELOCITY"
        assert node.op_mode == "CYCLIC SYNCHRONOUS VELOCITY"
        assert node.tpdo_values[0x6061] == 9           # from the remapped TPDO2
        with pytest.raises(TypeError):                  # 0x6502: pv and csv only
            node.op_mode = "PROFILED POSITION"

        # a target while disabled moves nothing
        target = 100.0                                  # rad/s
        node.rpdo[1]["Target velocity"].raw = round(target / drive_mod.VELOCITY_UNIT_RADPS)
        assert wait_until(lambda: abs(drv.target_velocity_radps - target) < 1e-3)
        time.sleep(0.2)
        assert drv.velocity_actual_radps == 0.0 and node.tpdo_values[0x606C] == 0

        node.state = "OPERATION ENABLED"
        assert node.state == "OPERATION ENABLED"
        history = drv.state_history
        i = history.index("SWITCH ON DISABLED")
        assert history[i:i + 4] == ["SWITCH ON DISABLED", "READY TO SWITCH ON", "SWITCHED ON",
                                    "OPERATION ENABLED"]
        assert node.rpdo[1]["Target velocity"].raw == 954930      # 100 rad/s = 954.930 rpm in 0.001 rpm
        # the emulated speed loop settles on the target (wait for it: a loaded machine slows its updates)
        assert wait_until(lambda: abs(node.tpdo_values[0x606C] - 954930) <= 5, timeout_s=10.0), \
            node.tpdo_values[0x606C]
        assert node.statusword & drive_mod.SW_TARGET_REACHED
        node.rpdo[1]["Target velocity"].raw = round(-50.0 / drive_mod.VELOCITY_UNIT_RADPS)
        assert wait_until(lambda: abs(drv.velocity_actual_radps + 50.0) < 0.5)

        # the torque actual: the load torque from a plant, per mille of 28 N m
        drv.set_load_torque(14.0)
        assert wait_until(lambda: node.tpdo_values[0x6077] == 500)

        node.state = "SWITCH ON DISABLED"
        assert drv.state == "SWITCH ON DISABLED" and not drv.enabled
        assert wait_until(lambda: abs(drv.velocity_actual_radps) < 5.0)   # coasting down, no torque
        assert wait_until(lambda: node.tpdo_values[0x6077] == 0)

        # a fault: EMCY with the code at the master, FAULT, then fault reset
        node.state = "OPERATION ENABLED"
        node.emcy.reset()
        drv.inject_fault(0x2310)
        emcy = node.emcy.wait(0x2310, timeout=2.0)
        assert emcy is not None and emcy.code == 0x2310 and emcy.register & 0x01
        assert wait_until(lambda: node.state == "FAULT")
        assert "FAULT REACTION ACTIVE" in drv.state_history
        assert node.sdo[0x603F].raw == 0x2310 and node.sdo[0x1001].raw & 0x01
        assert node.tpdo_values[0x606C] == 0            # stopped by the fault reaction
        node.state = "SWITCH ON DISABLED"              # fault reset: the rising edge of bit 7
        assert node.state == "SWITCH ON DISABLED"
        assert node.sdo[0x603F].raw == 0 and node.sdo[0x1001].raw == 0
        assert wait_until(lambda: node.emcy.active == [])   # the EMCY "error reset" arrived
        node.state = "OPERATION ENABLED"
        assert wait_until(lambda: abs(drv.velocity_actual_radps + 50.0) < 0.5)
    finally:
        node.rpdo[1].stop()
        drv.stop()


def test_a_fault_stays_until_the_reset_edge_and_reset_from_fault(networks):
    master, emulated = networks
    node, drv = start_drive_master(master, emulated)
    try:
        node.state = "OPERATION ENABLED"
        drv.inject_fault(0x4310, register=0x09)   # excess temperature, drive
        assert wait_until(lambda: node.state == "FAULT")
        node.controlword = 0x0006                  # shutdown does not leave FAULT
        time.sleep(0.2)
        assert node.state == "FAULT"
        node.reset_from_fault()                    # python-canopen's own reset, back to OPERATION ENABLED
        assert node.state == "OPERATION ENABLED"
    finally:
        node.rpdo[1].stop()
        drv.stop()


def test_quick_stop_and_profile_velocity(networks):
    master, emulated = networks
    node, drv = start_drive_master(master, emulated)
    try:
        node.state = "OPERATION ENABLED"
        node.rpdo[1]["Target velocity"].raw = round(200.0 / drive_mod.VELOCITY_UNIT_RADPS)
        assert wait_until(lambda: abs(drv.velocity_actual_radps - 200.0) < 0.5)
        # option code 2 (the default): ramp on 0x6085, then SWITCH ON DISABLED on its own
        node.controlword = 0x0002
        assert wait_until(lambda: drv.state == "SWITCH ON DISABLED")
        assert "QUICK STOP ACTIVE" in drv.state_history and drv.velocity_actual_radps == 0.0
        # option code 6: stay in QUICK STOP ACTIVE; enable operation returns (transition 16)
        node.sdo[0x605A].raw = 6
        node.state = "OPERATION ENABLED"
        assert wait_until(lambda: abs(drv.velocity_actual_radps - 200.0) < 0.5)
        node.state = "QUICK STOP ACTIVE"
        assert wait_until(lambda: drv.velocity_actual_radps == 0.0)
        time.sleep(0.1)
        assert node.state == "QUICK STOP ACTIVE"
        node.state = "OPERATION ENABLED"
        assert node.state == "OPERATION ENABLED"
        assert wait_until(lambda: abs(drv.velocity_actual_radps - 200.0) < 0.5)

        # profile velocity: the target through 0x6084 (down) and 0x6083 (up), rpm/s
        node.rpdo[1]["Target velocity"].raw = 0
        assert wait_until(lambda: drv.velocity_actual_radps == 0.0)
        node.op_mode = "PROFILED VELOCITY"
        assert node.op_mode == "PROFILED VELOCITY"
        node.sdo[0x6083].raw = 1000                   # 104.7 rad/s^2
        node.rpdo[1]["Target velocity"].raw = round(100.0 / drive_mod.VELOCITY_UNIT_RADPS)
        t0 = time.monotonic()
        assert wait_until(lambda: drv.velocity_actual_radps > 20.0)
        t20 = time.monotonic() - t0
        assert wait_until(lambda: abs(drv.velocity_actual_radps - 100.0) < 0.5, timeout_s=3.0)
        t100 = time.monotonic() - t0
        rate = 80.0 / (t100 - t20)
        assert 0.6 * 1000 * drive_mod.RPM_RADPS < rate < 1.5 * 1000 * drive_mod.RPM_RADPS
    finally:
        node.rpdo[1].stop()
        drv.stop()


def test_drive_dynamics_from_plant_yaml():
    dyn = drive_mod.DriveDynamics.from_plant_yaml()
    assert dyn.acceleration_limit_radps2 == pytest.approx(9948.0)
    assert dyn.time_constant_s == pytest.approx(2 * 0.5 / 753.98)
    w = dyn.step(0.0, 100.0, 0.005)                   # acceleration-limited
    assert w == pytest.approx(9948.0 * 0.005)
    assert dyn.step(0.0, 1000.0, 1.0) == pytest.approx(314.2)   # speed limit


def remote(master, node_id, eds):
    node = canopen.RemoteNode(node_id, str(eds_path(eds)))
    master.add_node(node)
    return node


def test_encoder_tpdo_carries_the_position_in_micrometres(networks):
    master, emulated = networks
    node = remote(master, POSITION_ID, "position-cia406.eds")
    enc = position.PositionSensor(emulated, POSITION_ID)
    enc.start()
    try:
        assert node.nmt.wait_for_heartbeat(timeout=2.0) == "PRE-OPERATIONAL"
        assert node.sdo[0x6005][1].raw == 1000        # nm a count
        node.tpdo.read()
        master.sync.start(SYNC_S)
        node.nmt.state = "OPERATIONAL"
        for x_m in (0.123456, 0.7, 0.0):
            enc.set_position(x_m)
            node.tpdo[1].wait_for_reception(timeout=1.0)
            assert node.tpdo[1].wait_for_reception(timeout=1.0) is not None
            counts = node.tpdo[1]["Position value"].raw
            assert counts == round(x_m / position.POSITION_UNIT_M)
            assert counts * position.POSITION_UNIT_M == pytest.approx(x_m, abs=1e-6)
    finally:
        enc.stop()


def test_io_module_tpdo_carries_the_pressures_and_rpdo_sets_the_valves(networks):
    master, emulated = networks
    node = remote(master, IO_ID, "analog-io-cia401.eds")
    io = analog_io.AnalogIO(emulated, IO_ID)
    io.start()
    try:
        assert node.nmt.wait_for_heartbeat(timeout=2.0) == "PRE-OPERATIONAL"
        node.tpdo.read()
        node.rpdo.read()
        master.sync.start(SYNC_S)
        node.nmt.state = "OPERATIONAL"
        io.set_pressures(100e5, 250e5)
        node.tpdo[1].wait_for_reception(timeout=1.0)
        assert node.tpdo[1].wait_for_reception(timeout=1.0) is not None
        a, b = node.tpdo[1][0].raw, node.tpdo[1][1].raw
        assert (a, b) == (8000, 20000)                 # 1250 Pa a count
        assert a * analog_io.PRESSURE_UNIT_PA == pytest.approx(100e5)
        io.set_wire_break("B")
        assert wait_until(lambda: node.tpdo[1][1].raw == -8000)

        # the valve setpoints from RPDO1 (synchronous: applied at the next SYNC)
        node.rpdo[1][0].raw = 16000
        node.rpdo[1][1].raw = -100                      # below 0 V: clamped to closed
        node.rpdo[1].start(SYNC_S)
        assert wait_until(lambda: io.valve_commands == (0.5, 0.0))
        node.rpdo[1][1].raw = 32000
        assert wait_until(lambda: io.valve_commands == (0.5, 1.0))
        node.rpdo[1].stop()

        # a master remaps TPDO1 over SDO: pressure B alone, every second SYNC
        io.set_wire_break("B", False)
        node.nmt.state = "PRE-OPERATIONAL"
        node.tpdo[1].clear()
        node.tpdo[1].add_variable(0x6401, 2)
        node.tpdo[1].trans_type = 2
        node.tpdo.save()
        node.nmt.state = "OPERATIONAL"
        assert wait_until(lambda: node.tpdo[1].wait_for_reception(0.5) is not None and len(node.tpdo[1].data) == 2)
        assert node.tpdo[1][0].raw == 20000
        stamps = []
        for _ in range(4):
            stamps.append(node.tpdo[1].wait_for_reception(timeout=1.0))
        periods = [t1 - t0 for t0, t1 in zip(stamps, stamps[1:])]
        assert all(1.5 * SYNC_S < p < 3.0 * SYNC_S for p in periods), periods
    finally:
        io.stop()


def test_free_running_without_sync(networks):
    """started with a period, an event-driven TPDO goes out on change without a SYNC."""
    master, emulated = networks
    node = remote(master, POSITION_ID, "position-cia406.eds")
    enc = position.PositionSensor(emulated, POSITION_ID)
    enc.start(period_s=0.01)
    try:
        assert node.nmt.wait_for_heartbeat(timeout=2.0) == "PRE-OPERATIONAL"
        node.tpdo.read()
        node.tpdo[1].trans_type = 255
        node.tpdo.save()
        node.nmt.state = "OPERATIONAL"
        enc.set_position(0.25)
        assert wait_until(lambda: node.tpdo[1].is_received and node.tpdo[1]["Position value"].raw == 250000)
        assert not math.isnan(enc.x_m)
    finally:
        enc.stop()


def test_demo_rig_with_the_plant(capsys):
    """python -m svsdp.canopen.demo: python-canopen as the master of the three
    emulators around the simulated plant; the encoder's PDO shows the rod
    extending at +40 rad/s and retracting at -40 rad/s."""
    from svsdp.canopen import demo
    assert demo.main(["--channel", f"svsdp-{uuid.uuid4().hex}"]) == 0
    out = capsys.readouterr().out
    assert "drive: OPERATION ENABLED" in out and out.rstrip().endswith("drive: SWITCH ON DISABLED")
    rows = [line.split() for line in out.splitlines() if line[:1] == " " and line.split()[0][0].isdigit()]
    fwd = [(float(r[3]), float(r[2])) for r in rows if float(r[1]) == 40.0]
    back = [(float(r[3]), float(r[2])) for r in rows if float(r[1]) == -40.0]
    assert len(fwd) >= 2 and len(back) >= 2
    assert all(abs(w - 40.0) < 1.0 for _, w in fwd[1:]) and all(abs(w + 40.0) < 1.0 for _, w in back[1:])
    assert fwd[-1][0] > fwd[0][0] + 5.0            # mm: extending (P1 into A)
    assert back[-1][0] < back[0][0] - 5.0          # retracting


def test_demo_serves_the_emulators_alone():
    from svsdp.canopen import demo
    assert demo.main(["--serve", "--duration", "0.3", "--no-plant", "--channel", f"svsdp-{uuid.uuid4().hex}"]) == 0


def test_heartbeat_time_and_nmt_reset(networks):
    """0x1017 written over SDO sets the heartbeat period; reset node sends the
    boot-up again and restores the EDS defaults (heartbeat, preset)."""
    master, emulated = networks
    node = remote(master, POSITION_ID, "position-cia406.eds")
    frames = []
    master.subscribe(0x700 + POSITION_ID, lambda can_id, data, ts: frames.append((ts, bytes(data))))
    enc = position.PositionSensor(emulated, POSITION_ID)
    enc.start()
    try:
        assert node.nmt.wait_for_heartbeat(timeout=2.0) == "PRE-OPERATIONAL"
        node.sdo[0x1017].raw = 40
        node.sdo[0x6010].raw = 1000
        time.sleep(0.1)
        n0 = len(frames)
        time.sleep(0.6)
        beats = [ts for ts, data in frames[n0:]]
        periods = [b - a for a, b in zip(beats, beats[1:])]
        assert len(periods) >= 8 and 0.025 < sum(periods) / len(periods) < 0.06, periods
        enc.set_position(0.01)
        assert node.sdo[0x6004].raw == 10000 + 1000          # the preset added
        n1 = len(frames)
        node.nmt.state = "RESET"
        assert wait_until(lambda: (None, b"\x00") in [(None, d) for _, d in frames[n1:]])
        assert node.nmt.wait_for_heartbeat(timeout=2.0) == "PRE-OPERATIONAL"
        assert node.sdo[0x1017].raw == 100 and node.sdo[0x6010].raw == 0
        assert wait_until(lambda: node.sdo[0x6004].raw == 10000)
    finally:
        enc.stop()


def test_controlword_over_sdo_when_rpdo1_is_disabled(networks):
    """A master that disables RPDO1: BaseNode402 falls back to SDO for the
    controlword; the state machine and the fault reset edge still work."""
    master, emulated = networks
    node = BaseNode402(DRIVE_ID, str(eds_path("drive-cia402.eds")))
    master.add_node(node)
    drv = drive_mod.Drive(emulated, DRIVE_ID)
    drv.start()
    try:
        assert node.nmt.wait_for_heartbeat(timeout=2.0) == "PRE-OPERATIONAL"
        node.tpdo.read()
        node.rpdo.read()
        node.rpdo[1].enabled = False
        node.rpdo.save()
        node.setup_402_state_machine(read_pdos=False)
        assert 0x6040 not in node.rpdo_pointers
        master.sync.start(SYNC_S)
        node.nmt.state = "OPERATIONAL"
        node.state = "OPERATION ENABLED"
        node.sdo[0x60FF].raw = round(30.0 / drive_mod.VELOCITY_UNIT_RADPS)
        assert wait_until(lambda: abs(drv.velocity_actual_radps - 30.0) < 0.5)
        drv.inject_fault(0x7500)                                   # communication
        assert node.emcy.wait(0x7500, timeout=2.0) is not None
        assert wait_until(lambda: node.state == "FAULT")
        node.sdo[0x6040].raw = 0x0000                              # two SDO writes between SYNCs:
        node.sdo[0x6040].raw = 0x0080                              # the rising edge is seen
        assert wait_until(lambda: node.state == "SWITCH ON DISABLED")
    finally:
        drv.stop()


def test_python_canopens_remapping_changes_what_the_tpdo_carries(networks):
    """PdoMap.save() (python-canopen's CiA 301 sequence) remaps the drive's
    TPDO1 to statusword + torque on another COB-ID: the emulator accepts it
    and packs the new layout."""
    master, emulated = networks
    node = remote(master, DRIVE_ID, "drive-cia402.eds")
    drv = drive_mod.Drive(emulated, DRIVE_ID)
    drv.start()
    try:
        assert node.nmt.wait_for_heartbeat(timeout=2.0) == "PRE-OPERATIONAL"
        node.tpdo.read()
        tpdo = node.tpdo[1]
        tpdo.clear()
        tpdo.add_variable(0x6041)
        tpdo.add_variable(0x6077)
        tpdo.cob_id, tpdo.trans_type, tpdo.enabled = 0x1A5, 1, True
        tpdo.save()
        assert drv.sdo_aborts == []
        assert [drv.get_raw(0x1A00, k) for k in range(0, 3)] == [2, 0x60410010, 0x60770010]
        master.sync.start(SYNC_S)
        node.nmt.state = "OPERATIONAL"
        assert tpdo.wait_for_reception(timeout=1.0) is not None
        assert len(tpdo.data) == 4
        assert tpdo["Statusword"].raw & 0x4F == 0x40                   # SWITCH ON DISABLED
    finally:
        drv.stop()


def test_remapping_out_of_cia301_order_is_refused_as_a_node_does(networks):
    """CiA 301's abort codes for what a node with dynamic mapping refuses; a
    node made with fixed_pdo_maps refuses every mapping write as read only."""
    master, emulated = networks
    node = remote(master, DRIVE_ID, "drive-cia402.eds")
    fixed = remote(master, IO_ID, "analog-io-cia401.eds")
    drv = drive_mod.Drive(emulated, DRIVE_ID)
    io = analog_io.AnalogIO(emulated, IO_ID, fixed_pdo_maps=True)
    drv.start()
    io.start()

    def refused(sdo, index, sub, value, size):
        with pytest.raises(canopen.SdoAbortedError) as e:
            sdo.download(index, sub, value.to_bytes(size, "little"))
        return e.value.code

    try:
        assert node.nmt.wait_for_heartbeat(timeout=2.0) == "PRE-OPERATIONAL"
        sdo = node.sdo
        assert refused(sdo, 0x1A00, 0, 0, 1) == 0x06010000            # TPDO1 valid: no mapping change
        assert refused(sdo, 0x1800, 1, 0x1A5, 4) == 0x06090030        # a valid PDO's COB-ID
        sdo.download(0x1800, 1, (0x80000181).to_bytes(4, "little"))  # not valid: now it may change
        assert refused(sdo, 0x1A00, 1, 0x60770010, 4) == 0x06010000   # entries only while sub 0 is 0
        sdo.download(0x1A00, 0, bytes([0]))
        assert refused(sdo, 0x1A00, 1, 0x10170010, 4) == 0x06040041   # 0x1017 is not mappable
        assert refused(sdo, 0x1A00, 1, 0x60770020, 4) == 0x06040041   # 0x6077 has 16 bits, not 32
        assert refused(sdo, 0x1A00, 1, 0x6FFF0010, 4) == 0x06020000   # no such object
        for k, entry in enumerate((0x606C0020, 0x606C0020, 0x60410010), start=1):
            sdo.download(0x1A00, k, entry.to_bytes(4, "little"))
        assert refused(sdo, 0x1A00, 0, 3, 1) == 0x06040042            # 80 bits
        sdo.download(0x1A00, 0, bytes([2]))
        assert [code for i, s, code in drv.sdo_aborts] == [0x06010000, 0x06090030, 0x06010000, 0x06040041,
                                                           0x06040041, 0x06020000, 0x06040042]
        assert fixed.nmt.wait_for_heartbeat(timeout=2.0) == "PRE-OPERATIONAL"
        fixed.sdo.download(0x1800, 1, (0x80000187).to_bytes(4, "little"))
        for sub in (0, 1):
            assert refused(fixed.sdo, 0x1A00, sub, 0, 1 if sub == 0 else 4) == 0x06010002
        assert io.get_raw(0x1A00, 0) == 2                              # the EDS default stays
    finally:
        drv.stop()
        io.stop()
