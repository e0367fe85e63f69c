"""Wake-up latency of the runtime's 1 kHz loop against cyclictest (rt-tests)
at the same period, priority and CPU, idle and under stress-ng CPU load, in
one command. This machine is shared and its stalls come and go, so each is
measured in ROUNDS alternating runs of SECONDS and the medians compared.
Prints the distributions and the ratios; asserts nothing."""
import json
import os
import pathlib
import re
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
from runtime_util import RUNTIME, write_config  # noqa: E402

SECONDS = int(os.environ.get("BENCH_SECONDS", "5"))
ROUNDS = int(os.environ.get("BENCH_ROUNDS", "6"))
PRIORITY = 80
CPU = (os.cpu_count() or 1) - 1


def cyclictest(seconds: int) -> dict:
    """cyclictest -p80 -i1000 -m on CPU for `seconds`; its histogram -> percentiles."""
    proc = subprocess.run(["cyclictest", "-m", "-q", f"-p{PRIORITY}", "-i1000", f"-l{seconds * 1000}",
                           "-h20000", "-t1", f"-a{CPU}"], capture_output=True, text=True, check=True)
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
                             ("realtime", "sched_priority"): PRIORITY, ("realtime", "cpu"): CPU})
    out = tmp / "summary.json"
    subprocess.run([str(RUNTIME), "--config", str(cfg), "--io", "sim", "--duration", str(seconds),
                    "--summary", str(out)], capture_output=True, text=True, check=True)
    info = json.loads(out.read_text())
    return {"p50_s": info["latency_p50_s"], "p99_s": info["latency_p99_s"], "p999_s": info["latency_p999_s"],
            "max_s": info["latency_max_s"], "overruns": info["overruns"], "rt_active": info["rt_active"]}


def median(runs: list[dict]) -> dict:
    out = {k: statistics.median(r[k] for r in runs) for k in ("p50_s", "p99_s", "p999_s", "max_s")}
    out["overruns"] = None if runs[0]["overruns"] is None else [r["overruns"] for r in runs]
    return out


def show(name, d):
    over = "" if d["overruns"] is None else f"  overruns {d['overruns']}"
    print(f"  {name:22s} p50 {d['p50_s'] * 1e6:7.1f} us  p99 {d['p99_s'] * 1e6:7.1f} us  "
          f"p99.9 {d['p999_s'] * 1e6:7.1f} us  max {d['max_s'] * 1e6:8.1f} us{over}")


def main():
    print(f"runtime latency benchmark: {ROUNDS} x {SECONDS} s each at 1 kHz, SCHED_FIFO {PRIORITY}, CPU {CPU}, "
          "against cyclictest (medians of the rounds)")
    with tempfile.TemporaryDirectory() as folder:
        tmp = pathlib.Path(folder)
        for load in ("idle", "stress-ng --cpu 2"):
            stress = None
            if load != "idle":
                stress = subprocess.Popen(["stress-ng", "--cpu", "2", "--timeout",
                                           f"{2 * ROUNDS * SECONDS + 10}s", "--quiet"])
            ours, ref = [], []
            try:
                for _ in range(ROUNDS):
                    ours.append(runtime(SECONDS, tmp))
                    ref.append(cyclictest(SECONDS))
            finally:
                if stress:
                    stress.terminate()
                    stress.wait()
            a, b = median(ours), median(ref)
            print(f" {load}:")
            show("svsdp-runtime --io sim", a)
            show("cyclictest", b)
            print(f"  ratio p99.9 runtime/cyclictest: {a['p999_s'] / b['p999_s']:.2f}   (target <= 1.2); "
                  f"cyclictest max {b['max_s'] * 1e3:.1f} ms: a stall that long misses cycles whatever runs; "
                  f"rt_active {ours[0]['rt_active']}")


if __name__ == "__main__":
    main()
