"""Controller benchmark: ns and instructions per svsdp_controller_step on a
recorded fig. 9 run, the state size, and the Cortex-M4F code size. Prints
numbers against the targets; asserts nothing (the machines are shared)."""
import pathlib
import re
import subprocess
import sys
import tempfile

import numpy as np


from svsdp.sim.run import run_scenario

ROOT = pathlib.Path(__file__).resolve().parents[1]
REPLAY = ROOT / "build" / "bench" / "controller_replay"


def record_inputs(tmp: pathlib.Path):
    """Run fig. 9 once and store what svsdp_controller_step saw each cycle."""
    run = run_scenario("fig9-tracking")
    from svsdp.control import controller as cm
    ctrl = cm.Controller(run.plant_params, run.controller_values)
    ffi = ctrl.ffi
    log, period = run.result["log"], run.scenario.control_period_s
    inputs = ffi.new("svsdp_controller_inputs_t[]", len(log))
    enabled = run.result["controller"]["drive_enable"]
    for k in range(len(log)):
        i = inputs[k]
        i.x_m, i.pA_Pa, i.pB_Pa, i.wm_radps = (float(log[f][k]) for f in ("x_m", "pA_Pa", "pB_Pa", "wm_radps"))
        i.dt_s = period
        # the drive as the rollout reports it: its power stage follows last
        # cycle's enable (without it the replay faults DRIVE_NOT_READY after
        # the enable timeout and measures the FAULT path)
        i.drive_status = ((cm.DRIVE_ENABLED if k > 0 and enabled[k - 1] else 0)
                          | (cm.DRIVE_LIMIT if log["drive_limited"][k] else 0))
    # the requests at the cycles the run issued them
    for row in run.result["requests"]:
        k = int(round(row["t_s"] / period))
        inputs[k].request = cm.REQUESTS[row["request"]]
        inputs[k].target_m = row["target_m"]
    (tmp / "params.bin").write_bytes(bytes(ffi.buffer(ctrl.params)))
    (tmp / "inputs.bin").write_bytes(bytes(ffi.buffer(inputs)))
    return len(log), float(np.sum(run.result["controller"]["wm_ref_radps"]))


def instructions(args, function, n):
    """Instructions per cycle in `function` (callgrind, deterministic)."""
    with tempfile.TemporaryDirectory() as folder:
        out = pathlib.Path(folder) / "callgrind.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                        f"--toggle-collect={function}", *args], capture_output=True, text=True, check=True)
        return int(re.search(r"^summary:\s+(\d+)", out.read_text(), re.M).group(1)) / n


def main():
    with tempfile.TemporaryDirectory() as folder:
        tmp = pathlib.Path(folder)
        n, wm_sum = record_inputs(tmp)
        args = [str(REPLAY), str(tmp / "params.bin"), str(tmp / "inputs.bin")]
        timed = min((subprocess.run(args + ["20"], capture_output=True, text=True, check=True).stdout
                     for _ in range(5)), key=lambda s: float(re.search(r"ns_per_step (\S+)", s).group(1)))
        ns = float(re.search(r"ns_per_step (\S+)", timed).group(1))
        once = subprocess.run(args + ["1"], capture_output=True, text=True, check=True).stdout
        checksum = float(re.search(r"checksum (\S+)", once).group(1))
        size = int(re.search(r"sizeof_state (\d+)", timed).group(1))
        raw = instructions(args + ["1", "raw"], "svsdp_controller_step", n)
        plc = instructions(args + ["1", "plcopen"], "plc_cycle", n)
        sums = [re.search(r"checksum (\S+)", subprocess.run(args + ["1", mode], capture_output=True, text=True,
                                                            check=True).stdout).group(1) for mode in ("raw", "plcopen")]
    print(f"controller benchmark: fig9-tracking replay, {n} cycles")
    same = abs(checksum - wm_sum) <= 1e-5 * max(1.0, abs(wm_sum))
    print(f"  replay {'reproduces' if same else 'DOES NOT reproduce'} the run's speed references "
          f"(sum {checksum:.6g} rad/s against {wm_sum:.6g} rad/s)")
    print(f"  host: {ns:8.1f} ns per svsdp_controller_step (best of 5 x 20 replays)")
    print(f"  host: {raw:8.0f} instructions per step (callgrind, deterministic)   target <= 1600")
    print(f"  host: {plc:8.0f} instructions per cycle through the PLCopen layer (MC_Power + MC_MoveAbsolute")
    print(f"        + MC_ReadStatus + svsdp_mc_axis_step): the layer {plc - raw:.0f}   target <= 1600 in all")
    print(f"        same speed commands as the raw replay: {'yes' if sums[0] == sums[1] else 'NO ' + ' vs '.join(sums)}")
    print(f"  sizeof(svsdp_controller_state_t) = {size} bytes                          target <= 1024")


if __name__ == "__main__":
    sys.exit(main())
