"""svsdp-runtime --config: the configuration loader (runtime/src/rt_config.c).

Every configuration error ends the runtime with exit status 2 before it
starts, with one message on stderr that names the file, the dotted key, the
offending value and what was expected. Each test copies configs/ into
tmp_path, breaks one thing and runs the real binary."""
import pathlib
import shutil
import subprocess

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
RUNTIME = ROOT / "build" / "bin" / "svsdp-runtime"


def runtime_binary() -> pathlib.Path:
    assert RUNTIME.is_file(), f"{RUNTIME} is missing: `make runtime` builds it"
    return RUNTIME


def run(config: pathlib.Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(runtime_binary()), "--config", str(config), "--duration", "0.05", "--io", "sim"],
                          capture_output=True, text=True, timeout=60)


@pytest.fixture
def configs(tmp_path):
    """A copy of configs/ (the YAMLs and the files they name) in tmp_path."""
    for path in CONFIGS.iterdir():
        if path.is_file():
            shutil.copy(path, tmp_path / path.name)
    shutil.copytree(CONFIGS / "scenarios", tmp_path / "scenarios")
    return tmp_path


PROGRAM = "scenarios/fig9-tracking.yaml"   # runtime.yaml's program


def edit(path: pathlib.Path, change) -> None:
    doc = yaml.safe_load(path.read_text())
    change(doc)
    path.write_text(yaml.safe_dump(doc, sort_keys=False))


def first_move(doc) -> int:
    return next(i for i, step in enumerate(doc["sequence"]) if step.get("request") == "move")


# Each case breaks one file of the copy and returns (file, words the message must contain).
def unknown_key(cfg):
    edit(cfg / "runtime.yaml", lambda d: d["cycle"].update(frequency={"value": 1000.0, "unit": "Hz"}))
    return "runtime.yaml", ["cycle.frequency", "unknown key 'frequency'", "expected", "period"]


def missing_unit(cfg):
    edit(cfg / "runtime.yaml", lambda d: d["cycle"]["period"].pop("unit"))
    return "runtime.yaml", ["cycle.period", "value 0.001", "without a unit", "expected unit 's'"]


def wrong_unit(cfg):
    edit(cfg / "runtime.yaml", lambda d: d["cycle"]["period"].update(value=1.0, unit="ms"))
    return "runtime.yaml", ["cycle.period", "value 1 with unit 'ms'", "expected unit 's'"]


def out_of_range(cfg):
    edit(cfg / "runtime.yaml", lambda d: d["cycle"]["period"].update(value=5.0))
    return "runtime.yaml", ["cycle.period", "value 5 s", "expected [0.0001, 0.1] s"]


def not_an_integer(cfg):
    edit(cfg / "runtime.yaml", lambda d: d["realtime"]["sched_priority"].update(value=80.5))
    return "runtime.yaml", ["realtime.sched_priority", "80.5", "expected an integer in [0, 99]"]


def not_a_number(cfg):
    edit(cfg / "runtime.yaml", lambda d: d["cycle"]["duration"].update(value="long"))
    return "runtime.yaml", ["cycle.duration.value", "'long'", "expected a number"]


def not_a_boolean(cfg):
    edit(cfg / "runtime.yaml", lambda d: d["realtime"].update(lock_memory="maybe"))
    return "runtime.yaml", ["realtime.lock_memory", "'maybe'", "expected one of false, true"]


def missing_key(cfg):
    edit(cfg / "runtime.yaml", lambda d: d["cycle"].pop("stop_time"))
    return "runtime.yaml", ["cycle.stop_time", "missing", "expected a quantity {value, unit: 's'}"]


def unknown_request(cfg):
    doc = yaml.safe_load((cfg / PROGRAM).read_text())
    i = first_move(doc)
    edit(cfg / PROGRAM, lambda d: d["sequence"][i].update(request="jump"))
    return PROGRAM, [f"sequence[{i}].request", "'jump'",
                     "expected one of enable, disable, move, hold, resume, reset_fault, stop, quick_stop"]


def target_out_of_reach(cfg):
    doc = yaml.safe_load((cfg / PROGRAM).read_text())
    i = first_move(doc)
    edit(cfg / PROGRAM, lambda d: d["sequence"][i]["target"].update(value=0.69))
    return PROGRAM, [f"sequence[{i}].target", "value 0.69 m", "expected [0.02, 0.68] m"]


def initial_position_beyond_the_stroke(cfg):
    edit(cfg / PROGRAM, lambda d: d["initial"]["position"].update(value=0.8))
    return PROGRAM, ["initial.position", "value 0.8 m", "expected [0, 0.7] m (cylinder.stroke"]


def program_missing(cfg):
    edit(cfg / "runtime.yaml", lambda d: d.update(program="scenarios/none.yaml"))
    return "runtime.yaml", ["program", "'scenarios/none.yaml'", "No such file", "expected a readable file"]


def include_of_an_unknown_key(cfg):
    (cfg / "fragment.yaml").write_text("fluid:\n  air_fracton: {value: 0.01, unit: '1', status: inferred}\n")
    edit(cfg / "plant.yaml", lambda d: d.update(include=["fragment.yaml"]))
    return "fragment.yaml", ["fluid.air_fracton", "unknown key 'air_fracton'", "air_fraction"]


def include_cycle(cfg):
    (cfg / "fragment.yaml").write_text("include: [plant.yaml]\n")
    edit(cfg / "plant.yaml", lambda d: d.update(include=["fragment.yaml"]))
    return "fragment.yaml", ["include", "include cycle"]


def bad_path(cfg):
    edit(cfg / "runtime.yaml", lambda d: d["sim"].update(plant="no-such-plant.yaml"))
    return "runtime.yaml", ["sim.plant", "'no-such-plant.yaml'", "No such file", "expected a readable file"]


def plant_out_of_range(cfg):
    edit(cfg / "plant.yaml", lambda d: d["cylinder"]["stroke"].update(value=70.0))
    return "plant.yaml", ["cylinder.stroke", "value 70 m", "expected [0.01, 10] m"]


def plant_wrong_unit(cfg):
    edit(cfg / "plant.yaml", lambda d: d["cylinder"]["stroke"].update(value=700.0, unit="mm"))
    return "plant.yaml", ["cylinder.stroke", "value 700 with unit 'mm'", "expected unit 'm'"]


def plant_missing_parameter(cfg):
    edit(cfg / "plant.yaml", lambda d: d["drive"].pop("inertia"))
    return "plant.yaml", ["drive.inertia", "missing", "expected a quantity {value, unit: 'kg*m^2'}"]


def plant_bad_status(cfg):
    edit(cfg / "plant.yaml", lambda d: d["fluid"]["air_fraction"].update(status="guessed"))
    return "plant.yaml", ["fluid.air_fraction", "'guessed'", "expected one of source, derived, inferred, assumed"]


def plant_short_table(cfg):
    edit(cfg / "plant.yaml", lambda d: d["valve"]["opening_at_command"]["value"].pop())
    return "plant.yaml", ["valve.opening_at_command", "10 values", "expected a list of 11 numbers in [0, 1]"]


def plant_inconsistent(cfg):
    # within its own range, but not below the piston diameter: svsdp_plant_create's check
    edit(cfg / "plant.yaml", lambda d: d["cylinder"]["rod_diameter"].update(value=0.07))
    return "plant.yaml", ["cylinder.rod_diameter", "0.07 m", "below the piston diameter 0.063 m"]


def plant_unknown_load_hold_concept(cfg):
    edit(cfg / "plant.yaml", lambda d: d["load_hold"].update(concept="clamp"))
    return "plant.yaml", ["load_hold.concept", "clamp"]


def controller_wrong_unit(cfg):
    edit(cfg / "controller.yaml", lambda d: d["trajectory"]["v_max"].update(unit="mm/s"))
    return "controller.yaml", ["trajectory.v_max", "value 0.125 with unit 'mm/s'", "expected unit 'm/s'"]


def design_refused(cfg):
    # 2 x end_margin above the stroke: only svsdp_design sees it
    edit(cfg / "controller.yaml", lambda d: d["trajectory"]["end_margin"].update(value=0.4))
    return "controller.yaml", ["design refused the parameters (code -3)"]


def timeout_beyond_the_can_maps_range(cfg):
    # one range for the value, checked where it is read (the CAN map takes it as it is)
    edit(cfg / "runtime.yaml", lambda d: d["io"]["input_timeout_periods"].update(value=200000))
    return "runtime.yaml", ["io.input_timeout_periods", "200000", "expected an integer in [1, 100000]"]


def period_too_short(cfg):
    edit(cfg / "runtime.yaml", lambda d: d["cycle"]["period"].update(value=1e-9))
    return "runtime.yaml", ["cycle.period", "value 1e-09 s", "expected [0.0001, 0.1] s"]


def network_scope_without_a_file(cfg):
    edit(cfg / "runtime.yaml", lambda d: d["dds"].update(scope="network", config=""))
    return "runtime.yaml", ["dds.config", "dds.scope network", "never a default"]


def loopback_scope_with_a_file(cfg):
    edit(cfg / "runtime.yaml", lambda d: d["dds"].update(config="plant.yaml"))
    return "runtime.yaml", ["dds.config", "'plant.yaml' with dds.scope loopback", "expected ''"]


def unknown_dds_scope(cfg):
    edit(cfg / "runtime.yaml", lambda d: d["dds"].update(scope="everywhere"))
    return "runtime.yaml", ["dds.scope", "'everywhere'", "expected one of loopback, network"]


def reaction_stop1_for_a_sensor_fault(cfg):
    edit(cfg / "controller.yaml", lambda d: d["fault_reaction"]["stale_input"].update(value=1))
    return "controller.yaml", ["fault_reaction.stale_input", "value 1", "expected 0 (STOP 0)"]


def reaction_out_of_range(cfg):
    edit(cfg / "controller.yaml", lambda d: d["fault_reaction"]["following_error"].update(value=3))
    return "controller.yaml", ["fault_reaction.following_error", "value 3", "expected an integer in [0, 2]"]


def pressure_limit_above_the_relief(cfg):
    edit(cfg / "controller.yaml", lambda d: d["limits"]["pressure_limit"].update(value=260e5))
    return "controller.yaml", ["limits.pressure_limit", "value 26000000 Pa", "expected below 25000000 Pa",
                               "relief_valves.setting"]


CASES = [unknown_key, missing_unit, wrong_unit, out_of_range, not_an_integer, not_a_number, not_a_boolean,
         missing_key, unknown_request, target_out_of_reach, initial_position_beyond_the_stroke, program_missing,
         include_of_an_unknown_key, include_cycle, bad_path, plant_out_of_range, plant_wrong_unit,
         plant_missing_parameter, plant_bad_status, plant_short_table, plant_inconsistent,
         plant_unknown_load_hold_concept, controller_wrong_unit,
         design_refused, timeout_beyond_the_can_maps_range, period_too_short, network_scope_without_a_file,
         loopback_scope_with_a_file, unknown_dds_scope, reaction_stop1_for_a_sensor_fault, reaction_out_of_range,
         pressure_limit_above_the_relief]


def test_a_period_that_is_no_multiple_of_the_plant_step_is_refused_for_sim(configs):
    edit(configs / "runtime.yaml", lambda d: d["cycle"]["period"].update(value=1.1e-3))
    proc = run(configs / "runtime.yaml")
    assert proc.returncode == 2
    assert f"{configs / 'runtime.yaml'}: cycle.period: value 0.0011 s: expected a multiple of integration.step" \
        in proc.stderr, proc.stderr


def test_the_copied_configuration_runs(configs):
    """The copies are valid as they are: each error below comes from its one edit."""
    edit(configs / "runtime.yaml", lambda d: d["dds"].update(enabled=False))
    proc = run(configs / "runtime.yaml")
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.mark.parametrize("concept", ["pocv", "pvlh"])
def test_the_runtime_runs_a_drive_with_load_hold_valves(configs, concept):
    """The load_hold section reaches the simulated plant and the controller."""
    edit(configs / "runtime.yaml", lambda d: d["dds"].update(enabled=False))
    edit(configs / "plant.yaml", lambda d: d["load_hold"].update(concept=concept))
    proc = subprocess.run([str(runtime_binary()), "--config", str(configs / "runtime.yaml"), "--duration", "3",
                           "--io", "sim", "--summary", str(configs / "s.json")],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    import json
    summary = json.loads((configs / "s.json").read_text())
    assert summary["max_abs_tracking_error_m"] < 0.5e-3, summary


@pytest.mark.parametrize("case", CASES, ids=[c.__name__ for c in CASES])
def test_a_configuration_error_exits_2_naming_file_key_value_and_expectation(configs, case):
    file, words = case(configs)
    proc = run(configs / "runtime.yaml")
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = [line for line in proc.stderr.splitlines() if f"{configs / file}: " in line]
    assert len(lines) == 1, f"no single message naming {configs / file}:\n{proc.stderr}"
    for word in words:
        assert word in lines[0], f"{word!r} not in: {lines[0]}"
