"""Plant identification (`svsdp identify plant`): a run of the identification
scenario on a plant with perturbed true parameters, recorded to MCAP with
sensor noise, identified from the nominal configs/plant.yaml."""
import argparse
import json
import math

import numpy as np
import pytest
import yaml
from mcap.writer import Writer

from svsdp.ident import plant as ip
from svsdp.sim import scenario
from svsdp.cli.identify_plant import add_plant_parser, identify_subparsers, register
from svsdp.cli import main as svsdp_main
from svsdp.config import ConfigError
from svsdp.io.mcap_log import write_run
from svsdp.sim.plant import Plant, load_params
from svsdp.sim.open_loop import run_open_loop

from conftest import CONFIGS, FIG3_YAML, PLANT_YAML

SCENARIO = CONFIGS / "scenarios" / "identify-plant.yaml"
LEAKAGES = ("pumps.p1_leakage", "pumps.p2_leakage", "pumps.p3_leakage")
AIR = "fluid.air_fraction"
FRICTION = ("mechanics.viscous_friction", "mechanics.coulomb_friction")
# true plant = nominal times these; the three leakages differ so that a
# common-scale fit could not pass
FACTORS = {"pumps.p1_leakage": 1.3, "pumps.p2_leakage": 1.2, "pumps.p3_leakage": 1.4, AIR: 0.6,
           "mechanics.viscous_friction": 1.25, "mechanics.coulomb_friction": 0.8}
# sensor noise of the record: pressure transducers 0.2 bar, position 20 um
NOISE = {"pA_Pa": 0.2e5, "pB_Pa": 0.2e5, "x_m": 20e-6}
SEED = 7


@pytest.fixture(scope="module")
def truth(plant_params):
    params = dict(plant_params)
    for key, factor in FACTORS.items():
        params[key] = plant_params[key] * factor
    offset = plant_params["mechanics.stribeck_friction"] - plant_params["mechanics.coulomb_friction"]
    params["mechanics.stribeck_friction"] = params["mechanics.coulomb_friction"] + offset
    sc = scenario.load(SCENARIO)
    run = run_open_loop(sc, Plant(params))
    return {"params": params, "scenario": sc, "run": run}


@pytest.fixture(scope="module")
def record_path(tmp_path_factory, truth):
    log = truth["run"]["log"].copy()
    rng = np.random.default_rng(SEED)
    for name, sigma in NOISE.items():
        log[name] += sigma * rng.standard_normal(len(log))
    path = tmp_path_factory.mktemp("identify") / "run.mcap"
    write_run(path, truth["scenario"].name, log, inputs=truth["run"]["inputs"])
    return path


@pytest.fixture(scope="module")
def identified(record_path):
    """The command itself: report JSON and fragment."""
    out = record_path.parent
    rc = svsdp_main(["identify", "plant", "--input", str(record_path), "--json", str(out / "report.json"),
                        "--fragment", str(out / "fragment.yaml"), "--plant", str(PLANT_YAML), "--quiet"])
    assert rc == 0
    return json.loads((out / "report.json").read_text()), out / "fragment.yaml"


def _rel_error(report, truth, key):
    return report["estimate"][key] / truth["params"][key] - 1.0


def test_scenario_is_informative_and_safe(truth):
    """The excitation stays inside the stroke and below the relief setting,
    reaches high pressure in both chambers and reverses."""
    log = truth["run"]["log"]
    assert 10.0 <= truth["scenario"].duration_s <= 20.0
    assert not np.any(log["end_stop_contact"]) and np.all(log["q_rva_m3ps"] == 0) and np.all(log["q_rvb_m3ps"] == 0)
    assert truth["run"]["cavitation_events"] == 0
    assert log["pA_Pa"].max() > 80e5 and log["pB_Pa"].max() > 80e5
    assert log["xdot_mps"].max() > 0.2 and log["xdot_mps"].min() < -0.12
    assert all(table.interpolation == "step" for table in truth["scenario"].inputs.values())


def test_record_replays_exactly(record_path, truth):
    """Zero-order hold of the 1 ms inputs reproduces the run (the scenario's
    tables are steps), from the record's initial-state estimate."""
    record = ip.read_record(record_path)
    assert record.period_s == pytest.approx(1e-3) and len(record.t_s) == 17000
    assert record.rest_samples == ip.REST_SAMPLES and not record.warnings
    assert record.initial["x_m"] == pytest.approx(0.10, abs=1e-5)
    replay = ip.Replay(record, truth["params"])
    exact = replay.simulate({}, {"x_m": 0.10, "pA_Pa": 1e5, "pB_Pa": 1e5})
    clean = truth["run"]["log"]
    for name in ("x_m", "pA_Pa", "pB_Pa"):
        np.testing.assert_allclose(exact[name], clean[name], rtol=0, atol=1e-9 * np.ptp(clean[name]))


def test_acceptance_leakage_air_friction(identified, truth):
    """Leakage within 10 %, air fraction within 20 %, friction within 15 %,
    starting from the nominal configuration (30-40 % away)."""
    report, _ = identified
    for key in LEAKAGES:
        assert abs(_rel_error(report, truth, key)) < 0.10, key
    assert abs(_rel_error(report, truth, AIR)) < 0.20
    for key in FRICTION:
        assert abs(_rel_error(report, truth, key)) < 0.15, key
    offset = truth["params"]["mechanics.stribeck_friction"] - truth["params"]["mechanics.coulomb_friction"]
    assert report["stribeck_friction"] == pytest.approx(report["estimate"]["mechanics.coulomb_friction"] + offset)
    # the fit started at the nominal values, not at the truth
    nominal = load_params(PLANT_YAML)
    for key in FACTORS:
        assert report["initial"][key] == pytest.approx(nominal[key])


def test_confidence_intervals_contain_the_truth(identified, truth):
    """Every 95 % interval holds the true value, and the intervals are narrow
    (the estimates are within a fraction of a percent). The errors in
    standard errors stay within 3: the intervals are calibrated, not wide."""
    report, _ = identified
    for key in FACTORS:
        lo, hi = report["ci95"][key]
        true = truth["params"][key]
        assert lo < report["estimate"][key] < hi
        assert lo <= true <= hi, f"{key}: true {true:.6g} outside [{lo:.6g}, {hi:.6g}]"
        assert hi / lo - 1.0 < 0.02, key
        z = math.log(report["estimate"][key] / true) / report["relative_standard_error"][key]
        assert abs(z) < 3.0, key
    # the initial state is fitted alongside and lands at the true start
    lo, hi = report["ci95"]["initial.x_m"]
    assert lo <= 0.10 <= hi


def test_residuals_at_the_noise_level(identified):
    """The fit explains the record down to the sensor noise: white residuals."""
    report, _ = identified
    for name, sigma in NOISE.items():
        res = report["residuals"][name]
        assert res["rms"] == pytest.approx(sigma, rel=0.03), name
        assert abs(res["lag1_autocorrelation"]) < 0.05, name
    assert report["warnings"] == []
    assert report["success"] and report["cost_range_scaled"] < 0.01 * report["cost_initial_range_scaled"]


def test_report_contents(identified):
    report, _ = identified
    names = report["parameters"]
    assert names[:6] == list(ip.FIT_KEYS) and names[6:] == ["initial.x_m", "initial.pA_Pa", "initial.pB_Pa"]
    for field in ("estimate", "ci95", "initial", "standard_error", "units"):
        assert set(report[field]) == set(names), field
    assert set(report["relative_standard_error"]) == set(ip.FIT_KEYS)
    corr = np.array([[report["correlation"][a][b] for b in names] for a in names])
    np.testing.assert_allclose(np.diag(corr), 1.0)
    np.testing.assert_allclose(corr, corr.T, atol=1e-12)
    assert report["passes"][0]["nfev"] > 0 and report["evaluations"] >= sum(p["nfev"] for p in report["passes"])
    assert report["identifiability"]["condition_number"] < 100
    assert report["degrees_of_freedom"] == 3 * 17000 - len(names)


def test_fragment_round_trip(identified, truth, tmp_path):
    """The fragment has plant.yaml's layout; included by the base it loads
    with svsdp.sim.plant.load_params and reproduces the recorded run."""
    report, fragment = identified
    doc = yaml.safe_load(fragment.read_text())
    keys = {f"{section}.{name}": node for section, nodes in doc.items() for name, node in nodes.items()}
    assert set(keys) == set(ip.FIT_KEYS) | {"mechanics.stribeck_friction"}
    for key, node in keys.items():
        assert node["status"] == "derived" and node["ref"] == "identification of run.mcap"
        assert isinstance(node["value"], float)
    assert "95 % CI" in keys["pumps.p1_leakage"]["note"]
    base = tmp_path / "plant.yaml"
    base.write_text(f"include: [{fragment}]\n" + PLANT_YAML.read_text())
    merged = load_params(base)
    for key in ip.FIT_KEYS:
        assert merged[key] == pytest.approx(report["estimate"][key], rel=1e-6)
    # the merged configuration reproduces the run; the nominal one does not
    clean = truth["run"]["log"]
    sc = truth["scenario"]
    again = run_open_loop(sc, Plant(merged))["log"]
    nominal = run_open_loop(sc, Plant(load_params(PLANT_YAML)))["log"]
    for name, tol, off in (("x_m", 10e-6, 2e-3), ("pA_Pa", 0.1e5, 10e5), ("pB_Pa", 0.1e5, 10e5)):
        assert np.max(np.abs(again[name] - clean[name])) < tol, name
        assert np.max(np.abs(nominal[name] - clean[name])) > off, name


def test_common_leakage_model_is_flagged(record_path):
    """One scale on the nominal leakage ratios cannot fit leakages scaled by
    1.3, 1.2 and 1.4: the residuals stay structured and the report says so."""
    record = ip.read_record(record_path)
    report = ip.identify(record, load_params(PLANT_YAML), leakage="common", max_nfev=60)
    assert report["parameters"][0] == ip.LEAKAGE_SCALE
    assert any("autocorrelated" in w for w in report["warnings"])
    assert report["residuals"]["x_m"]["rms"] > 3 * NOISE["x_m"]


def test_identifiability_of_the_excitation(tmp_path, plant_params):
    """Before any fit, at the nominal parameters: the identification
    scenario separates all six parameters; the paper's fig. 3 run (extension
    only, no load) cannot tell P1 from P2 leakage, only their common scale."""
    for name, path in (("identify", SCENARIO), ("fig3", FIG3_YAML)):
        sc = scenario.load(path)
        run = run_open_loop(sc, Plant(plant_params))
        write_run(tmp_path / f"{name}.mcap", sc.name, run["log"], inputs=run["inputs"])
    ident = ip.analyse(ip.read_record(tmp_path / "identify.mcap"), plant_params, noise=NOISE)
    corr = ident["correlation"]
    keys = list(ip.FIT_KEYS)
    assert max(abs(corr[a][b]) for a in keys for b in keys if a != b) < 0.99
    assert max(ident["standard_error_theta"][k] for k in keys) < 0.005
    fig3 = ip.read_record(tmp_path / "fig3.mcap")
    separate = ip.analyse(fig3, plant_params, noise=NOISE)
    assert abs(separate["correlation"]["pumps.p1_leakage"]["pumps.p2_leakage"]) > 0.99
    assert separate["identifiability"]["condition_number"] > 10 * ident["identifiability"]["condition_number"]
    common = ip.analyse(fig3, plant_params, leakage="common", noise=NOISE)
    assert common["standard_error_theta"][ip.LEAKAGE_SCALE] < 0.01


def _write_mcap(path, channels):
    """channels: {topic: [message dict, ...]} at 1 ms stamps."""
    with open(path, "wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library="test")
        for topic, messages in channels.items():
            schema = writer.register_schema(name=topic, encoding="jsonschema", data=b'{"type": "object"}')
            channel = writer.register_channel(topic=topic, message_encoding="json", schema_id=schema)
            for k, msg in enumerate(messages):
                stamp = (k + 1) * 1_000_000
                writer.add_message(channel_id=channel, log_time=stamp, publish_time=stamp,
                                   data=json.dumps(msg).encode())
        writer.finish()


def test_missing_inputs_channel_is_named(truth, tmp_path, capsys):
    path = tmp_path / "plant-only.mcap"
    write_run(path, "no-inputs", truth["run"]["log"][:100])
    with pytest.raises(ip.IdentificationError) as exc:
        ip.read_record(path)
    text = str(exc.value)
    assert "missing channel(s) /svsdp/inputs" in text and "load_force_N" in text and "wm_ref_radps" in text
    assert "/svsdp/plant (" not in text and "present: /svsdp/plant" in text
    rc = svsdp_main(["identify", "plant", "--input", str(path), "--json", str(tmp_path / "r.json"), "--quiet"])
    assert rc == 2 and "/svsdp/inputs" in capsys.readouterr().err
    assert not (tmp_path / "r.json").exists()


def test_missing_fields_are_named(tmp_path):
    plant = [{"x_m": 0.1, "pA_Pa": 1e5} for _ in range(20)]
    inputs = [{"wm_ref_radps": 0.0, "valve_a_cmd": 0.0, "valve_b_cmd": 0.0} for _ in range(20)]
    path = tmp_path / "fields.mcap"
    _write_mcap(path, {"/svsdp/plant": plant, "/svsdp/inputs": inputs})
    with pytest.raises(ip.IdentificationError) as exc:
        ip.read_record(path)
    text = str(exc.value)
    assert "/svsdp/plant: pB_Pa" in text and "/svsdp/inputs: load_force_N" in text
    # xdot only when it is fitted
    _write_mcap(path, {"/svsdp/plant": [{**m, "pB_Pa": 1e5} for m in plant],
                       "/svsdp/inputs": [{**m, "load_force_N": 0.0} for m in inputs]})
    assert len(ip.read_record(path).t_s) == 20
    with pytest.raises(ip.IdentificationError, match="/svsdp/plant: xdot_mps"):
        ip.read_record(path, signals=("pA_Pa", "pB_Pa", "x_m", "xdot_mps"))


def test_not_an_mcap_and_no_channels(tmp_path):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file at all")
    with pytest.raises(ip.IdentificationError, match="not a readable MCAP"):
        ip.read_record(bad)
    empty = tmp_path / "empty.mcap"
    _write_mcap(empty, {})
    with pytest.raises(ip.IdentificationError, match=r"missing channel\(s\) /svsdp/plant .*; /svsdp/inputs"):
        ip.read_record(empty)


def test_cli_convention_with_identify_drive():
    """`identify plant` and another target (`identify drive`) on one
    `identify` parser, registered in either order; the top-level --plant and
    --quiet hold unless the subcommand gives its own."""
    for plant_first in (True, False):
        parser = argparse.ArgumentParser(prog="svsdp")
        parser.add_argument("--plant")
        parser.add_argument("--quiet", action="store_true")
        sub = parser.add_subparsers(dest="command", required=True)
        if plant_first:
            register(sub)
            identify_subparsers(sub).add_parser("drive").set_defaults(func="drive")
        else:   # as cli.identify_drive.register does it
            identify = sub.add_parser("identify")
            targets = identify.add_subparsers(dest="target", required=True)
            targets.add_parser("drive").set_defaults(func="drive")
            register(sub)
        common = ["identify", "plant", "--input", "r.mcap", "--json", "r.json"]
        args = parser.parse_args(["--plant", "base.yaml", "--quiet", *common])
        assert args.plant == "base.yaml" and args.quiet is True and callable(args.func)
        args = parser.parse_args([*common, "--plant", "other.yaml"])
        assert args.plant == "other.yaml" and args.quiet is False
        assert parser.parse_args(["identify", "drive"]).func == "drive"
    # add_plant_parser on a fresh identify subparsers object
    parser = argparse.ArgumentParser()
    add_plant_parser(parser.add_subparsers(dest="target"))
    args = parser.parse_args(["plant", "--input", "a", "--json", "b", "--leakage", "common", "--free",
                              "pumps.p1_displacement"])
    assert args.leakage == "common" and args.free == ["pumps.p1_displacement"]


def test_include_merging(tmp_path):
    one = tmp_path / "one.yaml"
    two = tmp_path / "two.yaml"
    one.write_text("fluid:\n  air_fraction: {value: 0.004, unit: '1', status: derived, ref: one}\n"
                   "mechanics:\n  moving_mass: {value: 700.0, unit: kg, status: derived, ref: one}\n")
    two.write_text("fluid:\n  air_fraction: {value: 0.005, unit: '1', status: derived, ref: two}\n")
    base = tmp_path / "plant.yaml"
    base.write_text("include: [one.yaml, two.yaml]\n" + PLANT_YAML.read_text())
    params = load_params(base)
    assert params["fluid.air_fraction"] == 0.005 and params["mechanics.moving_mass"] == 700.0
    # a fragment including another: the included one wins
    one.write_text("include: [two.yaml]\nfluid:\n  air_fraction: {value: 0.004, unit: '1', status: derived}\n")
    base.write_text("include: [one.yaml]\n" + PLANT_YAML.read_text())
    assert load_params(base)["fluid.air_fraction"] == 0.005
    # --set overrides after the merge
    assert load_params(base, {"fluid.air_fraction": 0.006})["fluid.air_fraction"] == 0.006
    # a misspelt key in a fragment is an error naming it
    one.write_text("fluid:\n  air_fracton: {value: 0.004, unit: '1', status: derived}\n")
    with pytest.raises(ConfigError, match="one.yaml: fluid.air_fracton: unknown key 'air_fracton'"):
        load_params(base)
    # a wrong unit is caught by the parameter table, naming the fragment
    one.write_text("fluid:\n  air_fraction: {value: 0.004, unit: Pa, status: derived}\n")
    with pytest.raises(ConfigError, match=r"one.yaml: fluid.air_fraction: value 0.004 with unit 'Pa': "
                                          r"expected unit '1'"):
        load_params(base)
    # cycles
    one.write_text("include: [two.yaml]\n")
    two.write_text("include: [one.yaml]\n")
    with pytest.raises(ConfigError, match=r"two.yaml: include\[0\]: value 'one.yaml': include cycle"):
        load_params(base)
    # a plant YAML without include reads as before, and as its own keys say
    plain = load_params(PLANT_YAML)
    doc = yaml.safe_load(PLANT_YAML.read_text())
    assert plain["fluid.air_fraction"] == doc["fluid"]["air_fraction"]["value"]
