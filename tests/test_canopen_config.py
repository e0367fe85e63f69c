"""svsdp-runtime --check-canopen: the CANopen bus configuration (configs/canopen.yaml,
runtime/src/rt_canopen_config.c) and its bus load.

The shipped file loads, and its bus load is what an independent computation
here gives from the YAML (PDO set + SYNC + heartbeats, worst-case stuffing of
11-bit frames). Every configuration error exits 2 with one message naming the
file, the dotted key, the offending value and what was expected. Each test
copies configs/ into tmp_path and breaks one thing. The document reader
itself is under fuzz (runtime/fuzz/fuzz_config.c); no fuzz target here."""
import math
import pathlib
import re
import shutil
import subprocess

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
RUNTIME = ROOT / "build" / "bin" / "svsdp-runtime"


def check(cfg: pathlib.Path) -> subprocess.CompletedProcess:
    assert RUNTIME.is_file(), f"{RUNTIME} is missing: `make runtime` builds it"
    return subprocess.run([str(RUNTIME), "--config", str(cfg / "runtime.yaml"), "--check-canopen",
                           str(cfg / "canopen.yaml")], capture_output=True, text=True, timeout=60)


@pytest.fixture
def configs(tmp_path):
    for path in CONFIGS.iterdir():
        if path.is_file():
            shutil.copy(path, tmp_path / path.name)
    shutil.copytree(CONFIGS / "scenarios", tmp_path / "scenarios")
    return tmp_path


def edit(path: pathlib.Path, change) -> None:
    doc = yaml.safe_load(path.read_text())
    change(doc)
    path.write_text(yaml.safe_dump(doc, sort_keys=False))


def frame_bits(n: int) -> int:
    """Classic CAN frame, 11-bit identifier, n data bytes, worst-case stuffing and
    the interframe space (Davis et al. 2007, g = 34): 47 + 8n + floor((34 + 8n - 1) / 4)."""
    return 47 + 8 * n + (34 + 8 * n - 1) // 4


def bus_load(canopen: dict, period_s: float) -> float:
    nodes = canopen["nodes"].values()
    pdos = [p for n in nodes for d in ("rpdo", "tpdo") for p in n.get(d, [])]
    per_sync = frame_bits(0) + sum(frame_bits(math.ceil(sum(e["bits"] for e in p["map"]) / 8)) for p in pdos)
    sync_period = canopen["bus"]["sync_period_cycles"]["value"] * period_s
    heartbeats = sum(frame_bits(1) / n["heartbeat_producer_time"]["value"] for n in nodes)
    return (per_sync / sync_period + heartbeats) / canopen["bus"]["bitrate"]["value"]


def printed_load(stdout: str) -> float:
    m = re.search(r"^bus_load ([0-9.]+) ", stdout, re.M)
    assert m, stdout
    return float(m.group(1))


def test_frame_bits_of_the_formula():
    assert frame_bits(0) == 55 and frame_bits(8) == 135   # the well-known worst cases


def test_the_shipped_configuration_loads_and_its_bus_load_is_the_formulas(configs):
    proc = check(configs)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    canopen = yaml.safe_load((CONFIGS / "canopen.yaml").read_text())
    period = yaml.safe_load((CONFIGS / "runtime.yaml").read_text())["cycle"]["period"]["value"]
    expected = bus_load(canopen, period)
    assert printed_load(proc.stdout) == pytest.approx(expected, abs=2e-6)
    assert expected <= canopen["bus"]["bus_load_max"]["value"]
    for node_id, name in [(1, "drive"), (2, "position"), (3, "io")]:
        assert f"node {node_id} {name} " in proc.stdout


def test_load_hold_valves_are_loaded_and_counted(configs):
    def add_pvlh(d):
        io = d["nodes"]["io"]
        io["pvlh"] = {"channel_a": {"value": 3, "unit": "1"}, "channel_b": {"value": 4, "unit": "1"},
                      "gain": {"value": 32767, "unit": "1"}, "offset": {"value": 0, "unit": "1"}}
        io["rpdo"][0]["map"] += [{"index": 0x6411, "subindex": 3, "bits": 16},
                                 {"index": 0x6411, "subindex": 4, "bits": 16}]
    edit(configs / "canopen.yaml", add_pvlh)
    proc = check(configs)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "rpdo 0x203 64 bits" in proc.stdout
    canopen = yaml.safe_load((configs / "canopen.yaml").read_text())
    assert printed_load(proc.stdout) == pytest.approx(bus_load(canopen, 1e-3), abs=2e-6)


def drive(d):
    return d["nodes"]["drive"]


def test_pdo_mapping_and_transmission_types_are_loaded_with_their_defaults(configs):
    def change(d):
        d["nodes"]["position"]["pdo_mapping"] = "fixed"
        d["nodes"]["io"].pop("pdo_mapping")                     # absent: write
        d["nodes"]["io"]["rpdo"][0]["transmission_type"] = 255  # event-driven
        d["nodes"]["drive"]["rpdo"][0]["transmission_type"] = 240
        d["nodes"]["drive"]["tpdo"][0].pop("transmission_type")  # absent: 1
    edit(configs / "canopen.yaml", change)
    proc = check(configs)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = {line.split()[2]: line for line in proc.stdout.splitlines() if line.startswith("node ")}
    assert "pdo_mapping write rpdo 0x201 48 bits type 240 tpdo 0x181 64 bits type 1" in lines["drive"]
    assert "pdo_mapping fixed tpdo 0x182" in lines["position"]
    assert "pdo_mapping write rpdo 0x203 32 bits type 255" in lines["io"]


# Each case breaks canopen.yaml and returns words the one message must contain.
def unknown_key(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["bus"].update(sync_rate={"value": 1000, "unit": "Hz"}))
    return ["bus.sync_rate", "unknown key 'sync_rate'", "expected", "sync_period_cycles"]


def missing_key(cfg):
    edit(cfg / "canopen.yaml", lambda d: drive(d).pop("cia402_step_timeout"))
    return ["nodes.drive.cia402_step_timeout", "missing", "expected a quantity {value, unit: 's'}"]


def wrong_unit(cfg):
    edit(cfg / "canopen.yaml", lambda d: drive(d)["heartbeat_producer_time"].update(value=100, unit="ms"))
    return ["nodes.drive.heartbeat_producer_time", "value 100 with unit 'ms'", "expected unit 's'"]


def duplicate_node_id(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["nodes"]["position"]["node_id"].update(value=1))
    return ["nodes.position.node_id", "value 1", "no other node", "nodes.drive.node_id is 1"]


def node_id_0(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["nodes"]["io"]["node_id"].update(value=0))
    return ["nodes.io.node_id", "value 0", "expected an integer in [1, 127]"]


def node_id_128(cfg):
    edit(cfg / "canopen.yaml", lambda d: drive(d)["node_id"].update(value=128))
    return ["nodes.drive.node_id", "value 128", "expected an integer in [1, 127]"]


def cob_id_clash(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["nodes"]["position"]["tpdo"][0].update(cob_id=0x181))
    return ["nodes.position.tpdo[0].cob_id", "value 0x181", "no other PDO", "nodes.drive.tpdo[0].cob_id"]


def cob_id_outside_the_pdo_range(cfg):
    edit(cfg / "canopen.yaml", lambda d: drive(d)["rpdo"][0].update(cob_id=0x601))
    return ["nodes.drive.rpdo[0].cob_id", "value 0x601 (the SDO request to node 1)",
            "expected a PDO COB-ID in [0x181, 0x57F]"]


def tpdo_cob_id_of_an_rpdo(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["nodes"]["io"]["tpdo"][0].update(cob_id=0x201))
    return ["nodes.io.tpdo[0].cob_id", "value 0x201", "no other PDO", "nodes.drive.rpdo[0].cob_id is 0x201"]


# CiA 301's pre-defined connection set outside the PDOs (node 1 of the shipped set where a node counts)
RESERVED_COB_IDS = [(0x000, "the NMT command"), (0x080, "SYNC"), (0x081, "the EMCY of node 1"), (0x100, "TIME"),
                    (0x581, "the SDO response of node 1"), (0x603, "the SDO request to node 3"),
                    (0x701, "the heartbeat of node 1")]


def reserved_cob_id(cob_id, use):
    def case(cfg):
        edit(cfg / "canopen.yaml", lambda d: d["nodes"]["io"]["rpdo"][0].update(cob_id=cob_id))
        return ["nodes.io.rpdo[0].cob_id", f"value 0x{cob_id:X} ({use})", "expected a PDO COB-ID in [0x181, 0x57F]"]
    case.__name__ = f"rpdo_cob_id_0x{cob_id:03X}"
    return case


def tpdo_not_every_sync(cfg):
    edit(cfg / "canopen.yaml", lambda d: drive(d)["tpdo"][0].update(transmission_type=0))
    return ["nodes.drive.tpdo[0].transmission_type", "value 0", "expected 1 for a TPDO"]


def rpdo_reserved_transmission_type(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["nodes"]["io"]["rpdo"][0].update(transmission_type=250))
    return ["nodes.io.rpdo[0].transmission_type", "value 250", "expected 0..240", "254, 255"]


def unknown_pdo_mapping(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["nodes"]["position"].update(pdo_mapping="dynamic"))
    return ["nodes.position.pdo_mapping", "value 'dynamic'", "expected one of write, fixed"]


def map_over_64_bits(cfg):
    edit(cfg / "canopen.yaml",
         lambda d: drive(d)["tpdo"][0]["map"].append({"index": 0x6061, "subindex": 0, "bits": 8}))
    return ["nodes.drive.tpdo[0].map", "72 bits", "expected at most 64 bits"]


def unknown_mapped_object(cfg):
    edit(cfg / "canopen.yaml", lambda d: drive(d)["tpdo"][0]["map"][2].update(index=0x6078))
    return ["nodes.drive.tpdo[0].map[2]", "object 0x6078:0", "expected one the driver knows", "CiA 402",
            "0x6077:0 16 bits"]


def object_of_another_profile(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["nodes"]["position"]["tpdo"][0]["map"][0].update(index=0x606C))
    return ["nodes.position.tpdo[0].map[0]", "object 0x606C:0", "CiA 406", "0x6004:0 32 bits"]


def unconfigured_analog_channel(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["nodes"]["io"]["tpdo"][0]["map"][1].update(subindex=5))
    return ["nodes.io.tpdo[0].map[1]", "object 0x6401:5", "0x6401:2 16 bits (pressure B"]


def wrong_object_size(cfg):
    edit(cfg / "canopen.yaml", lambda d: drive(d)["tpdo"][0]["map"][1].update(bits=16))
    return ["nodes.drive.tpdo[0].map[1]", "0x606C:0 (velocity actual value) with 16 bits", "expected 32 bits"]


def mapped_twice(cfg):
    edit(cfg / "canopen.yaml", lambda d: drive(d)["tpdo"].append(
        {"cob_id": 0x281, "map": [{"index": 0x6041, "subindex": 0, "bits": 16}]}))
    return ["nodes.drive.tpdo[1].map[0]", "0x6041:0 (statusword) mapped a second time", "nodes.drive.tpdo[0].map[0]"]


def missing_required_value(cfg):
    edit(cfg / "canopen.yaml", lambda d: drive(d)["tpdo"][0]["map"].pop(1))
    return ["nodes.drive.tpdo", "velocity actual value 0x606C:0 not mapped", "expected it in one TPDO"]


def missing_valve_setpoint(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["nodes"]["io"]["rpdo"][0]["map"].pop(1))
    return ["nodes.io.rpdo", "valve B setpoint", "not mapped"]


def heartbeat_consumer_not_above_producer(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["nodes"]["position"]["heartbeat_consumer_time"].update(value=0.1))
    return ["nodes.position.heartbeat_consumer_time", "value 0.1 s",
            "expected more than nodes.position.heartbeat_producer_time 0.1 s"]


def sync_period_0(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["bus"]["sync_period_cycles"].update(value=0))
    return ["bus.sync_period_cycles", "value 0", "expected an integer in [1, 1000]"]


def zero_scaling(cfg):
    edit(cfg / "canopen.yaml", lambda d: drive(d)["velocity_unit"].update(value=0.0))
    return ["nodes.drive.velocity_unit", "value 0 rad/s", "expected a finite, non-zero factor"]


def same_pressure_channel(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["nodes"]["io"]["pressures"]["channel_b"].update(value=1))
    return ["nodes.io.pressures.channel_b", "value 1", "expected another input"]


def bus_load_at_a_high_sync_rate(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["bus"]["sync_period_cycles"].update(value=1))
    return ["bus.bus_load_max", "value 0.5", "the bus load is 0.59", "every 1 x 0.001 s",
            "expected the load at most bus_load_max"]


def bus_load_at_a_low_bitrate(cfg):
    edit(cfg / "canopen.yaml", lambda d: d["bus"]["bitrate"].update(value=250000))
    return ["bus.bus_load_max", "the bus load is 1.1878", "at bus.bitrate 250000 bit/s"]


CASES = [unknown_key, missing_key, wrong_unit, duplicate_node_id, node_id_0, node_id_128, cob_id_clash,
         cob_id_outside_the_pdo_range, tpdo_cob_id_of_an_rpdo, *(reserved_cob_id(i, u) for i, u in RESERVED_COB_IDS),
         tpdo_not_every_sync, rpdo_reserved_transmission_type, unknown_pdo_mapping, map_over_64_bits, unknown_mapped_object, object_of_another_profile,
         unconfigured_analog_channel, wrong_object_size, mapped_twice, missing_required_value,
         missing_valve_setpoint, heartbeat_consumer_not_above_producer, sync_period_0, zero_scaling,
         same_pressure_channel, bus_load_at_a_high_sync_rate, bus_load_at_a_low_bitrate]


@pytest.mark.parametrize("case", CASES, ids=[c.__name__ for c in CASES])
def test_a_canopen_configuration_error_exits_2_naming_file_key_value_and_expectation(configs, case):
    words = case(configs)
    proc = check(configs)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = [line for line in proc.stderr.splitlines() if f"{configs / 'canopen.yaml'}: " in line]
    assert len(lines) == 1, f"no single message naming {configs / 'canopen.yaml'}:\n{proc.stderr}"
    for word in words:
        assert word in lines[0], f"{word!r} not in: {lines[0]}"


@pytest.mark.parametrize("case", [bus_load_at_a_high_sync_rate, bus_load_at_a_low_bitrate],
                         ids=["high_sync_rate", "low_bitrate"])
def test_the_refused_bus_load_is_the_formulas(configs, case):
    case(configs)
    proc = check(configs)
    canopen = yaml.safe_load((configs / "canopen.yaml").read_text())
    m = re.search(r"the bus load is ([0-9.]+)", proc.stderr)
    assert m, proc.stderr
    assert float(m.group(1)) == pytest.approx(bus_load(canopen, 1e-3), abs=1e-4)
