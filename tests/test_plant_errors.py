"""Bad input: parameters, step inputs, configuration files."""
import math

import numpy as np
import pytest
import yaml

from conftest import FIG3_YAML, PLANT_YAML
from svsdp.sim import scenario
from svsdp.config import ConfigError
from svsdp.sim.plant import Plant, load_params, param_table
from svsdp.sim.plant import lib

ROWS = param_table()


@pytest.mark.parametrize("row", ROWS, ids=[r["name"] for r in ROWS])
@pytest.mark.parametrize("kind", ["below", "above", "nan"])
def test_each_invalid_parameter_gives_its_own_error(plant_params, row, kind):
    params = dict(plant_params)
    bad = {"below": row["min"] - max(1.0, abs(row["min"])), "above": row["max"] * 10 + 1.0,
           "nan": math.nan}[kind]
    if row["count"] > 1:
        params[row["name"]] = [bad] + list(params[row["name"]][1:])
    else:
        params[row["name"]] = bad
    with pytest.raises(ValueError) as info:
        Plant(params, source="test.yaml")
    message = str(info.value)
    assert row["name"] in message
    assert row["unit"] in message
    assert ("nan" in message) if kind == "nan" else (f"{bad:g}" in message)
    assert f"{row['min']:g}" in message and f"{row['max']:g}" in message


@pytest.mark.parametrize("name, value, words", [
    ("cylinder.rod_diameter", 0.07, ["cylinder.rod_diameter", "0.07", "piston diameter", "m"]),
    ("mechanics.stribeck_friction", 1000.0, ["mechanics.stribeck_friction", "1000", "coulomb", "N"]),
    ("check_valves.full_open_pressure", 0.4e5, ["check_valves.full_open_pressure", "40000", "cracking"]),
])
def test_inconsistent_parameters_are_named(plant_params, name, value, words):
    params = dict(plant_params, **{name: value})
    with pytest.raises(ValueError) as info:
        Plant(params)
    for word in words:
        assert word in str(info.value)


def test_non_increasing_valve_table_is_rejected(plant_params):
    table = list(plant_params["valve.opening_at_command"])
    table[5] = table[4]
    with pytest.raises(ValueError, match=r"valve.opening_at_command.*command 0.5"):
        Plant(dict(plant_params, **{"valve.opening_at_command": table}))


@pytest.mark.parametrize("field", ["wm_ref_radps", "valve_a_cmd", "valve_b_cmd", "load_force_N"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nan_input_is_an_error_and_leaves_the_state_unchanged(plant, field, bad):
    plant.reset(0.2, 20e5, 20e5)
    for _ in range(40):
        assert plant.step(30.0, 0.1, 0.3, 0.0) == 0
    before = plant.state_vector.copy(), plant.state.t_s, plant.state.steps, plant.outputs
    inputs = {"wm_ref_radps": 30.0, "valve_a_cmd": 0.1, "valve_b_cmd": 0.3, "load_force_N": 0.0}
    inputs[field] = bad
    assert plant.step(**inputs) == lib.SVSDP_PLANT_E_INPUT
    np.testing.assert_array_equal(plant.state_vector, before[0])
    assert (plant.state.t_s, plant.state.steps) == before[1:3]
    assert plant.outputs == before[3]


@pytest.mark.parametrize("dt", [0.0, -1e-4, math.nan, 1e-3])
def test_bad_step_size_is_an_error(plant, dt):
    before = plant.state_vector.copy()
    assert plant.step(10.0, 0.0, 0.0, 0.0, dt_s=dt) == lib.SVSDP_PLANT_E_STEP
    np.testing.assert_array_equal(plant.state_vector, before)


def test_out_of_range_commands_are_clamped_and_flagged(plant):
    assert plant.step(1e4, 1.5, -0.2, 0.0) == 0
    out = plant.outputs
    assert out["speed_ref_clamped"] == 1 and out["valve_cmd_clamped"] == 1
    assert plant.step(10.0, 0.5, 0.2, 0.0) == 0
    assert plant.outputs["speed_ref_clamped"] == 0 and plant.outputs["valve_cmd_clamped"] == 0


def _write(tmp_path, doc, name="plant.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return path


def _plant_doc():
    return yaml.safe_load(PLANT_YAML.read_text())


def test_yaml_unknown_key_is_rejected_with_file_and_key(tmp_path):
    doc = _plant_doc()
    doc["cylinder"]["piston_diamter"] = {"value": 0.063, "unit": "m", "status": "source"}
    path = _write(tmp_path, doc)
    with pytest.raises(ConfigError) as info:
        load_params(path)
    assert info.value.file == str(path)
    assert info.value.key == "cylinder.piston_diamter"
    assert "unknown key 'piston_diamter'" in info.value.reason and "piston_diameter" in info.value.reason


def test_yaml_missing_unit_is_rejected(tmp_path):
    doc = _plant_doc()
    del doc["fluid"]["tank_pressure"]["unit"]
    path = _write(tmp_path, doc)
    with pytest.raises(ConfigError) as info:
        load_params(path)
    assert (info.value.key, info.value.reason) == ("fluid.tank_pressure",
                                                   "value 100000 without a unit: expected unit 'Pa'")
    assert str(path) in str(info.value)


def test_yaml_wrong_unit_is_rejected(tmp_path):
    doc = _plant_doc()
    doc["fluid"]["tank_pressure"]["unit"] = "bar"
    with pytest.raises(ConfigError, match=r"fluid.tank_pressure: value 100000 with unit 'bar': expected unit 'Pa'"):
        load_params(_write(tmp_path, doc))


def test_yaml_missing_status_and_missing_parameter_are_rejected(tmp_path):
    doc = _plant_doc()
    del doc["pumps"]["p1_leakage"]["status"]
    with pytest.raises(ConfigError, match=r"pumps.p1_leakage: value .* without a status: expected status one of"):
        load_params(_write(tmp_path, doc))
    doc = _plant_doc()
    del doc["drive"]["inertia"]
    with pytest.raises(ConfigError, match=r"drive.inertia: missing: expected a quantity \{value, unit: 'kg\*m\^2'\}"):
        load_params(_write(tmp_path, doc))


def test_yaml_non_numeric_value_is_rejected(tmp_path):
    doc = _plant_doc()
    doc["mechanics"]["moving_mass"]["value"] = "heavy"
    with pytest.raises(ConfigError, match=r"mechanics.moving_mass.value: value 'heavy'.*expected a number"):
        load_params(_write(tmp_path, doc))


@pytest.mark.parametrize("edit, key, reason", [
    (lambda d: d.update(durations=d["duration"]), "durations", "unknown key 'durations'"),
    (lambda d: d["inputs"]["speed_ref"].pop("unit"), "inputs.speed_ref", "missing unit"),
    (lambda d: d["inputs"].update(valve_c_cmd=d["inputs"]["valve_a_cmd"]), "inputs.valve_c_cmd", "unknown input"),
    (lambda d: d["initial"]["position"].update(unit="mm"), "initial.position", "with unit 'mm': expected unit 'm'"),
    (lambda d: d["inputs"]["speed_ref"].update(points=[[1.0, 0.0], [0.5, 1.0]]), "inputs.speed_ref.points",
     "times must not decrease"),
])
def test_scenario_yaml_errors_name_file_key_reason(tmp_path, edit, key, reason):
    doc = yaml.safe_load(FIG3_YAML.read_text())
    edit(doc)
    path = _write(tmp_path, doc, "scenario.yaml")
    with pytest.raises(ConfigError) as info:
        scenario.load(path)
    assert info.value.file == str(path) and info.value.key == key and reason in info.value.reason


def test_configured_file_loads(plant_params):
    assert set(plant_params) == {row["name"] for row in ROWS} | {"load_hold.concept"}
    assert plant_params["load_hold.concept"] == "none"   # the bench as built


@pytest.mark.parametrize("concept", ["open", "", 2, None])
def test_load_hold_concept_must_be_a_known_word(tmp_path, concept):
    doc = yaml.safe_load(PLANT_YAML.read_text())
    doc["load_hold"]["concept"] = concept
    path = _write(tmp_path, doc, "plant.yaml")
    with pytest.raises(ConfigError) as info:
        load_params(path)
    assert info.value.key == "load_hold.concept" and "none, pocv, pvlh" in info.value.reason
