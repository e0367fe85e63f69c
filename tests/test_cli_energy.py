"""The energy and load-hold commands end to end: simulate with a hold
(summary keys, MCAP power channels, the load-hold figure), the VCD drive,
`analyze power`, and `report` recomputing the energy figures from the log."""
import json
import pathlib
import subprocess
import sys

import pytest
from mcap.reader import make_reader

SVSDP = str(pathlib.Path(sys.executable).with_name("svsdp"))
ENERGY_KEYS = {"energy_in_J", "energy_out_J", "hold_power_W", "hold_drift_m"}
POWER_FIELDS = {"pump_torque_Nm", "copper_loss_W", "pump_power_W", "electrical_power_W",
                "hydraulic_output_power_W", "p_line_a_Pa", "p_line_b_Pa", "hold_a_opening", "hold_b_opening"}


def run(*args, expect=0):
    proc = subprocess.run([SVSDP, "--quiet", *args], capture_output=True, text=True, timeout=300)
    assert proc.returncode == expect, proc.stdout + proc.stderr
    return proc


@pytest.fixture(scope="module")
def fig14(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig14")
    proc = run("simulate", "fig14-load-hold", "--summary", str(out / "s.json"), "--mcap", str(out / "r.mcap"),
               "--plot", str(out / "p.png"))
    return out, proc.stdout


def test_simulate_with_a_hold_writes_the_energy_keys_and_the_load_hold_figure(fig14):
    out, stdout = fig14
    summary = json.loads((out / "s.json").read_text())
    assert ENERGY_KEYS <= set(summary)
    assert summary["hold_window_s"][1] - summary["hold_window_s"][0] >= 3.0
    assert (out / "p.png").stat().st_size > 10_000 and (out / "p-hold.png").stat().st_size > 10_000
    assert "energy in" in stdout and "hold" in stdout and "p-hold.png" in stdout


def test_mcap_has_the_power_model_and_hold_fields(fig14):
    out, _ = fig14
    with open(out / "r.mcap", "rb") as f:
        reader = make_reader(f)
        plant = next(m for _s, c, m in reader.iter_messages(topics=["/svsdp/plant"]))
        ctrl = next(m for _s, c, m in make_reader(open(out / "r.mcap", "rb")).iter_messages(
            topics=["/svsdp/controller"]))
    assert POWER_FIELDS <= set(json.loads(plant.data))
    assert {"hold_valve_a_cmd", "hold_valve_b_cmd", "hold_phase", "pL_load_Pa"} <= set(json.loads(ctrl.data))


def test_report_recomputes_the_energy_figures_from_the_log(fig14, tmp_path):
    out, _ = fig14
    run("report", str(out / "r.mcap"), "--out", str(tmp_path))
    mine = json.loads((out / "s.json").read_text())
    theirs = json.loads((tmp_path / "summary.json").read_text())
    for key in ("energy_in_J", "energy_out_J", "hold_power_W"):
        assert theirs[key] == pytest.approx(mine[key], rel=0.01), key
    assert theirs["hold_drift_m"] == pytest.approx(mine["hold_drift_m"], abs=1e-6)
    for name in ("fig10-power.png", "fig11-14-load-hold.png"):
        assert (tmp_path / name).stat().st_size > 10_000


def test_simulate_the_vcd_drive(tmp_path):
    proc = run("simulate", "fig10-power", "--drive", "vcd", "--summary", str(tmp_path / "v.json"))
    summary = json.loads((tmp_path / "v.json").read_text())
    assert summary["drive"] == "vcd" and ENERGY_KEYS <= set(summary)
    assert summary["sequence_done"] and summary["final_state"] == "READY"
    assert "VCD" in proc.stdout


@pytest.mark.parametrize("args, words", [
    (["simulate", "fig10-power", "--drive", "vcd", "--mcap", "x.mcap"], ["--mcap", "svsdp"]),
    (["simulate", "fig3-open-loop", "--drive", "vcd"], ["mode", "closed-loop"]),
    (["simulate", "fig10-power", "--set", "plant.load_hold.concept=valve"], ["load_hold.concept", "pvlh"]),
])
def test_bad_drive_requests_exit_2_naming_what_is_wrong(tmp_path, args, words):
    proc = run(*args, expect=2)
    for word in words:
        assert word in proc.stderr, proc.stderr


def test_analyze_power_compares_the_drives(tmp_path):
    proc = run("analyze", "power", "fig10-power", "--concept", "none", "--concept", "pvlh",
               "--json", str(tmp_path / "p.json"), "--plot", str(tmp_path / "p.png"))
    rows = json.loads((tmp_path / "p.json").read_text())
    assert [(r["drive"], r["concept"]) for r in rows] == [("svsdp", "none"), ("svsdp", "pvlh"), ("vcd", None)]
    svsdp, pvlh, vcd = rows
    assert svsdp["energy_in_J"] < vcd["energy_in_J"] and pvlh["hold_power_W"] < svsdp["hold_power_W"]
    for r in rows:
        assert 0.0 < r["efficiency"] < 1.0
    assert "energy in" in proc.stdout and "vcd" in proc.stdout
    assert (tmp_path / "p.png").stat().st_size > 10_000
