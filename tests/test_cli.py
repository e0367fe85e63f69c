"""The `svsdp` console script end to end: summary JSON, MCAP, plot, linearize."""
import json
import math
import pathlib
import subprocess
import sys

import pytest
from mcap.reader import make_reader

SVSDP = str(pathlib.Path(sys.executable).with_name("svsdp"))
REQUIRED_PLANT_FIELDS = {"t_s", "x_m", "xdot_mps", "pA_Pa", "pB_Pa", "wm_radps", "q_p1_m3ps", "q_p2_m3ps",
                         "q_p3_m3ps", "q_av_m3ps", "q_bv_m3ps"}
SUMMARY_KEYS = {"scenario", "sim_time_s", "wall_time_s", "realtime_factor", "min_pA_Pa", "min_pB_Pa",
                "max_pA_Pa", "max_pB_Pa", "final_x_m", "nan_detected"}


def run(*args, expect=0):
    proc = subprocess.run([SVSDP, *args], capture_output=True, text=True, timeout=300)
    assert proc.returncode == expect, proc.stdout + proc.stderr
    return proc


@pytest.fixture(scope="module")
def fig3_outputs(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig3")
    proc = run("simulate", "fig3-open-loop", "--summary", str(out / "s.json"), "--mcap", str(out / "r.mcap"),
               "--plot", str(out / "p.png"))
    return out, proc.stdout


def test_summary_json(fig3_outputs):
    out, stdout = fig3_outputs
    summary = json.loads((out / "s.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    assert summary["scenario"] == "fig3-open-loop"
    assert summary["sim_time_s"] == pytest.approx(10.0, abs=1e-6)
    assert summary["nan_detected"] is False
    assert summary["realtime_factor"] == pytest.approx(summary["sim_time_s"] / summary["wall_time_s"])
    # physically sensible for paper fig. 3: return side builds 15-30 bar, extends ~0.55 m
    assert 10e5 < summary["max_pB_Pa"] < 40e5 and 10e5 < summary["max_pA_Pa"] < 40e5
    assert 0.0 < summary["min_pA_Pa"] + 1.013e5 and 0.0 < summary["min_pB_Pa"] + 1.013e5
    assert 0.5 < summary["final_x_m"] < 0.7
    assert "fig3-open-loop" in stdout and "bar" in stdout


def test_mcap_has_plant_channel_with_schema(fig3_outputs):
    out, _ = fig3_outputs
    with open(out / "r.mcap", "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        channels = {ch.topic: ch for ch in summary.channels.values()}
        assert "/svsdp/plant" in channels
        plant = channels["/svsdp/plant"]
        schema = summary.schemas[plant.schema_id]
        assert schema.encoding == "jsonschema" and plant.message_encoding == "json"
        assert REQUIRED_PLANT_FIELDS <= set(json.loads(schema.data)["properties"])
        times, xs = [], []
        for _schema, channel, message in reader.iter_messages(topics=["/svsdp/plant"]):
            data = json.loads(message.data)
            assert REQUIRED_PLANT_FIELDS <= set(data)
            assert all(math.isfinite(v) for v in data.values())
            times.append(data["t_s"])
            xs.append(data["x_m"])
            assert message.log_time == round(data["t_s"] * 1e9)
    assert len(times) == 10000
    assert times == sorted(times)
    assert xs[0] == pytest.approx(0.05, abs=1e-3) and xs[-1] > 0.5


def test_plot_is_a_png(fig3_outputs):
    out, _ = fig3_outputs
    data = (out / "p.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20000


def test_linearize_json(tmp_path):
    path = tmp_path / "lin.json"
    run("analyze", "linearize", "--x", "0.467", "--p0", "30e5", "--json", str(path))
    report = json.loads(path.read_text())
    assert len(report["A"]) == 10 and all(len(row) == 10 for row in report["A"])
    assert len(report["B"]) == 10 and len(report["B"][0]) == 3
    assert len(report["C"]) == 3 and len(report["D"]) == 3
    assert len(report["eigenvalues"]) == 10
    assert report["hydraulic_natural_frequency_Hz"] == pytest.approx(16.0, rel=0.1)
    # one pole at the origin: the free integrator from velocity to position
    assert min(abs(complex(e["re"], e["im"])) for e in report["eigenvalues"]) < 1e-9


def test_bad_config_exits_2_with_file_key_reason(tmp_path):
    bad = tmp_path / "plant.yaml"
    text = (pathlib.Path(__file__).resolve().parents[1] / "configs" / "plant.yaml").read_text()
    bad.write_text(text.replace("moving_mass: {value: 658.0, unit: kg", "moving_mass: {value: 658.0, unit: g"))
    proc = run("--plant", str(bad), "simulate", "fig3-open-loop", expect=2)
    assert str(bad) in proc.stderr and "mechanics.moving_mass" in proc.stderr and "expected unit 'kg'" in proc.stderr


def test_unknown_scenario_exits_2():
    proc = run("simulate", "no-such-scenario", expect=2)
    assert "no-such-scenario" in proc.stderr and "cannot open" in proc.stderr


CONTROLLER_FIELDS = {"t_s", "x_ref_m", "xdot_ref_mps", "pL_Pa", "pH_Pa", "pH_ref_Pa", "ql_m3ps", "qh_m3ps",
                     "wm_ref_radps", "q_av_ref_m3ps", "q_bv_ref_m3ps", "state"}


def test_closed_loop_summary_and_controller_channel(tmp_path):
    run("simulate", "fig9-tracking", "--summary", str(tmp_path / "s.json"), "--mcap", str(tmp_path / "r.mcap"),
        "--plot", str(tmp_path / "p.png"), "--set", "scenario.duration=4.0")
    summary = json.loads((tmp_path / "s.json").read_text())
    assert SUMMARY_KEYS | {"max_abs_tracking_error_m", "rms_tracking_error_m", "min_valve_flow_ref_m3ps",
                           "min_chamber_pressure_while_moving_Pa"} <= set(summary)
    assert summary["sim_time_s"] == pytest.approx(4.0, abs=2e-3)     # the --set override took effect
    with open(tmp_path / "r.mcap", "rb") as stream:
        reader = make_reader(stream)
        channels = {ch.topic: ch for ch in reader.get_summary().channels.values()}
        schema = reader.get_summary().schemas[channels["/svsdp/controller"].schema_id]
        assert CONTROLLER_FIELDS <= set(json.loads(schema.data)["properties"])
        states = [json.loads(m.data)["state"] for _s, _c, m in reader.iter_messages(topics=["/svsdp/controller"])]
    assert len(states) == 4000 and states[0] == 1 and 3 in states   # ENABLE in the first cycle ... TRACKING
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"


def test_set_with_an_unknown_key_exits_2():
    proc = run("simulate", "fig9-tracking", "--set", "controller.design.no_such_knob=1", expect=2)
    assert "design.no_such_knob" in proc.stderr and "no such key" in proc.stderr
