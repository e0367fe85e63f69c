"""Fault reactions of svsdp-runtime over SLCAN, measured with the
deterministic rig (build/tests/slcan_rig, lock-step with the runtime's
frames) and the configured input timeout (configs/runtime.yaml, 3 periods):
for each fault TRIALS trials in one runtime, each during a cruising move:

  detection  the runtime's cycle that latched the fault (status
             fault_time_s, CLOCK_MONOTONIC) - the moment the faulty frames
             went out (the rig's "effect": the runtime's DriveCommand of
             that cycle arrived)
  safe       the first DriveCommand with Enable = 0 - the same moment

and DISABLE under a command flood: from the DISABLE's write (after 10 kHz of
RESUME commands for 0.2 s, the flood still running) to the first disabled
DriveCommand, in cycles. A trial in which the runtime faulted before the
injection (a frame late on this shared machine) is repeated and counted
(false faults), up to FALSE_FAULTS_MAX for a fault.
Prints the table; asserts nothing."""
from __future__ import annotations

import os
import pathlib
import statistics
import sys
import tempfile
import threading
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "harness"))

from svsdp.testing.runtime import start_runtime  # noqa: E402

TRIALS = int(os.environ.get("BENCH_TRIALS", "20"))
FALSE_FAULTS_MAX = 5 * TRIALS    # a machine this noisy tells nothing more: report what was measured
PERIOD_S = 1e-3
TIMEOUT_PERIODS = 3
FAULTS = [  # name, rig injection, the fault it should latch, target
    ("sensor loss (position)", "drop position", "STALE_INPUT", f"<= timeout + 1 cycle = {TIMEOUT_PERIODS + 1} ms"),
    ("out-of-range pressure", "pressure_a 350e5", "PRESSURE_RANGE", "<= timeout + 1 cycle"),  # (and its rate)
    ("drive fault bit", "drive_fault 1", "DRIVE_FAULT", "<= timeout + 1 cycle"),
    ("frozen position, moving", "freeze position", "POSITION_FROZEN", "<= 50 ms"),
]


def after(client, cid, states, timeout_s=30.0):
    """The first status that has seen command cid and is in one of states."""
    return client.wait_for(lambda s: s.last_command_id == cid and s.state_name in states, timeout_s)


def to_fault_free_motion(rt):
    """ENABLE, MOVE_TO the far end and cruise; False when a fault came first."""
    c = rt.client
    target = 0.1 if rt.rig.report()["x_m"] > 0.35 else 0.6
    status = after(c, c.send_command("ENABLE"), ("READY", "FAULT"))
    if status.state_name == "READY":
        status = after(c, c.send_command("MOVE_TO", target), ("TRACKING", "FAULT"), 5.0)
    if status.state_name == "TRACKING":
        time.sleep(0.45)                                 # cruising (0.125 m/s)
        status = c.wait_for(lambda s: s.t_s > 0, 1.0)
    if status.state_name != "TRACKING" or status.faults:
        print(f"    (a fault before the injection: {status.state_name} {status.fault_reasons})", file=sys.stderr)
        return False
    return True


def back_to_disabled(rt):
    """Clear the injection; DISABLE, and RESET_FAULT once the inputs allow."""
    rt.rig.clear()
    time.sleep(0.05)
    c = rt.client
    cid = c.send_command("DISABLE")                      # a stop: never refused, never queued
    state = after(c, cid, ("DISABLED", "FAULT"), 5.0).state_name
    for _ in range(10):
        if state == "DISABLED":
            return
        cid = c.send_command("RESET_FAULT")
        state = c.wait_for(lambda s, cid=cid: s.last_command_id == cid, 5.0).state_name
        time.sleep(0.05)
    raise RuntimeError(f"no way back to DISABLED: {c.latest_status()}")


def trials(rt, injection, fault):
    detect, safe, false_faults = [], [], 0
    while len(detect) < TRIALS and false_faults < FALSE_FAULTS_MAX:
        if not to_fault_free_motion(rt):
            false_faults += 1
            back_to_disabled(rt)
            continue
        effect = rt.rig.inject(injection)
        safe_event = rt.rig.wait_safe()
        status = rt.client.wait_for(lambda s: s.state_name == "FAULT", 5.0)
        if fault not in status.fault_reasons.split(","):  # another fault first: a late frame, say
            print(f"    (another fault than {fault}: {status.fault_reasons})", file=sys.stderr)
            false_faults += 1
            back_to_disabled(rt)
            continue
        detect.append(status.fault_time_s - effect["t_ns"] * 1e-9)
        safe.append((safe_event["t_ns"] - effect["t_ns"]) * 1e-9)
        back_to_disabled(rt)
    return detect, safe, false_faults


def flood_trials(rt):
    c = rt.client
    cycles = []
    def enable():
        while after(c, c.send_command("ENABLE"), ("READY", "FAULT")).state_name != "READY":
            back_to_disabled(rt)

    enable()
    for i in range(TRIALS):
        stop = threading.Event()
        sent = [0]

        def flood():
            k = 0
            t0 = time.monotonic()
            while not stop.is_set():
                due = int((time.monotonic() - t0) * 10_000)       # 10 kHz on average
                while k < due:
                    c.send_command("RESUME", id=1_000_000 + k)
                    k += 1
                time.sleep(0.0005)
            sent[0] = k

        thread = threading.Thread(target=flood, daemon=True)
        thread.start()
        time.sleep(0.2)
        rt.rig.inject("watch")
        t_ns = time.monotonic_ns()
        c.send_command("DISABLE", id=900_000 + i)
        safe = rt.rig.wait_safe()
        stop.set()
        thread.join()
        cycles.append((safe["t_ns"] - t_ns) * 1e-9 / PERIOD_S)
        if c.wait_for(lambda s: s.state_name in ("DISABLED", "FAULT"), 5.0).state_name == "FAULT":
            back_to_disabled(rt)
        enable()
    status = c.latest_status()
    return cycles, status.command_rejections


def ms(values):
    if not values:
        return "    n/a     n/a"
    return f"{statistics.median(values) * 1e3:7.2f} {max(values) * 1e3:7.2f}"


def main():
    print(f"fault reactions over SLCAN (deterministic rig, input timeout {TIMEOUT_PERIODS} periods of "
          f"{PERIOD_S * 1e3:g} ms), {TRIALS} trials each; times in ms (median, max)")
    print(f"  {'fault':26s} {'detection':>15s} {'safe output':>15s}  false faults  target")
    with tempfile.TemporaryDirectory() as folder:
        tmp = pathlib.Path(folder)
        for name, injection, fault, target in FAULTS:
            with start_runtime(tmp / name.split()[0], "slcan", initial=(0.3, 17.3e5, 25e5),
                               edits={"io.input_timeout_periods": TIMEOUT_PERIODS}) as rt:
                detect, safe, false_faults = trials(rt, injection, fault)
            print(f"  {name:26s} {ms(detect):>15s} {ms(safe):>15s}  {false_faults:12d}  {target}"
                  f"{'' if len(detect) == TRIALS else f'  ({len(detect)} trials)'}")
        with start_runtime(tmp / "flood", "slcan", initial=(0.3, 17.3e5, 25e5),
                           edits={"io.input_timeout_periods": TIMEOUT_PERIODS}) as rt:
            cycles, rejections = flood_trials(rt)
        print(f"  {'DISABLE in a 10 kHz flood':26s} {'':>15s} "
              f"{statistics.median(cycles):7.2f} {max(cycles):7.2f}  cycles from the write   target <= 2 cycles")
        print(f"    the flood: {rejections}")


if __name__ == "__main__":
    main()
