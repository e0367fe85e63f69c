"""svsdp-runtime --io sim as a real process: the fig. 9 program in real time."""
import signal
import time

import pytest

from runtime_util import run_runtime, start_runtime, stop, summary, write_config

SUMMARY_KEYS = {"cycles", "overruns", "period_s", "latency_p50_s", "latency_p99_s", "latency_p999_s",
                "latency_max_s", "exec_max_s", "rt_active", "max_abs_tracking_error_m", "min_pA_Pa",
                "min_pB_Pa", "final_state", "fault_reasons"}


def test_sim_runs_the_program_and_tracks(tmp_path):
    """Six seconds of the fig. 9 program: pressurizing, then the first move.
    Criterion: the fig. 9 one (max tracking error <= 0.5 mm); exit 0."""
    cfg = write_config(tmp_path, {("dds", "enabled"): False})
    out = tmp_path / "summary.json"
    proc = run_runtime(["--config", str(cfg), "--io", "sim", "--duration", "6", "--summary", str(out)])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    info = summary(out)
    assert SUMMARY_KEYS <= set(info)
    assert info["period_s"] == pytest.approx(1e-3)
    # 6 s plus the controlled stop (cycles a stalled machine made the runtime skip are skipped_cycles)
    assert 5900 <= info["cycles"] + info["skipped_cycles"] <= 6700
    assert info["state_at_stop"] == "TRACKING" and info["final_state"] == "DISABLED"
    assert info["fault_reasons"] == []
    assert 0 < info["max_abs_tracking_error_m"] <= 0.5e-3
    assert info["min_pA_Pa"] > 5e5 and info["min_pB_Pa"] > 5e5
    assert 0 < info["latency_p50_s"] <= info["latency_p99_s"] <= info["latency_p999_s"] <= info["latency_max_s"]
    assert info["exec_max_s"] > 0                    # (its size is make bench's: a shared machine stalls)
    lines = [line for line in proc.stdout.splitlines() if line.startswith("t ")]
    assert len(lines) >= 5                           # one progress line per second
    assert "bar" in lines[-1] and "mm" in lines[-1]
    assert "summary:" in proc.stdout and "latency p99.9" in proc.stdout


def test_sigterm_gives_a_controlled_stop(tmp_path):
    cfg = write_config(tmp_path, {("dds", "enabled"): False, ("cycle", "duration"): 0.0})
    out = tmp_path / "summary.json"
    proc = start_runtime(["--config", str(cfg), "--io", "sim", "--summary", str(out)])
    time.sleep(3.0)
    code, stdout, stderr = stop(proc, signal.SIGTERM)
    assert code == 0, stdout + stderr
    info = summary(out)
    assert info["state_at_stop"] in ("PRESSURIZING", "READY", "TRACKING")
    assert info["final_state"] == "DISABLED"
    assert 2500 < info["cycles"] < 4500


def test_bad_duration_is_a_usage_error():
    proc = run_runtime(["--duration", "-1"])
    assert proc.returncode == 2 and "--duration" in proc.stderr and "expected" in proc.stderr


def test_unknown_io_is_a_usage_error(tmp_path):
    cfg = write_config(tmp_path, {("dds", "enabled"): False})
    proc = run_runtime(["--config", str(cfg), "--io", "carrier-pigeon"])
    assert proc.returncode == 2 and "carrier-pigeon" in proc.stderr and "expected" in proc.stderr


def test_refused_realtime_is_reported_and_fatal_when_required(tmp_path):
    """A CPU that does not exist: the thread cannot be pinned. The runtime runs
    without (rt_active false, said on stderr and in the summary), and exits 2
    when realtime.required is true."""
    cfg = write_config(tmp_path, {("dds", "enabled"): False, ("realtime", "cpu"): 999})
    out = tmp_path / "summary.json"
    proc = run_runtime(["--config", str(cfg), "--duration", "0.3", "--summary", str(out)])
    assert proc.returncode == 0, proc.stderr
    assert "rt_active: false" in proc.stderr and "CPU 999" in proc.stderr
    assert summary(out)["rt_active"] is False
    strict = write_config(tmp_path, {("dds", "enabled"): False, ("realtime", "cpu"): 999,
                                     ("realtime", "required"): True}, name="strict.yaml")
    proc = run_runtime(["--config", str(strict), "--duration", "0.3"])
    assert proc.returncode == 2 and "realtime.required" in proc.stderr and str(strict) in proc.stderr
