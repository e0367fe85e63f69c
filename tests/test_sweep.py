"""`svsdp sweep` and `--perturb`: the spread file refused before anything
runs, the draws against their distributions, a sweep on a Dask cluster of
separate processes bit for bit equal to a local one, the worst sample's
command run alone, and a perturbed plant apart from the design.

These test the sweep's machinery, not the controller: nothing depends on how
many samples fail."""
import json
import math
import os
import pathlib
import shlex
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from scipy import stats

from svsdp.config import ConfigError

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
MACHINES = CONFIGS / "spreads" / "machines.yaml"
BIN = pathlib.Path(sys.executable).parent
SVSDP = str(BIN / "svsdp")
DASK = str(BIN / "dask")
SCENARIO = "fig9-tracking"
N_SAMPLES = 8
SEED = 11


def cli(*args, expect=(0,), timeout=300):
    proc = subprocess.run([SVSDP, *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    assert proc.returncode in expect, proc.stdout + proc.stderr
    return proc


@pytest.fixture(scope="module")
def nominal_plant():
    from svsdp.sim.plant import load_params
    return load_params(CONFIGS / "plant.yaml")


@pytest.fixture(scope="module")
def plant_units():
    from svsdp.sim.plant import param_table
    return {row["key"]: row["unit"] for row in param_table()}


def same(a, b) -> bool:
    """Equal bit for bit, NaN included."""
    return np.float64(a).tobytes() == np.float64(b).tobytes()


# ---------------------------------------------------------------------------
# the spread file


def write_spread(path: pathlib.Path, edit) -> pathlib.Path:
    doc = yaml.safe_load(MACHINES.read_text())
    edit(doc)
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _unknown_key(doc):
    doc["plant"]["fluid.bulk_modulus"] = dict(doc["plant"].pop("fluid.bulk_modulus_oil"))


def _wrong_unit(doc):
    doc["plant"]["fluid.bulk_modulus_oil"].update(unit="bar", low=5250.0, high=9750.0)


def _outside_range(doc):
    doc["plant"]["fluid.air_fraction"]["high"] = 0.9      # the plant's table: air fraction <= 0.5


def _outside_range_load(doc):
    doc["scenario"]["load_force"]["low"] = -2.0e5        # beyond 250 bar on the 63 mm piston (77.9 kN)


def _low_above_high(doc):
    doc["plant"]["cylinder.leakage"].update(low=5.0e-13, high=1.0e-13)


def _unknown_distribution(doc):
    doc["plant"]["drive.damping"]["distribution"] = "gaussian"


BROKEN = {
    # case: (edit, key named, what the message must name: the offending value and unit)
    "unknown key": (_unknown_key, "plant.fluid.bulk_modulus", ["fluid.bulk_modulus", "unknown plant key"]),
    "wrong unit": (_wrong_unit, "plant.fluid.bulk_modulus_oil", ["'bar'", "'Pa'"]),
    "outside the valid range": (_outside_range, "plant.fluid.air_fraction", ["high 0.9 1", "0.5] 1"]),
    "load outside the valid range": (_outside_range_load, "scenario.load_force", ["low -200000 N"]),
    "low above high": (_low_above_high, "plant.cylinder.leakage",
                       ["low 5e-13 m^3/(s*Pa)", "high 1e-13 m^3/(s*Pa)"]),
    "unknown distribution": (_unknown_distribution, "plant.drive.damping", ["'gaussian'", "log-uniform"]),
}


@pytest.mark.parametrize("case", BROKEN)
def test_broken_spread_refused_before_any_sample(case, tmp_path, monkeypatch):
    from svsdp.sweep import engine
    from svsdp.sweep.run import run_sweep

    edit, key, words = BROKEN[case]
    path = write_spread(tmp_path / "spread.yaml", edit)
    ran = []
    monkeypatch.setattr(engine, "run", lambda *a, **k: ran.append(1) or ([], {}))
    out = tmp_path / "out"
    with pytest.raises(ConfigError) as info:
        run_sweep(SCENARIO, 4, 1, spread_yaml=path, out=out, progress=False)
    err = info.value
    assert err.file == str(path) and err.key == key, str(err)
    for word in words:
        assert word in err.reason, str(err)
    assert not ran and not out.exists()


def test_broken_spread_on_the_command_line(tmp_path):
    path = write_spread(tmp_path / "spread.yaml", _wrong_unit)
    out = tmp_path / "out"
    proc = cli("--quiet", "sweep", SCENARIO, "--samples", "3", "--seed", "1", "--spread", str(path), "--out",
               str(out), expect=(2,))
    assert f"{path}: plant.fluid.bulk_modulus_oil: unit 'bar' given, expected 'Pa'" in proc.stderr
    assert not out.exists()


def test_default_spread_matches_the_plant_table(nominal_plant, plant_units):
    """configs/spreads/machines.yaml: every key a plant key with the table's
    unit, its range about the nominal value as its note says."""
    from svsdp.sweep import spread

    s = spread.load(MACHINES, nominal_plant)
    for e in s.entries:
        if e.section == "plant":
            assert e.unit == plant_units[e.key]
            if e.distribution != "tied" and nominal_plant[e.key] > 0:
                assert e.low <= nominal_plant[e.key] <= e.high, e.name
    # the ranges of the issue, from the nominal values
    bulk = s.entry("plant.fluid.bulk_modulus_oil")
    assert (bulk.low, bulk.high) == pytest.approx((0.7 * 7.5e8, 1.3 * 7.5e8))
    air = s.entry("plant.fluid.air_fraction")
    assert air.distribution == "log-uniform" and (air.low, air.high) == pytest.approx((0.3 * 0.007, 3 * 0.007))
    assert s.entry("plant.mechanics.stribeck_friction").to == "mechanics.coulomb_friction"
    assert nominal_plant["mechanics.stribeck_friction"] - nominal_plant["mechanics.coulomb_friction"] == \
        pytest.approx(s.entry("plant.mechanics.stribeck_friction").offset)
    load = s.entry("scenario.load_force")
    assert (load.low, load.high, load.unit) == (-2.0e4, 2.0e4, "N")


# ---------------------------------------------------------------------------
# the draws


SAMPLING = """
plant:
  fluid.bulk_modulus_oil: {distribution: uniform, low: 5.25e8, high: 9.75e8, unit: Pa, ref: test}
  fluid.air_fraction: {distribution: log-uniform, low: 0.0021, high: 0.021, unit: "1", ref: test}
  mechanics.moving_mass: {distribution: normal, mean: 658.0, std: 80.0, low: 560.0, high: 700.0, unit: kg, ref: test}
  mechanics.coulomb_friction: {distribution: uniform, low: 1200.0, high: 2300.0, unit: N, ref: test}
  mechanics.stribeck_friction: {distribution: tied, to: mechanics.coulomb_friction, offset: 50.0, unit: N, ref: test}
scenario:
  load_force: {distribution: uniform, low: -2.0e4, high: 2.0e4, unit: N, ref: test}
"""


def test_draws_follow_their_distributions(tmp_path, nominal_plant):
    from svsdp.sweep import spread

    path = tmp_path / "spread.yaml"
    path.write_text(SAMPLING)
    s = spread.load(path, nominal_plant)
    n = 20000
    d = s.draw(n, 2024)
    for e in s.drawn:
        assert np.all((d[e.name] >= e.low) & (d[e.name] <= e.high)), e.name

    def unit_interval(x, low, high):
        return (x - low) / (high - low)

    bulk = d["plant.fluid.bulk_modulus_oil"]
    assert stats.kstest(unit_interval(bulk, 5.25e8, 9.75e8), "uniform").pvalue > 1e-3
    air = d["plant.fluid.air_fraction"]
    assert stats.kstest(unit_interval(np.log(air), math.log(0.0021), math.log(0.021)), "uniform").pvalue > 1e-3
    assert stats.kstest(unit_interval(air, 0.0021, 0.021), "uniform").pvalue < 1e-6   # not uniform itself
    # the truncated normal against rejection sampling of numpy's normal
    ref = np.random.default_rng(99).normal(658.0, 80.0, 400000)
    ref = ref[(ref >= 560.0) & (ref <= 700.0)]
    mass = d["plant.mechanics.moving_mass"]
    assert stats.ks_2samp(mass, ref).pvalue > 1e-3
    assert stats.kstest(unit_interval(mass, 560.0, 700.0), "uniform").pvalue < 1e-6
    assert np.array_equal(d["plant.mechanics.stribeck_friction"], d["plant.mechanics.coulomb_friction"] + 50.0)
    # independent columns
    assert abs(stats.spearmanr(bulk, d["scenario.load_force"]).statistic) < 0.05
    # the seed decides everything; sample i is the same in a shorter sweep
    again = s.draw(n, 2024)
    assert all(np.array_equal(d[k], again[k]) for k in d)
    other = s.draw(n, 2025)
    assert not any(np.array_equal(d[e.name], other[e.name]) for e in s.drawn)
    short = s.draw(100, 2024)
    assert all(np.array_equal(short[k], d[k][:100]) for k in d)


# ---------------------------------------------------------------------------
# --perturb: the plant apart from the design


PERTURB = {"fluid.bulk_modulus_oil": 5.6e8, "mechanics.moving_mass": 760.0, "valve.flow_coefficient": 1.25e-7}


def test_perturbed_plant_keeps_the_nominal_design():
    from svsdp.sim.run import run_scenario

    nominal = run_scenario(SCENARIO)
    perturbed = run_scenario(SCENARIO, perturb=PERTURB)
    for key, value in PERTURB.items():
        assert perturbed.plant_params[key] == value != nominal.plant_params[key]
    assert perturbed.design_params == nominal.plant_params
    assert perturbed.summary["design"] == nominal.summary["design"]
    assert not np.array_equal(perturbed.result["log"]["x_m"], nominal.result["log"]["x_m"])
    # --set plant.KEY changes the design as well
    both = run_scenario(SCENARIO, overrides={"plant": PERTURB})
    assert both.design_params == both.plant_params == perturbed.plant_params
    assert both.summary["design"] != nominal.summary["design"]
    assert not np.array_equal(both.result["log"]["x_m"], perturbed.result["log"]["x_m"])


def test_perturb_checked_like_set(tmp_path):
    from svsdp.sim.run import run_scenario

    with pytest.raises(ConfigError) as info:
        run_scenario(SCENARIO, perturb={"fluid.bulk_modulus": 6.1e8})
    assert info.value.key == "fluid.bulk_modulus"
    with pytest.raises(ConfigError) as info:
        run_scenario(SCENARIO, perturb={"fluid.bulk_modulus_oil": 6.1e3})
    assert info.value.key == "fluid.bulk_modulus_oil" and "6100 Pa" in info.value.reason
    with pytest.raises(ConfigError, match="--drive svsdp"):
        run_scenario(SCENARIO, perturb={"mechanics.moving_mass": 700.0}, drive="vcd")
    proc = cli("simulate", SCENARIO, "--perturb", "mechanics.moving_mass=-5", expect=(2,))
    assert "mechanics.moving_mass" in proc.stderr and "-5 kg" in proc.stderr


# ---------------------------------------------------------------------------
# sweeps: a local cluster, a cluster of separate processes


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep-local")
    cli("--quiet", "sweep", SCENARIO, "--samples", str(N_SAMPLES), "--seed", str(SEED), "--out", str(out),
        "--workers", "2", "--worst", str(N_SAMPLES))   # every sample with its command
    return out


@pytest.fixture
def dask_cluster(tmp_path):
    """A scheduler and two single-thread workers, separate processes from
    the venv, on the loopback interface; its address."""
    from distributed import Client

    scheduler_file = tmp_path / "scheduler.json"
    logs, procs = [], []

    def start(*args, name):
        logs.append(open(tmp_path / f"{name}.log", "w"))
        procs.append(subprocess.Popen([DASK, *args], stdout=logs[-1], stderr=subprocess.STDOUT, cwd=tmp_path,
                                      start_new_session=True))

    try:
        start("scheduler", "--host", "127.0.0.1", "--port", "0", "--scheduler-file", str(scheduler_file),
              "--no-dashboard", "--dashboard-address", "127.0.0.1:0", name="scheduler")
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            assert procs[0].poll() is None, (tmp_path / "scheduler.log").read_text()
            time.sleep(0.2)
        time.sleep(0.2)   # the file written whole
        for i in range(2):
            start("worker", "--nworkers", "1", "--nthreads", "1", "--scheduler-file", str(scheduler_file),
                  "--host", "127.0.0.1", "--no-dashboard", "--local-directory", str(tmp_path / f"w{i}"),
                  name=f"worker{i}")
        with Client(scheduler_file=str(scheduler_file), timeout=60) as client:
            client.wait_for_workers(2, timeout=90)
        yield json.loads(scheduler_file.read_text())["address"]
    finally:
        for proc in reversed(procs):
            with __import__("contextlib").suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in reversed(procs):
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=10)
        for log in logs:
            log.close()


def test_cluster_sweep_equals_local_bit_for_bit(local_sweep, dask_cluster, tmp_path, nominal_plant, plant_units):
    import pandas as pd

    out = tmp_path / "sweep-cluster"
    proc = cli("--quiet", "sweep", SCENARIO, "--samples", str(N_SAMPLES), "--seed", str(SEED), "--out", str(out),
               "--scheduler", dask_cluster)
    assert "on 2 workers" in proc.stdout
    local = pd.read_parquet(local_sweep / "samples.parquet")
    remote = pd.read_parquet(out / "samples.parquet")
    assert list(local.columns) == list(remote.columns)
    assert list(local["index"]) == list(range(N_SAMPLES)) == list(remote["index"])
    floats = [c for c in local.columns if local[c].dtype.kind == "f"]
    assert len(floats) >= 20
    for column in local.columns:
        a, b = local[column].to_numpy(), remote[column].to_numpy()
        if column in floats:
            assert a.tobytes() == b.tobytes(), column
        else:
            assert list(a) == list(b), column
    # the table as documented: a drawn column per spread entry with the
    # plant table's unit, within its bounds
    doc = yaml.safe_load(MACHINES.read_text())
    for key, node in doc["plant"].items():
        column = f"plant.{key} [{plant_units[key]}]"
        assert node["unit"] == plant_units[key] and column in local.columns
        if node["distribution"] != "tied":
            assert local[column].between(float(node["low"]), float(node["high"])).all(), column  # YAML 1.1: 5.25e8 is text
    assert (local["plant.mechanics.stribeck_friction [N]"]
            == local["plant.mechanics.coulomb_friction [N]"] + 50.0).all()
    assert local["scenario.load_force [N]"].between(-2.0e4, 2.0e4).all()
    from svsdp.control.controller import STATES
    assert set(local["final_state"]) <= set(STATES) | {""}   # "": diverged
    tracked = local["max_abs_tracking_error_m"].notna()
    assert (local.loc[tracked, "rms_tracking_error_m"] <= local.loc[tracked, "max_abs_tracking_error_m"]).all()


def test_worst_sample_reproduces_alone(local_sweep, tmp_path):
    import pandas as pd

    table = pd.read_parquet(local_sweep / "samples.parquet")
    summary = json.loads((local_sweep / "summary.json").read_text())
    assert summary["samples"] == N_SAMPLES and summary["seed"] == SEED
    assert summary["failures"]["any"] == int((table["failure"] != "").sum())
    worst = summary["worst"]
    assert sorted(w["index"] for w in worst) == list(range(N_SAMPLES))
    # the worst, and the worst of those that tracked (the whole loop ran)
    picks = {worst[0]["index"]: worst[0]}
    tracked = [w for w in worst if math.isfinite(w["max_abs_tracking_error_m"])]
    if tracked:
        picks.setdefault(tracked[0]["index"], tracked[0])
    for index, entry in picks.items():
        row = table[table["index"] == index].iloc[0]
        argv = entry["argv"]
        assert argv[:3] == ["svsdp", "simulate", SCENARIO] and shlex.split(entry["command"]) == argv
        # the command's values are the table's, exactly
        for flag, item in zip(argv, argv[1:]):
            if flag == "--perturb":
                key, text = item.split("=", 1)
                matches = [c for c in table.columns if c.startswith(f"plant.{key} [")]
                assert len(matches) == 1 and float(text) == row[matches[0]]
        summary_json = tmp_path / f"sample-{index}.json"
        cli("--quiet", *argv[1:], "--summary", str(summary_json), expect=(0, 1))
        alone = json.loads(summary_json.read_text())
        assert same(alone["max_abs_tracking_error_m"], row["max_abs_tracking_error_m"])
        assert same(alone["rms_tracking_error_m"], row["rms_tracking_error_m"])
        assert same(alone["final_x_m"], row["final_x_m"])
        assert alone["final_state"] == row["final_state"]
        assert " ".join(alone["faults"]) == row["faults"]


def test_sweep_outputs(local_sweep, tmp_path):
    from svsdp.sweep import report

    summary = json.loads((local_sweep / "summary.json").read_text())
    e = summary["max_abs_tracking_error_m"]
    if e["n"]:
        assert e["median"] <= e["p90"] <= e["p99"] <= e["max"]
    assert summary["wall_time_s"] > 0 and summary["workers"] == 2
    assert {s["key"] for s in summary["sensitivity"]} >= {"plant.fluid.bulk_modulus_oil", "scenario.load_force"}
    for name in ("max_error_hist", "error_vs_parameters", "sensitivity"):
        assert (local_sweep / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # --format csv keeps every double
    table = report.read_table(local_sweep / "samples.parquet")
    back = report.read_table(report.write_table(table, tmp_path, "csv"))
    for column in table.columns:
        if table[column].dtype.kind == "f":
            assert table[column].to_numpy().tobytes() == back[column].to_numpy(dtype=float).tobytes(), column
        else:
            assert [str(v) for v in table[column]] == [str(v) for v in back[column]], column


def test_trajectory_speed_is_a_controller_setting(tmp_path, nominal_plant):
    """scenario.trajectory.v_max: each sample's controller values carry it,
    and its command sets it; the plant stays nominal."""
    from svsdp.sweep import sample, spread

    path = tmp_path / "spread.yaml"
    path.write_text("scenario:\n  trajectory.v_max: {distribution: uniform, low: 0.08, high: 0.15, unit: m/s, "
                    "ref: test}\n")
    s = spread.load(path, nominal_plant)
    draws = s.draw(3, 5)
    items = sample.prepare(s, draws, CONFIGS / "plant.yaml", {}, CONFIGS / "controller.yaml",
                           CONFIGS / "scenarios" / f"{SCENARIO}.yaml")
    for item, v in zip(items, draws["scenario.trajectory.v_max"]):
        assert item.controller_values["trajectory.v_max"] == v and item.plant_params == nominal_plant
        assert item.scenario_overrides == {}
        setup = sample.Setup(SCENARIO, str(CONFIGS / "scenarios" / f"{SCENARIO}.yaml"), nominal_plant)
        argv = sample.reproduce_argv(setup, s, item.values)
        assert argv == ["svsdp", "simulate", SCENARIO, "--set", f"controller.trajectory.v_max={float(v)!r}"]
    path.write_text("scenario:\n  trajectory.v_max: {distribution: uniform, low: 0.0, high: 0.15, unit: m/s, "
                    "ref: test}\n")   # v_max > 0
    with pytest.raises(ConfigError, match=r"low 0 m/s outside the key's valid range \(0, 10\] m/s"):
        spread.load(path, nominal_plant)
