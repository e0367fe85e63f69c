"""The CAN link end to end: the bench (python-can slcan + cantools, on a pty)
against the runtime's real slcan driver (runtime/src/rt_io_slcan.c,
rt_slcan.c, rt_can_frames.c and the code cantools generates from
configs/svsdp.dbc) in a stand-in cycle, runtime/tests/slcan_loop.c, whose
echo controller sends back what the driver decoded (see that file)."""
import json
import math
import os
import pathlib
import select
import socket
import subprocess
import time

import pytest

from svsdp.io.can_bench import CanBench, open_pty_pair

ROOT = pathlib.Path(__file__).resolve().parents[1]
DBC = ROOT / "configs" / "svsdp.dbc"


def _have_af_can() -> bool:
    try:
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    except (AttributeError, OSError):
        return False
    s.close()
    return True


HAVE_AF_CAN = _have_af_can()
needs_af_can = pytest.mark.skipif(not HAVE_AF_CAN, reason="this kernel has no AF_CAN (socketcan unavailable)")


# -- the stand-in runtime ----------------------------------------------------

@pytest.fixture(scope="module")
def slcan_loop() -> pathlib.Path:
    """runtime/tests/slcan_loop, built by `make test` (build/tests/)."""
    exe = ROOT / "build" / "tests" / "slcan_loop"
    assert exe.exists(), f"{exe} is missing: run the tests through `make test`"
    return exe


class Runtime:
    """slcan_loop on a device; counters() asks for its counters."""

    def __init__(self, exe, device, period_s=1e-3, timeout_periods=3, bitrate=1_000_000):
        self.proc = subprocess.Popen([str(exe), device, str(period_s), str(timeout_periods), str(bitrate)],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, bufsize=1)

    def counters(self, timeout_s=5.0) -> dict:
        self.proc.stdin.write("c\n")
        self.proc.stdin.flush()
        r, _, _ = select.select([self.proc.stdout], [], [], timeout_s)
        assert r, "no counters from slcan_loop"
        return json.loads(self.proc.stdout.readline())

    def stop(self) -> dict | None:
        if self.proc.poll() is not None:
            return None
        try:
            self.proc.stdin.write("q\n")
            self.proc.stdin.flush()
            out, _ = self.proc.communicate(timeout=5)
            return json.loads(out.strip().splitlines()[-1])
        except (subprocess.TimeoutExpired, BrokenPipeError, ValueError, IndexError):
            self.proc.kill()
            self.proc.wait()
            return None


STATE = {"x_m": 0.3502, "pA_Pa": 120e5, "pB_Pa": 35e5, "wm_radps": -12.34, "torque_Nm": 4.5, "drive_status": 0x10}


def run_steps(bench, state, seconds, period_s=1e-3):
    """The bench at ~1 kHz for `seconds`."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        bench.step(state)
        time.sleep(period_s)
    bench.drain(0.02)


@pytest.fixture
def link():
    pair = open_pty_pair()
    yield pair
    pair.close()


# The bench is Python on a shared machine: under stress-ng --cpu 2 its 1 kHz
# loop stalls, for hundreds of ms at times. These are protocol tests (what is
# decoded, counted, sent), so the input timeout is long enough that no input
# goes stale. Stale inputs and their timing are tested deterministically: the
# driver's rule in runtime/tests/test_slcan.c (test_stale_detection,
# test_driver_over_pty), the runtime's reaction in tests/test_runtime_slcan.py
# (the lock-step rig). Under stress-ng the bench was seen silent for over
# 5000 periods, so the longest timeout the runtime takes.
TIMEOUT_PERIODS = 100000


@pytest.fixture
def rig(slcan_loop, link):
    """(runtime, bench) on one pty link, input timeout TIMEOUT_PERIODS."""
    runtime = Runtime(slcan_loop, link.runtime_path, timeout_periods=TIMEOUT_PERIODS)
    bench = CanBench(link.harness_path)
    try:
        bench.wait_for("DriveCommand", timeout_s=5.0)
    except TimeoutError:
        runtime.stop()
        bench.close()
        raise
    yield runtime, bench
    bench.close()
    runtime.stop()


# -- the DBC ---------------------------------------------------------------------

def frame_bits_worst_case(dlc: int) -> int:
    """Standard-ID classic CAN frame with worst-case bit stuffing and the
    3-bit interframe space (Davis et al. 2007): 47 + 8n + floor((34 + 8n - 1) / 4)."""
    return 47 + 8 * dlc + (34 + 8 * dlc - 1) // 4


def test_dbc_frames_ids_cycle_times_and_bus_load():
    import cantools
    db = cantools.database.load_file(str(DBC))
    table = {m.name: (m.frame_id, m.length, m.cycle_time, m.is_extended_frame) for m in db.messages}
    assert table == {
        "DriveCommand": (0x100, 3, 1, False), "ValveCommand": (0x101, 4, 1, False),
        "DriveFeedback": (0x180, 5, 1, False), "ChamberPressures": (0x181, 4, 1, False),
        "Position": (0x182, 3, 1, False), "RuntimeStatus": (0x300, 8, 10, False),
        "HoldValveCommand": (0x200, 4, 10, False),
    }
    assert [frame_bits_worst_case(n) for n in (3, 4, 5, 8)] == [85, 95, 105, 135]
    load = {m.name: frame_bits_worst_case(m.length) * 1000.0 / m.cycle_time for m in db.messages}
    assert load["HoldValveCommand"] == pytest.approx(9_500)  # 95 bits every 10 ms
    bits_per_s = sum(load.values())
    assert bits_per_s == pytest.approx(488_000)              # 465 + 13.5 + 9.5 bits per ms
    assert bits_per_s / 1e6 <= 0.50                         # the requirement: 50 % of 1 Mbit/s
    no_stuffing = sum((47 + 8 * m.length) * 1000.0 / m.cycle_time for m in db.messages)
    assert no_stuffing == pytest.approx(406_000)
    # the figures the bus comment of the DBC states
    text = DBC.read_text()
    assert "488 bits per ms = 488.0 kbit/s = 48.8 % of 1 Mbit/s (limit 50 %)" in text
    assert "Without stuffing (47 + 8n): 406.0 kbit/s = 40.6 %" in text
    # the load-hold valve commands: scaled like ValveCommand, runtime -> HoldValveAmp
    hv = db.get_message_by_name("HoldValveCommand")
    assert hv.senders == ["Runtime"]
    for name, start in (("HoldValveA", 0), ("HoldValveB", 16)):
        sig = hv.get_signal_by_name(name)
        assert (sig.start, sig.length, sig.is_signed, sig.scale, sig.offset, sig.minimum, sig.maximum) == \
            (start, 16, False, 0.0001, 0, 0, 1)
        assert sig.receivers == ["HoldValveAmp"]
        assert sig.comment
    assert "HoldValveAmp" in [n.name for n in db.nodes]
    assert hv.comment and "10 ms" in hv.comment
    for m in db.messages:
        for sig in m.signals:
            assert sig.byte_order == "little_endian"
            assert sig.minimum is not None and sig.maximum is not None, (m.name, sig.name)
    units = {(m.name, s.name): s.unit for m in db.messages for s in m.signals if s.unit}
    assert units == {("DriveCommand", "SpeedRef"): "rad/s", ("DriveFeedback", "Speed"): "rad/s",
                     ("DriveFeedback", "Torque"): "N*m", ("ChamberPressures", "PressureA"): "Pa",
                     ("ChamberPressures", "PressureB"): "Pa", ("Position", "Position"): "m"}


# -- the link and the bench alone ------------------------------------------------

def test_pty_pair_is_raw_and_both_ways(link):
    rt_side, h_side = link
    a = os.open(rt_side, os.O_RDWR | os.O_NOCTTY)
    b = os.open(h_side, os.O_RDWR | os.O_NOCTTY)
    try:
        payload = bytes(range(256)) + b"t1003010203\r\n\r"
        for src, dst in ((a, b), (b, a)):
            os.write(src, payload)
            got = b""
            deadline = time.monotonic() + 2
            while len(got) < len(payload) and time.monotonic() < deadline:
                r, _, _ = select.select([dst], [], [], 0.1)
                if r:
                    got += os.read(dst, 4096)
            assert got == payload          # no echo, no CR/NL translation, 8 bit clean
    finally:
        os.close(a)
        os.close(b)


def test_python_can_slcan_over_pty_writes_setup_and_does_not_wait(link):
    fd = os.open(link.runtime_path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        t0 = time.monotonic()
        bench = CanBench(link.harness_path)          # sleep_after_open=0, nobody answers
        assert time.monotonic() - t0 < 1.0
        time.sleep(0.1)
        assert os.read(fd, 1000) == b"C\rS8\r\rO\rO\r"
        bench.close()
        time.sleep(0.1)
        assert os.read(fd, 1000) == b"C\r"
    finally:
        os.close(fd)


def _read_lines(fd, n, timeout_s=2.0):
    buf = b""
    deadline = time.monotonic() + timeout_s
    while buf.count(b"\r") < n and time.monotonic() < deadline:
        r, _, _ = select.select([fd], [], [], 0.05)
        if r:
            buf += os.read(fd, 4096)
    return [line.decode() for line in buf.split(b"\r") if line]


def test_bench_frames_follow_the_dbc(link):
    import cantools
    db = cantools.database.load_file(str(DBC))
    fd = os.open(link.runtime_path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        with CanBench(link.harness_path) as bench:
            time.sleep(0.05)
            os.read(fd, 1000)                         # python-can's set-up
            cmd = bench.step(STATE)
            assert cmd is None                        # no command yet
            lines = _read_lines(fd, 3)
            assert [l[:5] for l in lines] == ["t1805", "t1814", "t1823"]
            decoded = {}
            for line in lines:
                msg = db.get_message_by_frame_id(int(line[1:4], 16))
                assert int(line[4]) == msg.length
                decoded.update(msg.decode(bytes.fromhex(line[5:])))
            assert decoded["Speed"] == pytest.approx(STATE["wm_radps"], abs=0.01)
            assert decoded["Torque"] == pytest.approx(STATE["torque_Nm"], abs=0.01)
            assert decoded["Status"] == 0x10
            assert decoded["PressureA"] == pytest.approx(STATE["pA_Pa"], abs=1000)
            assert decoded["PressureB"] == pytest.approx(STATE["pB_Pa"], abs=1000)
            assert decoded["Position"] == pytest.approx(STATE["x_m"], abs=1e-6)

            # out of the DBC range: clipped like a saturating sensor
            bench.send_feedback(x_m=1.7, pA_Pa=500e5, pB_Pa=-5e5, wm_radps=400.0)
            lines = _read_lines(fd, 3)
            vals = {}
            for line in lines:
                vals.update(db.get_message_by_frame_id(int(line[1:4], 16)).decode(bytes.fromhex(line[5:])))
            assert vals["Position"] == pytest.approx(1.0)
            assert vals["PressureA"] == pytest.approx(400e5)
            assert vals["PressureB"] == pytest.approx(-1e5)
            assert vals["Speed"] == pytest.approx(320.0)

            # what the runtime sends, decoded by the bench; no HoldValveCommand
            # yet: the load-hold valves count as open
            os.write(fd, b"t10030178EC\rt1014C4094C1D\rt30080300001400000000\r")
            bench.wait_for("RuntimeStatus")
            assert bench.command() == {"enable": 1, "wm_ref_radps": pytest.approx(-50.0),
                                       "valve_a_cmd": pytest.approx(0.25), "valve_b_cmd": pytest.approx(0.75),
                                       "hold_valve_a_cmd": 1.0, "hold_valve_b_cmd": 1.0}
            assert bench.received["RuntimeStatus"] == {"State": 3, "Faults": 0, "Cycle": 20, "Counter": 0}
            # HoldValveCommand (what runtime/tests/test_slcan.c expects the driver to
            # send for 0.5, 1.0): 5000 = 0x1388, 10000 = 0x2710; then both closed
            os.write(fd, b"t200488131027\r")
            bench.wait_for("HoldValveCommand")
            cmd = bench.command()
            assert cmd["hold_valve_a_cmd"] == pytest.approx(0.5) and cmd["hold_valve_b_cmd"] == pytest.approx(1.0)
            assert cmd["valve_a_cmd"] == pytest.approx(0.25)             # the other frames' values stay
            os.write(fd, b"t200400000000\r")
            bench.wait_for("HoldValveCommand")
            assert bench.received["HoldValveCommand"] == {"HoldValveA": 0.0, "HoldValveB": 0.0}
            assert bench.command()["hold_valve_a_cmd"] == 0.0 and bench.command()["hold_valve_b_cmd"] == 0.0
            assert not bench.unknown and not bench.decode_errors
    finally:
        os.close(fd)


class RecordingPlant:
    """Stands in for svsdp.sim.plant.Plant: records advance() calls."""

    def __init__(self):
        self.calls = []

    def advance(self, wm_ref_radps, valve_a_cmd, valve_b_cmd, load_force_N, n_steps,
                hold_valve_a_cmd=1.0, hold_valve_b_cmd=1.0):
        self.calls.append((wm_ref_radps, valve_a_cmd, valve_b_cmd, load_force_N, n_steps,
                           hold_valve_a_cmd, hold_valve_b_cmd))


def test_bench_passes_the_hold_valve_commands_to_the_plant(link):
    fd = os.open(link.runtime_path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        with CanBench(link.harness_path) as bench:
            plant = RecordingPlant()
            bench.advance(plant, bench.command(), 100.0, 4)            # nothing received yet
            assert plant.calls[-1] == (0.0, 0.0, 0.0, 100.0, 4, 1.0, 1.0)
            # DriveCommand (enabled, -50 rad/s) and ValveCommand, no HoldValveCommand: open
            os.write(fd, b"t10030178EC\rt1014C4094C1D\r")
            bench.wait_for("ValveCommand")
            bench.advance(plant, bench.command(), 0.0, 4)
            assert plant.calls[-1] == pytest.approx((-50.0, 0.25, 0.75, 0.0, 4, 1.0, 1.0))
            # HoldValveCommand 0.5 / 0 (0x1388, 0x0000)
            os.write(fd, b"t200488130000\r")
            bench.wait_for("HoldValveCommand")
            bench.advance(plant, bench.command(), 0.0, 4)
            assert plant.calls[-1] == pytest.approx((-50.0, 0.25, 0.75, 0.0, 4, 0.5, 0.0))
            # disabled: no speed, the hold commands still passed
            os.write(fd, b"t100300E803\r")                              # Enable 0, SpeedRef 10 rad/s
            bench.wait_for("DriveCommand")
            bench.advance(plant, bench.command(), 0.0, 4)
            assert plant.calls[-1] == pytest.approx((0.0, 0.25, 0.75, 0.0, 4, 0.5, 0.0))
            # a command dict of the old form (no hold keys): open
            bench.advance(plant, {"enable": 1, "wm_ref_radps": 2.0, "valve_a_cmd": 0.1, "valve_b_cmd": 0.2},
                          0.0, 1)
            assert plant.calls[-1] == pytest.approx((2.0, 0.1, 0.2, 0.0, 1, 1.0, 1.0))
    finally:
        os.close(fd)


def test_bench_advances_a_real_pvlh_plant_with_the_hold_commands():
    """CanBench.advance hands the load-hold valve commands to a real
    svsdp.sim.plant.Plant with PVLH valves: its valve openings follow them."""
    plant_mod = pytest.importorskip("svsdp.sim.plant")
    params = plant_mod.load_params(ROOT / "configs" / "plant.yaml")
    params[plant_mod.CONCEPT_KEY] = "pvlh"
    out = {}
    for hold in (0.0, 0.5, 1.0):
        plant = plant_mod.Plant(params)
        plant.reset(0.3, 30e5, 30e5)
        cmd = {"enable": 1, "wm_ref_radps": 50.0, "valve_a_cmd": 0.0, "valve_b_cmd": 0.0,
               "hold_valve_a_cmd": hold, "hold_valve_b_cmd": hold}
        for _ in range(300):                        # 0.3 s = 10 valve time constants
            CanBench.advance(plant, cmd, 0.0, int(round(1e-3 / plant.dt_s)))
        out[hold] = plant.outputs
    for side in ("a", "b"):
        assert out[0.0][f"hold_{side}_opening"] == pytest.approx(0.0, abs=1e-3)
        assert out[0.0][f"q_hold_{side}_m3ps"] == 0.0               # shut: the load is clamped
        assert 0.3 < out[0.5][f"hold_{side}_opening"] < 0.6                # (less the seat overlap)
        assert out[1.0][f"hold_{side}_opening"] == pytest.approx(1.0, abs=1e-3)
        assert out[1.0][f"q_hold_{side}_m3ps"] != 0.0


def test_bench_steps_a_real_plant(link):
    plant_mod = pytest.importorskip("svsdp.sim.plant")
    plant = plant_mod.Plant.from_yaml(ROOT / "configs" / "plant.yaml")
    plant.reset(0.2, 30e5, 30e5)
    fd = os.open(link.runtime_path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        with CanBench(link.harness_path) as bench:
            bench.step(plant)
            lines = _read_lines(fd, 8)   # 5 set-up + 3 frames
            assert "t1823" + "400D03" in lines                       # 0.2 m = 200000 = 0x030D40
    finally:
        os.close(fd)


# -- against the runtime's driver ------------------------------------------------

def test_frames_survive_the_round_trip(rig):
    runtime, bench = rig
    bench.keep_history = True
    run_steps(bench, STATE, 0.4)
    dc, vc, rs = (bench.received[n] for n in ("DriveCommand", "ValveCommand", "RuntimeStatus"))
    assert dc["Enable"] == 1
    assert dc["SpeedRef"] == pytest.approx(STATE["wm_radps"], abs=0.0051)
    assert vc["ValveA"] == pytest.approx(STATE["x_m"], abs=1e-4)              # echo of the position
    assert vc["ValveB"] == pytest.approx(STATE["pA_Pa"] / 400e5, abs=1e-4)    # echo of pA
    assert rs["State"] == 2 and rs["Faults"] == 0

    # 1 kHz: DriveCommand every cycle, RuntimeStatus every 10th, counters +1 mod 16
    cycles = [h["Cycle"] for h in bench.history["RuntimeStatus"]]
    assert len(cycles) >= 10
    assert all(c % 10 == 0 for c in cycles)
    assert all(b - a == 10 for a, b in zip(cycles, cycles[1:]))
    counters = [h["Counter"] for h in bench.history["DriveCommand"]]
    assert all((b - a) % 16 == 1 for a, b in zip(counters, counters[1:]))
    n_dc = len(bench.history["DriveCommand"])
    assert n_dc == pytest.approx(10 * len(cycles), abs=20)
    # HoldValveCommand every 10th cycle too (slcan_loop leaves the hold commands 0)
    holds = bench.history["HoldValveCommand"]
    assert len(holds) == pytest.approx(len(cycles), abs=2)
    assert all(h == {"HoldValveA": 0.0, "HoldValveB": 0.0} for h in holds)
    assert bench.command()["hold_valve_a_cmd"] == 0.0 and bench.command()["hold_valve_b_cmd"] == 0.0
    assert not bench.unknown and not bench.decode_errors

    c = runtime.counters()
    # python-can's own set-up lines (C, S8, empty, O, O) reached the running driver: ignored
    for key in ("malformed", "overflow", "unknown_id", "wrong_dlc", "out_of_range", "tx_errors"):
        assert c[key] == 0, (key, c)
    assert c["rx_frames"] >= 3 * bench.steps - 3
    assert c["stale"] == 0
    assert c["tx_frames"] >= n_dc


MALFORMED = [b"garbage", b"t", b"t12", b"tXYZ3AABBCC", b"t1803AABB", b"t18050102030405FF", b"t8003000000",
             b"t1809" + b"00" * 9, b"T1234", b"d1008" + b"00" * 8, b"r18", b"\x01\x02\x03", b"F0",
             b"Hello", b" t1823000000", b"t182300 000"]


def test_malformed_lines_are_counted_and_survived(rig):
    runtime, bench = rig
    run_steps(bench, STATE, 0.05)
    before = runtime.counters()
    for line in MALFORMED:
        bench.send_raw(line + b"\r")
    bench.send_raw(b"t180" + b"5" * 200 + b"\r")          # over-long: one overflow
    bench.send_raw(b"\a")                                # an adapter's error reply
    bench.send_raw(b"z\rZ\r\rV1013\rS8\rO\r")            # acks, replies, a host's set-up: ignored
    run_steps(bench, STATE, 0.1)
    after = runtime.counters()
    assert after["malformed"] - before["malformed"] == len(MALFORMED)
    assert after["overflow"] - before["overflow"] == 1
    # BEL, a refused command, is a tx error (so is a write the pty refused because
    # a loaded machine kept the Python bench from reading: hence at least one)
    assert after["tx_errors"] - before["tx_errors"] >= 1
    assert after["unknown_id"] == before["unknown_id"]
    assert after["wrong_dlc"] == before["wrong_dlc"]
    assert after["stale"] == 0
    assert after["rx_frames"] > before["rx_frames"]
    assert bench.received["DriveCommand"]["Enable"] == 1     # still in step
    assert bench.received["ValveCommand"]["ValveA"] == pytest.approx(STATE["x_m"], abs=1e-4)


def test_wrong_dlc_unknown_id_out_of_range_are_counted_and_never_reach_the_controller(rig):
    runtime, bench = rig
    run_steps(bench, STATE, 0.05)
    before = runtime.counters()
    bench.keep_history = True
    bench.send_frame(0x180, b"\x01\x02")                  # DriveFeedback, 2 of 5 bytes
    bench.send_frame(0x181, bytes(8))                     # ChamberPressures, 8 of 4 bytes
    bench.send_frame(0x182, b"")                          # Position, 0 of 3 bytes
    bench.send_frame(0x7FF, b"\x00")                      # not in the DBC
    bench.send_frame(0x182, b"\x30\x57\x05", extended=True)  # right number, extended frame
    bench.send_frame(0x182, b"", remote=True, dlc=3)      # remote request
    bench.send("Position", strict=False, Position=1.5)    # above its 1 m range
    bench.send("ChamberPressures", strict=False, PressureA=500e5, PressureB=30e5)
    bench.send("DriveFeedback", strict=False, Speed=-327.0, Torque=0.0, Status=0)
    run_steps(bench, STATE, 0.1)
    after = runtime.counters()
    assert after["wrong_dlc"] - before["wrong_dlc"] == 3
    assert after["unknown_id"] - before["unknown_id"] == 3
    assert after["out_of_range"] - before["out_of_range"] == 3
    assert after["malformed"] == before["malformed"]
    assert after["stale"] == 0
    # the echo controller only ever saw the good values
    assert all(h["ValveA"] == pytest.approx(STATE["x_m"], abs=1e-4) for h in bench.history["ValveCommand"])
    assert all(h["ValveB"] == pytest.approx(0.3, abs=1e-4) for h in bench.history["ValveCommand"])
    assert all(h["SpeedRef"] == pytest.approx(STATE["wm_radps"], abs=0.0051)
               for h in bench.history["DriveCommand"])


def test_runtime_refuses_an_unsupported_bitrate(slcan_loop, link):
    r = subprocess.run([str(slcan_loop), link.runtime_path, "0.001", "3", "750000"],
                       capture_output=True, text=True, timeout=10)
    assert r.returncode == 2
    assert "bitrate 750000 bit/s not supported" in r.stderr


# -- socketcan ---------------------------------------------------------------------

@pytest.mark.skipif(HAVE_AF_CAN, reason="this kernel has AF_CAN: the clean failure is not observable")
def test_socketcan_driver_fails_cleanly_without_af_can(slcan_loop):
    r = subprocess.run([str(slcan_loop), "socketcan:can0"], capture_output=True, text=True, timeout=10,
                       input="q\n")
    assert r.returncode == 2
    assert "socketcan: socket(AF_CAN) failed: " in r.stderr


@needs_af_can
def test_socketcan_round_trip_on_vcan(slcan_loop):
    import can
    if not pathlib.Path("/sys/class/net/vcan0").exists():
        pytest.skip("no vcan0 (ip link add dev vcan0 type vcan && ip link set vcan0 up)")
    runtime = Runtime(slcan_loop, "socketcan:vcan0", timeout_periods=TIMEOUT_PERIODS)
    try:
        with can.Bus(interface="socketcan", channel="vcan0") as bus:
            import cantools
            db = cantools.database.load_file(str(DBC))
            pos = db.get_message_by_name("Position")
            got = None
            end = time.monotonic() + 2
            while time.monotonic() < end and got is None:
                bus.send(can.Message(arbitration_id=pos.frame_id, is_extended_id=False,
                                     data=pos.encode({"Position": 0.5})))
                msg = bus.recv(0.01)
                if msg is not None and msg.arbitration_id == 0x101:
                    vc = db.decode_message(msg.arbitration_id, msg.data)
                    if math.isclose(vc["ValveA"], 0.5, abs_tol=1e-4):
                        got = vc
            assert got is not None
    finally:
        runtime.stop()
