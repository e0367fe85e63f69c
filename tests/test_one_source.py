"""One source of truth for a run (hosted/): the runtime and the harness load
the same documents with the same C loader, design the same controller, step
the same program, and the C rollout gives what the per-cycle path gives."""
import json
import pathlib
import shutil
import subprocess

import numpy as np
import pytest
import yaml

from svsdp import paths
from svsdp.config import ConfigError
from svsdp.control import controller as cm
from svsdp.sim import closed_loop
from svsdp.sim import scenario as scenario_mod
from svsdp.sim.plant import Plant, ffi, lib, load_params

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
RUNTIME = ROOT / "build" / "bin" / "svsdp-runtime"


def both_paths(name: str, plant_overrides: dict | None = None):
    sc = scenario_mod.load(paths.scenario_path(name))
    params = load_params(CONFIGS / "plant.yaml", sc.plant_overrides | (plant_overrides or {}))
    values = cm.load_config(CONFIGS / "controller.yaml")
    runs = []
    for per_cycle in (False, True):
        runs.append(closed_loop.run_closed_loop(sc, Plant(params), cm.Controller(params, values),
                                                per_cycle=per_cycle))
    return runs


@pytest.mark.parametrize("name, overrides", [("fig9-tracking", None), ("fig14-load-hold", None),
                                             ("fig14-load-hold", {"load_hold.concept": "pocv"}),
                                             ("press-fit", None)])
def test_the_c_rollout_gives_the_per_cycle_result(name, overrides):
    rollout, per_cycle = both_paths(name, overrides)
    assert len(rollout["log"]) == len(per_cycle["log"]) > 1000
    assert np.max(np.abs(rollout["log"]["x_m"] - per_cycle["log"]["x_m"])) <= 1e-9
    for field in ("pA_Pa", "pB_Pa", "wm_radps"):
        np.testing.assert_allclose(rollout["log"][field], per_cycle["log"][field], rtol=0, atol=1e-6)
    for field in ("state", "faults", "refusal", "drive_enable", "hold_phase"):
        np.testing.assert_array_equal(rollout["controller"][field], per_cycle["controller"][field])
    np.testing.assert_allclose(rollout["controller"]["wm_ref_radps"], per_cycle["controller"]["wm_ref_radps"],
                               rtol=0, atol=1e-9)
    assert [r["request"] for r in rollout["requests"]] == [r["request"] for r in per_cycle["requests"]]
    assert [r["t_s"] for r in rollout["requests"]] == pytest.approx([r["t_s"] for r in per_cycle["requests"]])
    assert rollout["sequence_done"] and per_cycle["sequence_done"]
    assert rollout["refusals"] == per_cycle["refusals"]


def write_identified_plant(folder: pathlib.Path) -> pathlib.Path:
    """configs/plant.yaml including a fragment as an identification writes it
    (a heavier piston, more air): the base copied, the fragment beside it."""
    (folder / "identified.yaml").write_text(
        "# as `svsdp identify plant --fragment` writes it\n"
        "mechanics:\n  moving_mass: {value: 700.0, unit: kg, status: derived, ref: identification}\n"
        "fluid:\n  air_fraction: {value: 0.012, unit: '1', status: derived, ref: identification}\n")
    plant = folder / "plant.yaml"
    plant.write_text("include: [identified.yaml]\n" + (CONFIGS / "plant.yaml").read_text())
    return plant


def test_the_runtime_and_the_harness_design_the_same_controller_from_an_included_plant(tmp_path):
    for path in CONFIGS.iterdir():
        if path.is_file() and path.name != "plant.yaml":
            shutil.copy(path, tmp_path / path.name)
    shutil.copytree(CONFIGS / "scenarios", tmp_path / "scenarios")
    plant = write_identified_plant(tmp_path)
    doc = yaml.safe_load((tmp_path / "runtime.yaml").read_text())
    doc["dds"]["enabled"] = False
    (tmp_path / "runtime.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    proc = subprocess.run([str(RUNTIME), "--config", str(tmp_path / "runtime.yaml"), "--io", "sim", "--duration",
                           "0.05", "--summary", str(tmp_path / "summary.json")],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    runtime_design = json.loads((tmp_path / "summary.json").read_text())["design"]
    params = load_params(plant)
    assert params["mechanics.moving_mass"] == 700.0 and params["fluid.air_fraction"] == 0.012
    harness_design = cm.Controller(params, cm.load_config(tmp_path / "controller.yaml")).report
    assert set(runtime_design) == set(harness_design)
    for key, value in runtime_design.items():
        assert value == harness_design[key], key      # the same C code on the same numbers
    # and the fragment mattered: the nominal plant designs differently
    nominal = cm.Controller(load_params(CONFIGS / "plant.yaml"), cm.load_config(CONFIGS / "controller.yaml")).report
    assert nominal["omega_h_min_radps"] != pytest.approx(runtime_design["omega_h_min_radps"], rel=1e-3)


def test_the_harness_reads_the_controller_keys_from_the_c_table():
    """Python has no list of its own: the table's keys are those of
    configs/controller.yaml, and fault_reaction has one key per library fault."""
    doc = yaml.safe_load((CONFIGS / "controller.yaml").read_text())
    file_keys = {f"{section}.{key}" for section, keys in doc.items() for key in keys}
    table = cm.config_table()
    assert {row["key"] for row in table} == file_keys
    assert {row["key"] for row in table if row["key"].startswith("fault_reaction.")} == set(cm.FAULT_REACTIONS)
    units = {row["key"]: row["unit"] for row in table}
    for key in file_keys:
        section, name = key.split(".")
        assert doc[section][name]["unit"] == units[key], key


def test_the_plant_table_covers_plant_yaml():
    doc = yaml.safe_load((CONFIGS / "plant.yaml").read_text())
    file_keys = {f"{section}.{key}" for section, keys in doc.items() for key in keys} - {"load_hold.concept"}
    count = ffi.new("size_t *")
    rows = lib.svsdp_config_table(lib.SVSDP_DOC_PLANT, count)
    assert {ffi.string(rows[i].key).decode() for i in range(count[0])} == file_keys


def test_the_program_is_the_scenario_file_as_the_runtime_reads_it():
    sc = scenario_mod.load(paths.scenario_path("fig9-tracking"))
    doc = yaml.safe_load(paths.scenario_path("fig9-tracking").read_text())
    assert sc.program.length == len(doc["sequence"])
    moves = [sc.program.steps[i].target_m for i in range(sc.program.length)
             if sc.program.steps[i].kind == lib.SVSDP_STEP_REQUEST and sc.program.steps[i].request ==
             cm.REQUESTS["move"]]
    assert moves == [step["target"]["value"] for step in doc["sequence"] if step.get("request") == "move"]
    runtime = yaml.safe_load((CONFIGS / "runtime.yaml").read_text())
    assert (CONFIGS / runtime["program"]).resolve() == paths.scenario_path("fig9-tracking").resolve()


@pytest.mark.parametrize("overrides, key, words", [
    ({"cylinder.strok": 0.7}, "cylinder.strok", "no such key"),
    ({"cylinder.stroke": "long"}, "cylinder.stroke", "--set value 'long': expected a number"),
    ({"cylinder.stroke": 70.0}, "cylinder.stroke", "value 70 m: expected [0.01, 10] m"),
    ({"valve.opening_at_command": [0, 1]}, "valve.opening_at_command", "2 values"),
    ({"load_hold.concept": "clamp"}, "load_hold.concept", "expected one of none, pocv, pvlh"),
])
def test_overrides_are_checked_like_the_file(overrides, key, words):
    with pytest.raises(ConfigError) as info:
        load_params(CONFIGS / "plant.yaml", overrides)
    assert info.value.key == key and words in info.value.reason, info.value


def test_the_runtime_links_no_simulator():
    symbols = subprocess.run(["nm", str(RUNTIME)], capture_output=True, text=True, check=True).stdout
    assert "svsdp_plant_step" not in symbols and "svsdp_plant_create" not in symbols
    needed = subprocess.run(["readelf", "-d", str(RUNTIME)], capture_output=True, text=True, check=True).stdout
    assert "libstdc++" not in needed
    plugin = ROOT / "build" / "lib" / "svsdp-io-sim.so"
    assert "svsdp_plant_step" in subprocess.run(["nm", "-D", str(plugin)], capture_output=True, text=True,
                                                check=True).stdout


def test_the_dbc_state_names_are_the_librarys():
    """RuntimeStatus.State's value table in the DBC (for CAN tools) is the
    library's state names, checked rather than trusted."""
    import cantools

    db = cantools.database.load_file(str(CONFIGS / "svsdp.dbc"))
    signal = db.get_message_by_name("RuntimeStatus").get_signal_by_name("State")
    assert {int(k): str(v) for k, v in signal.choices.items()} == dict(enumerate(cm.STATES))
