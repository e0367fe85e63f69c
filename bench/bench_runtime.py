"""Wake-up latency of the runtime's 1 kHz loop against cyclictest (rt-tests)
at the same period and priority, idle and under stress-ng CPU load, in one
command. Prints both distributions and the ratio; asserts nothing."""
import json
import pathlib
import re
import subprocess
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
from runtime_util import RUNTIME, write_config  # noqa: E402

SECONDS = 30
PRIORITY = 80


def cyclictest(seconds: int) -> dict:
    """cyclictest -p80 -i1000 -m for `seconds`; its histogram -> percentiles."""
    proc = subprocess.run(["cyclictest", "-m", "-q", f"-p{PRIORITY}", "-i1000", f"-l{seconds * 1000}",
                           "-h20000", "-t1"], capture_output=True, text=True, check=True)
    bins = {}
    for line in proc.stdout.splitlines():
        match = re.match(r"^(\d+)\s+(\d+)$", line.strip())
        if match:
            bins[int(match.group(1))] = int(match.group(2))
    total = sum(bins.values())
    maximum = int(re.search(r"# Max Latencies:\s+(\d+)", proc.stdout).group(1))

    def quantile(q):
        seen = 0
        for us in sorted(bins):
            seen += bins[us]
            if seen >= q * total:
                return (us + 1) * 1e-6
        return maximum * 1e-6

    return {"p50_s": quantile(0.5), "p99_s": quantile(0.99), "p999_s": quantile(0.999), "max_s": maximum * 1e-6,
            "overruns": None}


def runtime(seconds: int, tmp: pathlib.Path) -> dict:
    cfg = write_config(tmp, {("dds", "enabled"): False, ("cycle", "progress_period"): 0.0,
                             ("realtime", "sched_priority"): PRIORITY})
    out = tmp / "summary.json"
    subprocess.run([str(RUNTIME), "--config", str(cfg), "--io", "sim", "--duration", str(seconds),
                    "--summary", str(out)], capture_output=True, text=True, check=True)
    info = json.loads(out.read_text())
    return {"p50_s": info["latency_p50_s"], "p99_s": info["latency_p99_s"], "p999_s": info["latency_p999_s"],
            "max_s": info["latency_max_s"], "overruns": info["overruns"], "rt_active": info["rt_active"]}


def show(name, d):
    over = "" if d["overruns"] is None else f"  overruns {d['overruns']}"
    print(f"  {name:22s} p50 {d['p50_s'] * 1e6:7.1f} us  p99 {d['p99_s'] * 1e6:7.1f} us  "
          f"p99.9 {d['p999_s'] * 1e6:7.1f} us  max {d['max_s'] * 1e6:8.1f} us{over}")


def main():
    print(f"runtime latency benchmark: {SECONDS} s at 1 kHz, SCHED_FIFO {PRIORITY}, against cyclictest")
    with tempfile.TemporaryDirectory() as folder:
        tmp = pathlib.Path(folder)
        for load in ("idle", "stress-ng --cpu 2"):
            stress = None
            if load != "idle":
                stress = subprocess.Popen(["stress-ng", "--cpu", "2", "--timeout", f"{2 * SECONDS + 10}s", "--quiet"])
            try:
                ours, ref = runtime(SECONDS, tmp), cyclictest(SECONDS)
            finally:
                if stress:
                    stress.terminate()
                    stress.wait()
            print(f" {load}:")
            show("svsdp-runtime --io sim", ours)
            show("cyclictest", ref)
            print(f"  ratio p99.9 runtime/cyclictest: {ours['p999_s'] / ref['p999_s']:.2f}   (target <= 1.2; "
                  f"zero overruns idle; rt_active {ours['rt_active']})")


if __name__ == "__main__":
    main()
