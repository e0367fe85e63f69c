"""End to end over SLCAN: svsdp-runtime (--io slcan:PTY) against the
deterministic rig (build/tests/slcan_rig: the plant one control period per
DriveCommand frame, lock-step, so no Python clock races the runtime's),
commands over DDS. The input timeout is svsdp.testing.runtime's
SLCAN_INPUT_TIMEOUT_PERIODS (a pty's kernel worker thread can delay a frame
by a few ms on a shared machine; the reactions are checked against it).

Each fault: the reaction, its name, the safe outputs on the bus, and the
time from the moment the faulty frames went out ("effect", CLOCK_MONOTONIC)
to the runtime latching the fault (status fault_time_s) and to the first
DriveCommand with Enable = 0 ("safe"). The reactions are checked in the
runtime's cycles (the rig counts its DriveCommand frames), not in wall time
(a loaded machine stalls the runtime too); `make bench` measures the times
over many trials."""
import time

import pytest

from svsdp.testing.runtime import SLCAN_INPUT_TIMEOUT_PERIODS as TIMEOUT_PERIODS, start_runtime

PERIOD_S = 1e-3
SAFE_A = SAFE_B = 0.0        # configs/controller.yaml supervisor.safe_valve_*_cmd


def wait_state(client, name, timeout_s):
    """Wait for a controller state; on a timeout, say where the runtime is."""
    try:
        return client.wait_for(lambda s: s.state_name == name, timeout_s)
    except TimeoutError:
        last = client.latest_status()
        raise AssertionError(f"no {name} within {timeout_s} s; last status: "
                             f"{last.state_name if last else None} {last.fault_reasons if last else ''}") from None


@pytest.fixture
def slcan(tmp_path):
    handles = []

    def start(**options):
        options.setdefault("initial", (0.30, 17.3e5, 25.0e5))
        handle = start_runtime(tmp_path / f"rt{len(handles)}", "slcan", **options)
        handles.append(handle)
        return handle

    yield start
    for h in handles:
        h.close()


def ready_and_moving(rt, target=0.55):
    rt.client.send_command("ENABLE")
    wait_state(rt.client, "READY", 30.0)
    rt.client.send_command("MOVE_TO", target)
    wait_state(rt.client, "TRACKING", 5.0)
    time.sleep(0.6)          # cruising at v_max


def assert_safe(event):
    """The safe DriveCommand and the same cycle's ValveCommand."""
    assert event["speed_ref"] == 0.0
    assert event["valve_a"] == SAFE_A and event["valve_b"] == SAFE_B


def fault_after(rt, effect, name, timeout_s=5.0):
    status = rt.client.wait_for(lambda s: s.state_name == "FAULT", timeout_s)
    assert name in status.fault_reasons.split(","), status.fault_reasons
    assert status.fault_time_s >= effect["t_ns"] * 1e-9          # not before the faulty frames went out
    return status


def test_nothing_moves_before_every_input_has_arrived(slcan):
    rt = slcan(silent=True)
    time.sleep(1.5)                                    # a bus where nothing answers for 1.5 s
    cid = rt.client.send_command("ENABLE")
    status = rt.client.wait_for(lambda s: s.last_command_id == cid and s.commands_rejected >= 1, 5.0)
    assert "INPUTS_NOT_READY" in status.last_rejection   # after io.enable_wait
    assert status.state_name == "DISABLED" and status.stale_inputs == "DRIVE,PRESSURES,POSITION"
    rig = rt.rig.report()
    assert rig["drive_commands"] > 1500                 # the runtime was talking all along ...
    assert rig["blind_enable"] == 0 and rig["blind_speed"] == 0 and rig["blind_valve"] == 0   # ... safely
    assert rig["enable"] == 0 and rig["speed_ref"] == 0.0
    # the sensors come up: an ENABLE sent just before is held (io.enable_wait) and then taken
    cid = rt.client.send_command("ENABLE")
    time.sleep(0.1)
    rt.rig.inject("talk")
    wait_state(rt.client, "READY", 30.0)
    status = rt.client.latest_status()
    assert status.commands_accepted == 1 and status.stale_inputs == "" and status.drive_status & 1
    assert rt.stop() == 0


def test_enable_move_and_disable_through_the_bus(slcan):
    rt = slcan()
    rt.client.send_command("ENABLE")
    wait_state(rt.client, "READY", 30.0)
    rt.client.take_telemetry()
    rt.client.send_command("MOVE_TO", 0.40)
    wait_state(rt.client, "TRACKING", 5.0)
    wait_state(rt.client, "READY", 30.0)
    moving = [t for t in rt.client.take_telemetry() if t.state == 3]
    assert len(moving) > 50
    worst = max(abs(t.x_ref_m - t.x_m) for t in moving)
    # the same move on --io sim: 0.64 mm (the breakaway from rest after
    # pressurizing at 0.30 m); frames a cycle late on a loaded machine add
    # a little (0.82 mm seen)
    assert worst <= 1.0e-3, worst
    assert abs(rt.rig.report()["x_m"] - 0.40) < 1e-3    # the rig's cylinder really moved
    status = rt.client.latest_status()
    assert status.faults == 0 and status.wrong_dlc == 0 and status.malformed == 0 and status.input_timeouts == 0
    rt.client.send_command("DISABLE")
    wait_state(rt.client, "DISABLED", 5.0)
    assert rt.stop() == 0, rt.stderr
    info = rt.summary()
    assert info["io"] == "slcan" and info["rx_frames"] > 3000 and info["tx_frames"] > 2000


@pytest.mark.parametrize("lost", ["position", "pressures", "drive"])
def test_a_lost_sensor_faults_within_the_timeout_with_safe_commands(slcan, lost):
    rt = slcan()
    ready_and_moving(rt)
    effect = rt.rig.inject(f"drop {lost}")
    safe = rt.rig.wait_safe()
    status = fault_after(rt, effect, "STALE_INPUT")
    assert status.stale_inputs == {"position": "POSITION", "pressures": "PRESSURES", "drive": "DRIVE"}[lost]
    assert TIMEOUT_PERIODS <= safe["frames"] <= TIMEOUT_PERIODS + 2, safe   # cycles from the first missing frame
    assert_safe(safe)
    # latched until reset, and the reset waits for the sensor
    cid = rt.client.send_command("RESET_FAULT")
    st = rt.client.wait_for(lambda s: s.last_command_id == cid and "INPUTS_NOT_READY" in s.last_rejection, 5.0)
    assert st.state_name == "FAULT"
    rt.rig.clear()
    time.sleep(0.1)
    assert rt.client.latest_status(1.0).state_name == "FAULT"
    rt.client.send_command("RESET_FAULT")
    wait_state(rt.client, "DISABLED", 5.0)
    assert rt.stop() == 0


def test_an_implausible_pressure_faults_in_the_cycle_it_arrives(slcan):
    rt = slcan()
    ready_and_moving(rt)
    effect = rt.rig.inject("pressure_a 350e5")        # inside the DBC range, above supervisor.pressure_max
    safe = rt.rig.wait_safe()
    fault_after(rt, effect, "PRESSURE_RANGE")
    assert safe["frames"] <= 2                         # the next cycle reads it and is safe
    assert_safe(safe)


def test_a_pressure_outside_the_dbc_range_is_counted_and_goes_stale(slcan):
    rt = slcan()
    ready_and_moving(rt)
    effect = rt.rig.inject("pressure_a 500e5")        # the rig clips to the DBC's 400 bar: plausibility
    fault_after(rt, effect, "PRESSURE_RANGE")
    rt.rig.clear()
    time.sleep(0.05)                                   # past the jump back (a PRESSURE_RATE for one sample)
    rt.client.send_command("RESET_FAULT")
    wait_state(rt.client, "DISABLED", 5.0)
    before = rt.client.latest_status().out_of_range
    rt.rig.send("raw t1814FFFFFFFF")                    # PressureA raw 0xFFFF: above the DBC range
    st = rt.client.wait_for(lambda s: s.out_of_range > before, 5.0)
    assert st.state_name == "DISABLED"                 # dropped whole, counted


def test_the_drive_fault_bit_faults_at_once(slcan):
    rt = slcan()
    ready_and_moving(rt)
    effect = rt.rig.inject("drive_fault 1")
    safe = rt.rig.wait_safe()
    status = fault_after(rt, effect, "DRIVE_FAULT")
    assert safe["frames"] <= 2
    assert_safe(safe)
    assert status.drive_status & 2
    # ENABLE is refused while the drive reports its fault
    rt.client.send_command("RESET_FAULT")
    st = rt.client.wait_for(lambda s: "FAULT_PRESENT" in s.last_rejection, 5.0)
    assert st.state_name == "FAULT"


def test_a_power_stage_that_never_reports_enabled_faults(slcan):
    rt = slcan()
    rt.rig.inject("power_stage 0")
    rt.client.send_command("ENABLE")
    status = rt.client.wait_for(lambda s: s.state_name == "FAULT", 5.0)
    assert "DRIVE_NOT_READY" in status.fault_reasons
    assert rt.rig.report()["enable"] == 0


def test_a_frozen_position_while_moving_faults_within_50_ms(slcan):
    rt = slcan()
    ready_and_moving(rt)
    effect = rt.rig.inject("freeze position")
    safe = rt.rig.wait_safe()
    status = fault_after(rt, effect, "POSITION_FROZEN")
    assert safe["frames"] * PERIOD_S <= 0.05, safe        # within 50 ms of the runtime's time
    assert_safe(safe)
    assert "FOLLOWING_ERROR" not in status.fault_reasons   # caught long before the following error


def test_noise_on_the_line_is_counted_without_delaying_frames(slcan):
    rt = slcan()
    rt.client.send_command("ENABLE")
    wait_state(rt.client, "READY", 30.0)
    for _ in range(3):
        rt.rig.inject("garbage 20000")
        time.sleep(0.2)
    status = rt.client.latest_status(1.0)
    assert status.state_name == "READY" and status.faults == 0 and status.input_timeouts == 0
    assert status.malformed >= 3 * 20000 // 17
    before = status
    rt.rig.send("raw t181101")                         # ChamberPressures with DLC 1
    rt.rig.send("raw t7F00")                           # an ID the DBC does not define
    st = rt.client.wait_for(lambda s: s.wrong_dlc > before.wrong_dlc and s.unknown_id > before.unknown_id, 5.0)
    assert st.state_name == "READY"


def test_the_program_does_not_start_on_real_io_without_autostart(slcan):
    rt = slcan(autostart=True)                         # program_autostart: true, as in configs/runtime.yaml
    time.sleep(1.5)
    status = rt.client.latest_status(1.0)
    assert status.state_name == "DISABLED" and rt.rig.report()["enable"] == 0
    assert rt.stop() == 0
    assert rt.summary()["autostart"] is False
    rt2 = slcan(autostart=True, args=["--autostart"])  # the operator asks for it explicitly
    wait_state(rt2.client, "READY", 30.0)


def test_a_flood_of_commands_does_not_delay_disable(slcan):
    # the flood loads this machine too: a longer input timeout, since what
    # is timed here is the DISABLE, not the inputs
    rt = slcan(edits={"io.input_timeout_periods": 200})
    rt.client.send_command("ENABLE")
    wait_state(rt.client, "READY", 30.0)
    start = time.monotonic()
    for i in range(3000):                               # as fast as Python writes: over the rate limit
        rt.client.send_command("RESUME", id=10_000 + i)
    elapsed = time.monotonic() - start
    rt.rig.inject("watch")                             # watch for the safe frame from now on
    rt.client.send_command("DISABLE", id=99_999)
    rt.rig.wait_safe()                                 # (make bench: how many cycles after the write)
    status = wait_state(rt.client, "DISABLED", 5.0)
    st = rt.client.wait_for(lambda s: s.commands_rejected + s.commands_accepted >= 3002, 10.0)
    counts = dict(item.split("=") for item in st.command_rejections.split())
    assert int(counts["RATE_LIMITED"]) > 2000
    # what passed the limit (a burst of 10, then 100/s) reached the controller: refused in READY
    assert int(counts["NOT_IN_THIS_STATE"]) <= 10 + 100 * elapsed + 2
    assert st.commands_accepted == 2                      # ENABLE, DISABLE