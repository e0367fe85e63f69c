"""The PDO configuration (and the device profile check) at start-up of
svsdp-runtime --io canopen:slcan:PTY
(runtime/src/rt_canopen_boot.c) against the python-canopen emulators
(harness/svsdp/canopen) over an SLCAN pty pair (svsdp.canopen.ptybus), no
plant: the nodes are only configured and started, nothing is enabled.

The references are independent of the runtime's C code:
- the emulators' object dictionaries after the start-up (what the SDO
  writes left there), compared with the YAML the runtime was given;
- python-canopen's own SDO client (a RemoteNode on the runtime's end of the
  pty pair once the runtime has exited) reading the PDO configuration with
  ``tpdo.read()`` / ``rpdo.read()``;
- the EDS defaults (canopen.import_od) for what a node with a fixed
  mapping keeps;
- the frames on the bus (SDO aborts of the node, RPDOs and SYNC of the
  runtime) parsed from the relay's log.

The emulators refuse remapping as a node with dynamic mapping does
(svsdp.canopen.node: the mapping only while the PDO is not valid and sub 0
is 0, mappable objects of their size): a start-up writing out of CiA 301's
order would be refused and fail (RT_CO_BOOT_SDO_FAILED) or read back."""
import copy
import pathlib

import pytest
import yaml

from svsdp.testing.runtime import start_runtime

canopen = pytest.importorskip("canopen")
from svsdp.canopen.analog_io import AnalogIO  # noqa: E402
from svsdp.canopen.drive import Drive  # noqa: E402
from svsdp.canopen.node import eds_path  # noqa: E402
from svsdp.canopen.position import PositionSensor  # noqa: E402
from svsdp.canopen.ptybus import PtyPair, slcan_frames  # noqa: E402

EMULATORS_YAML = pathlib.Path(__file__).parent / "data" / "canopen-emulators.yaml"
PERIOD_S = 0.005
RUN_S = 2.0          # boot and configuration (0.32 to 0.84 s from reset to start measured), then cycles
COB_ID_NOT_VALID = 0x80000000


def emulator_config() -> dict:
    return yaml.safe_load(EMULATORS_YAML.read_text())


def remapped_config() -> dict:
    """The emulators' set with every node's PDOs differing from the EDS
    defaults, so only a written configuration passes: the drive's torque
    moved into TPDO1 (64 bits), TPDO2 only the mode display, the I/O
    module's channels in the other order and its RPDO event-driven (255),
    the encoder on another COB-ID."""
    doc = emulator_config()
    drive, pos, io = (doc["nodes"][n] for n in ("drive", "position", "io"))
    drive["tpdo"] = [{"cob_id": 0x181, "map": [{"index": 0x6041, "subindex": 0, "bits": 16},
                                               {"index": 0x606C, "subindex": 0, "bits": 32},
                                               {"index": 0x6077, "subindex": 0, "bits": 16}]},
                     {"cob_id": 0x281, "map": [{"index": 0x6061, "subindex": 0, "bits": 8}]}]
    pos["tpdo"][0]["cob_id"] = 0x1A2
    io["tpdo"][0]["map"].reverse()
    io["rpdo"][0]["map"].reverse()
    io["rpdo"][0]["transmission_type"] = 255
    return doc


def entry_word(e: dict) -> int:
    return e["index"] << 16 | e["subindex"] << 8 | e["bits"]


class Bus:
    """The emulators on one end of a pty pair, the runtime on the other."""

    def __init__(self, tmp_path, fixed_drive=False):
        self.tmp_path = tmp_path
        self.pair = PtyPair()
        self.net = canopen.Network()
        # a pty: no adapter to wait for (python-can's slcan sleeps 2 s after opening by default)
        self.net.connect(interface="slcan", channel=self.pair.peer_pty, bitrate=1000000, sleep_after_open=0)
        self.drive = Drive(self.net, 1, fixed_pdo_maps=fixed_drive)
        self.pos = PositionSensor(self.net, 2)
        self.io = AnalogIO(self.net, 3)
        self.nodes = {"drive": self.drive, "position": self.pos, "io": self.io}
        for node in self.nodes.values():
            node.start()

    def run(self, doc: dict):
        """The runtime for RUN_S on the CANopen file doc; (summary, stderr)."""
        path = self.tmp_path / "canopen.yaml"
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
        rt = start_runtime(self.tmp_path / "rt", f"canopen:slcan:{self.pair.runtime_pty}",
                           args=["--canopen", path], duration_s=RUN_S,
                           edits={"cycle.period": PERIOD_S, "io.input_timeout_periods": 20,
                                  "realtime.sched_priority": 0}, timeout_s=30.0)
        try:
            assert rt.wait(30.0) == 0, rt.stderr
            return rt.summary(), rt.stderr
        finally:
            rt.close()

    def close(self):
        for node in self.nodes.values():
            if node._running:
                node.stop()
        self.net.disconnect()
        self.pair.close()


@pytest.fixture
def bus(tmp_path):
    b = Bus(tmp_path)
    yield b
    b.close()


@pytest.fixture
def fixed_bus(tmp_path):
    b = Bus(tmp_path, fixed_drive=True)
    yield b
    b.close()


def pdo_objects(emulator, rx: bool, n: int):
    """(COB-ID, transmission type, [entry words]) of PDO n+1 in an emulator's dictionary."""
    comm = (0x1400 if rx else 0x1800) + n
    count = emulator.get_raw(comm + 0x200, 0)
    return (emulator.get_raw(comm, 1), emulator.get_raw(comm, 2),
            [emulator.get_raw(comm + 0x200, k) for k in range(1, count + 1)])


EDS = {"drive": "drive-cia402.eds", "position": "position-cia406.eds", "io": "analog-io-cia401.eds"}
NODE_IDS = {"drive": 1, "position": 2, "io": 3}


def unlisted_valid_by_default(doc) -> int:
    """PDOs 1..4 the file does not list whose EDS default COB-ID is valid (bit 31 clear)."""
    count = 0
    for name, eds in EDS.items():
        od = canopen.import_od(str(eds_path(eds)), NODE_IDS[name])
        for base, key in ((0x1400, "rpdo"), (0x1800, "tpdo")):
            for n in range(len(doc["nodes"][name].get(key, [])), 4):
                if base + n in od and not od[base + n][1].default & COB_ID_NOT_VALID:
                    count += 1
    return count


def assert_dictionaries_hold(bus, doc):
    for name, emulator in bus.nodes.items():
        for rx, key in ((True, "rpdo"), (False, "tpdo")):
            pdos = doc["nodes"][name].get(key, [])
            for n, pdo in enumerate(pdos):
                assert pdo_objects(emulator, rx, n) == (pdo["cob_id"], pdo.get("transmission_type", 1),
                                                        [entry_word(e) for e in pdo["map"]]), (name, key, n)
            for n in range(len(pdos), 4):                         # the unlisted ones: not valid
                comm = (0x1400 if rx else 0x1800) + n
                if comm in emulator.node.object_dictionary:
                    assert emulator.get_raw(comm, 1) & COB_ID_NOT_VALID, (name, key, n)


def test_the_start_up_writes_every_pdo_mapping_in_cia301_order(bus):
    doc = remapped_config()
    for name, emulator in bus.nodes.items():          # void unless every node's defaults differ somewhere
        assert any(pdo_objects(emulator, rx, n) != (p["cob_id"], p.get("transmission_type", 1),
                                                    [entry_word(e) for e in p["map"]])
                   for rx, key in ((True, "rpdo"), (False, "tpdo"))
                   for n, p in enumerate(doc["nodes"][name].get(key, []))), name
    summary, stderr = bus.run(doc)
    status = summary["io_status"]
    assert "phase run" in status, status
    unlisted = unlisted_valid_by_default(doc)
    assert unlisted >= 1                                              # the drive's RPDO2 (0x301)
    assert f"pdo maps written 6 read back 0, unlisted disabled {unlisted}" in status, status  # 1+2, 1, 1+1
    assert all(not n.sdo_aborts for n in bus.nodes.values()), {k: n.sdo_aborts for k, n in bus.nodes.items()}
    assert_dictionaries_hold(bus, doc)

    received = slcan_frames(bus.pair.log, "peer")
    sent = slcan_frames(bus.pair.log, "rt")
    start = next(t for t, i, d in sent if i == 0 and d == bytes([0x01, 0x00]))
    by_id = {}
    for t, i, d in received:
        if t > start:
            by_id.setdefault(i, []).append(d)
    assert by_id.get(0x1A2) and all(len(d) == 4 for d in by_id[0x1A2])   # the encoder on its new COB-ID
    assert 0x182 not in by_id
    assert by_id.get(0x181) and all(len(d) == 8 for d in by_id[0x181])   # statusword, velocity, torque
    assert by_id.get(0x281) and all(len(d) == 1 for d in by_id[0x281])   # the mode display alone
    assert by_id[0x281][-1] == bytes([9])                                 # csv taken
    assert summary["final_state"] == "DISABLED" and summary["fault_reasons"] == []

    # python-canopen's SDO client reads the same configuration back through the pty pair
    net = canopen.Network()
    net.connect(interface="slcan", channel=bus.pair.runtime_pty, bitrate=1000000, sleep_after_open=0)
    try:
        for name, node_id, eds in (("drive", 1, "drive-cia402.eds"), ("position", 2, "position-cia406.eds"),
                                   ("io", 3, "analog-io-cia401.eds")):
            remote = canopen.RemoteNode(node_id, str(eds_path(eds)))
            net.add_node(remote)
            remote.sdo.RESPONSE_TIMEOUT = 2.0
            for key, maps in (("tpdo", remote.tpdo), ("rpdo", remote.rpdo)):
                pdos = doc["nodes"][name].get(key, [])
                if not pdos:
                    continue
                maps.read()
                for n, pdo in enumerate(pdos):
                    m = maps[n + 1]
                    assert m.enabled and m.cob_id == pdo["cob_id"], (name, key, n)
                    assert m.trans_type == pdo.get("transmission_type", 1), (name, key, n)
                    assert [(v.index, v.subindex, v.length) for v in m.map] == \
                        [(e["index"], e["subindex"], e["bits"]) for e in pdo["map"]], (name, key, n)
    finally:
        net.disconnect()


def eds_default_map(eds: str, rx: bool, n: int):
    od = canopen.import_od(str(eds_path(eds)), 1)
    mapping = od[(0x1600 if rx else 0x1A00) + n]
    return [mapping[k].default for k in range(1, mapping[0].default + 1)]


def refusals(bus, node_id):
    """(index, subindex, abort code) of the SDO aborts node_id sent (0x580 + id, command 0x80)."""
    return [(int.from_bytes(d[1:3], "little"), d[3], int.from_bytes(d[4:8], "little"))
            for t, i, d in slcan_frames(bus.pair.log, "peer") if i == 0x580 + node_id and d[0] == 0x80]


def test_a_refused_mapping_write_falls_back_to_the_read_back_and_passes_when_equal(fixed_bus):
    doc = emulator_config()             # the drive's EDS default maps: equal
    assert doc["nodes"]["drive"].get("pdo_mapping", "write") == "write"
    for key, rx in (("rpdo", True), ("tpdo", False)):
        for n, pdo in enumerate(doc["nodes"]["drive"][key]):
            assert [entry_word(e) for e in pdo["map"]] == eds_default_map("drive-cia402.eds", rx, n)
    summary, stderr = fixed_bus.run(doc)
    status = summary["io_status"]
    assert "phase run" in status, status
    assert f"pdo maps written 3 read back 3, unlisted disabled {unlisted_valid_by_default(doc)}" in status, \
        status                                                   # the drive's 3 read back, 3 of the others
    refused = refusals(fixed_bus, 1)
    assert {(0x1600, 0, 0x06010002), (0x1A00, 0, 0x06010002), (0x1A01, 0, 0x06010002)} <= set(refused), refused
    assert all(code == 0x06010002 and (0x1600 <= index < 0x1800 or 0x1A00 <= index < 0x1C00)
               for index, sub, code in refused), refused         # only mapping writes were refused
    assert_dictionaries_hold(fixed_bus, doc)                     # COB-IDs valid again, types written


def not_enabled(bus):
    """Nothing of the run phase left the runtime: no RPDO, no SYNC, only NMT and SDO requests."""
    for t, i, d in slcan_frames(bus.pair.log, "rt"):
        assert i == 0 or 0x601 <= i <= 0x67F, f"0x{i:03X} {d.hex()} sent after a start-up fault"
        if i == 0:
            assert d[0] != 0x01, "NMT start sent after a start-up fault"
    assert bus.drive.state != "OPERATION ENABLED" and bus.drive.target_velocity_radps == 0.0


@pytest.mark.parametrize("pdo_mapping", ["write", "fixed"])
def test_a_mapping_read_back_that_differs_fails_naming_node_pdo_found_and_expected(fixed_bus, pdo_mapping):
    doc = emulator_config()
    drive = doc["nodes"]["drive"]
    drive["pdo_mapping"] = pdo_mapping
    drive["tpdo"][1]["map"].reverse()                            # 0x6061 first: not the fixed default
    expected = entry_word(drive["tpdo"][1]["map"][0])
    found = eds_default_map("drive-cia402.eds", False, 1)[0]
    assert found != expected
    summary, stderr = fixed_bus.run(doc)
    status = summary["io_status"]
    text = (f"PDO mapping of drive (node 1) TPDO2 0x1A01:1: found 0x{found:08X} (0x{found >> 16:04X}:0 "
            f"{found & 0xFF} bits), expected 0x{expected:08X} (0x6061:0 8 bits)")
    assert "phase failed" in status and text in status, status
    assert text in stderr
    if pdo_mapping == "fixed":
        assert refusals(fixed_bus, 1) == []                      # fixed: no mapping write tried
    else:
        assert (0x1A01, 0, 0x06010002) in refusals(fixed_bus, 1)
    not_enabled(fixed_bus)
    assert fixed_bus.drive.nmt_state == "PRE-OPERATIONAL"
    assert summary["final_state"] == "DISABLED"


def test_a_refused_communication_parameter_fails_naming_the_object_and_abort(bus):
    doc = emulator_config()
    doc["nodes"]["io"]["tpdo"][0]["cob_id"] = 0x1A3
    bus.io._check_pdo_write = refuse_cob_ids                     # a node whose COB-IDs are fixed
    summary, stderr = bus.run(doc)
    status = summary["io_status"]
    assert "phase failed" in status
    assert "SDO TPDO1 0x1800:1 of io (node 3) failed: abort 0x06010002" in status, status
    not_enabled(bus)


def refuse_cob_ids(index, subindex, value):
    from canopen.sdo import SdoAbortedError
    if 0x1800 <= index < 0x1A00 and subindex == 1:
        raise SdoAbortedError(0x06010002)


def test_a_node_of_another_profile_fails_naming_it(bus):
    doc = emulator_config()                   # the drive and the I/O module swapped: IDs 3 and 1
    doc["nodes"]["drive"]["node_id"]["value"], doc["nodes"]["io"]["node_id"]["value"] = 3, 1
    for name in ("drive", "io"):
        for pdo in doc["nodes"][name].get("rpdo", []) + doc["nodes"][name].get("tpdo", []):
            pdo["cob_id"] = pdo["cob_id"] & ~0x7F | doc["nodes"][name]["node_id"]["value"]
    summary, stderr = bus.run(doc)
    status = summary["io_status"]
    od_type = {n: canopen.import_od(str(eds_path(e)), 1)[0x1000].default
               for n, e in (("drive", "drive-cia402.eds"), ("io", "analog-io-cia401.eds"))}
    texts = [f"device type 0x1000 of drive (node 3): found 0x{od_type['io']:08X} (profile 401), expected profile "
             "CiA 402 in bits 0-15",
             f"device type 0x1000 of io (node 1): found 0x{od_type['drive']:08X} (profile 402), expected profile "
             "CiA 401 in bits 0-15"]
    assert "phase failed" in status and any(t in status for t in texts), status
    not_enabled(bus)
