"""The pytest plugin (svsdp.testing.pytest_plugin) as a user meets it: pytester runs
a small test file of a user's own that uses the fixtures and the criteria
(svsdp.testing.criteria); a failing criterion reports the time and the value of the
worst violation; --svsdp-set and --svsdp-plant reach the fixtures and the
runs; the runtime fixture starts svsdp-runtime (sim and SLCAN) with a DDS
client."""
import importlib.metadata
import os
import re
import textwrap

import pytest

# pytester's in-process runs drop the modules a run imported when it ends;
# python-control, cyclonedds and python-can imported anew in a later run do
# not work with what stays loaded, so they are imported here, once
import svsdp.io.can_bench  # noqa: F401
import svsdp.dds_client  # noqa: F401
import svsdp.analysis.loops  # noqa: F401
import svsdp.sim.run  # noqa: F401
import svsdp.testing.runtime  # noqa: F401
from conftest import CONFIGS

pytest_plugins = ["pytester"]


def plugin_args():
    """-p svsdp.testing.pytest_plugin unless an entry point loads it already (a
    second registration under another name is an error)."""
    installed = any(ep.value.strip() == "svsdp.testing.pytest_plugin"
                    for ep in importlib.metadata.entry_points(group="pytest11"))
    return [] if installed else ["-p", "svsdp.testing.pytest_plugin"]


def run_user_tests(pytester, source, *args):
    pytester.makepyfile(test_user=textwrap.dedent(source))
    return pytester.runpytest(*plugin_args(), "-p", "no:cacheprovider", *args)


# the README's example, as a user writes it
README_EXAMPLE = """
from svsdp.testing.criteria import (assert_margins, assert_pressure_floor, assert_tracking_error,
                                    assert_valve_flows_nonnegative)


def test_fig9_with_friction_underestimated(svsdp_run):
    run = svsdp_run("fig9-tracking", set=["controller.estimates.friction_scale=0.8"])
    assert_tracking_error(run, max_error_m=0.5e-3)
    assert_pressure_floor(run, 25e5, settle_s=0.5, move_floor_Pa=5e5)
    assert_valve_flows_nonnegative(run)
    assert_margins(run)
"""


def test_readme_example_passes(pytester):
    result = run_user_tests(pytester, README_EXAMPLE)
    result.assert_outcomes(passed=1)
    result.stdout.fnmatch_lines(["svsdp: plant */configs/plant.yaml, controller */configs/controller.yaml"])


def test_plant_controller_and_run_fixtures(pytester):
    result = run_user_tests(pytester, """
        from svsdp.control.controller import Controller
        from svsdp.sim.plant import Plant
        from svsdp.sim.run import Run


        def test_plant(svsdp_plant):
            assert isinstance(svsdp_plant, Plant)
            assert svsdp_plant.params["cylinder.stroke"] == 0.7
            assert svsdp_plant.outputs["x_m"] == 0.0


        def test_controller(svsdp_controller):
            assert isinstance(svsdp_controller, Controller) and svsdp_controller.real == "double"
            svsdp_controller.reset(0.3)
            out = svsdp_controller.step(0.3, 30e5, 30e5, 0.0, 1e-3)
            assert out.state == 0   # DISABLED


        def test_run_level_only(svsdp_run):
            run = svsdp_run("fig7-level-control", real="float")
            assert isinstance(run, Run) and run.scenario.mode == "level-only"
            assert run.summary["pset_first_reached_s"] < 0.5
    """)
    result.assert_outcomes(passed=3)


FAILING = """
import pytest
from svsdp.testing.criteria import assert_margins, assert_pressure_floor, assert_tracking_error


@pytest.fixture(scope="module")
def run(svsdp_run):
    return svsdp_run("fig9-tracking")


def test_tracking_too_strict(run):
    assert_tracking_error(run, max_error_m=0.01e-3)


def test_pressure_floor_too_strict(run):
    assert_pressure_floor(run, 40e5, settle_s=0.5, move_floor_Pa=5e5)


def test_margins_too_strict(run):
    assert_margins(run, motion=(80.0, 6.0), level=None, positions_m=[0.05, 0.35, 0.65])
"""


def test_a_failing_criterion_reports_time_and_value(pytester):
    result = run_user_tests(pytester, FAILING)
    result.assert_outcomes(failed=3)
    out = result.stdout.str()
    tracking = re.search(r"AssertionError: tracking error (\d+\.\d+) mm at t = (\d+\.\d+) s exceeds 0\.010 mm "
                         r"\(state TRACKING; x_ref \d+\.\d+ m, x \d+\.\d+ m; (\d+) samples fail, the first at "
                         r"t = (\d+\.\d+) s\)", out)
    assert tracking, out
    worst_mm, t_worst, count, t_first = float(tracking[1]), float(tracking[2]), int(tracking[3]), float(tracking[4])
    # the worst is the run summary's maximum, at a time inside the run
    from svsdp.sim.run import run_scenario
    assert worst_mm == pytest.approx(run_scenario("fig9-tracking").summary["max_abs_tracking_error_m"] * 1e3, abs=1e-3)
    assert 0.0 < t_first <= t_worst < 17.5 and count > 1
    pressure = re.search(r"AssertionError: lower chamber pressure (\d+\.\d+) bar \(chamber [AB]\) at "
                         r"t = (\d+\.\d+) s is below 40\.00 bar \(from 0\.5 s after the move start\) in move "
                         r"([123]) of 3 \(started at t = (\d+\.\d+) s\)", out)
    assert pressure, out
    assert float(pressure[1]) < 40.0 and float(pressure[2]) >= float(pressure[4]) + 0.5
    margins = re.search(r"AssertionError: motion loop phase margin (\d+\.\d) deg at x = 0\.\d+ m, p0 = (4|30) bar "
                        r"is below 80 deg \(gain margin -?\d+\.\d dB there; (\d) of 6 operating points", out)
    assert margins, out
    assert float(margins[1]) < 80.0


def test_svsdp_set_reaches_fixtures_and_runs(pytester):
    result = run_user_tests(pytester, """
        def test_global_set(svsdp_run, svsdp_controller_values, svsdp_plant):
            assert svsdp_controller_values["estimates.friction_scale"] == 0.8
            assert svsdp_plant.params["mechanics.moving_mass"] == 700.0
            run = svsdp_run("fig9-tracking")
            assert run.controller_values["estimates.friction_scale"] == 0.8
            assert run.plant_params["mechanics.moving_mass"] == 700.0
            assert run.summary["sim_time_s"] < 3.0          # scenario.duration=3.0
            # a test's own set comes after the global one and wins
            nominal = svsdp_run("fig9-tracking", set=["controller.estimates.friction_scale=1.0"])
            assert nominal.controller_values["estimates.friction_scale"] == 1.0
            assert nominal.plant_params["mechanics.moving_mass"] == 700.0
            # and the simulation sees it: the same run with another friction estimate differs
            assert nominal.summary["max_abs_tracking_error_m"] != run.summary["max_abs_tracking_error_m"]
    """, "--svsdp-set", "controller.estimates.friction_scale=0.8", "--svsdp-set", "plant.mechanics.moving_mass=700",
        "--svsdp-set", "scenario.duration=3.0")
    result.assert_outcomes(passed=1)
    result.stdout.fnmatch_lines(["svsdp: --svsdp-set controller.estimates.friction_scale=0.8 *"])


def test_own_plant_file_through_ini(pytester):
    text = (CONFIGS / "plant.yaml").read_text()
    own = re.sub(r"moving_mass: \{value: [0-9.]+,", "moving_mass: {value: 900.0,", text)
    assert own != text
    pytester.makefile(".yaml", my_plant=own)
    pytester.makeini("[pytest]\nsvsdp_plant = my_plant.yaml\nsvsdp_set =\n    scenario.duration=2.0\n")
    result = run_user_tests(pytester, """
        def test_own(svsdp_plant, svsdp_run):
            assert svsdp_plant.params["mechanics.moving_mass"] == 900.0
            run = svsdp_run("fig9-tracking")
            assert run.plant_params["mechanics.moving_mass"] == 900.0 and run.summary["sim_time_s"] < 2.5
    """)
    result.assert_outcomes(passed=1)


@pytest.mark.parametrize("args, message", [
    (["--svsdp-set", "friction_scale=0.8"], "*--svsdp-set*expected DOC.dotted.key=value*"),
    (["--svsdp-set", "simulator.x=1"], "*--svsdp-set: document 'simulator'*"),
    (["--svsdp-plant", "missing.yaml"], "*--svsdp-plant: */missing.yaml not found*"),
])
def test_bad_options_are_usage_errors(pytester, args, message):
    result = run_user_tests(pytester, "def test_nothing():\n    pass\n", *args)
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    result.stderr.fnmatch_lines([message])


def test_a_key_the_config_does_not_have_fails_the_test(pytester):
    result = run_user_tests(pytester, """
        def test_bad_key(svsdp_run):
            svsdp_run("fig9-tracking", set=["controller.estimates.no_such_key=1"])
    """)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*ConfigError*no_such_key*no such key*"])


# ---- the runtime -----------------------------------------------------------------

RUNTIME_SIM = """
from svsdp.testing.criteria import assert_tracking_error


def test_sim(svsdp_runtime):
    rt = svsdp_runtime("sim")
    client = rt.client
    assert client.latest_status(5.0).state_name == "DISABLED"
    client.send_command("ENABLE")
    client.wait_for(lambda s: s.state_name == "READY", 15.0)
    client.take_telemetry()
    client.send_command("MOVE_TO", 0.30)
    client.wait_for(lambda s: s.state_name == "TRACKING", 5.0)
    client.wait_for(lambda s: s.state_name == "READY", 15.0)
    telemetry = client.take_telemetry()
    assert_tracking_error(telemetry, 1e-3)
    # controller.trajectory.v_max=0.05 (--svsdp-set) reached the runtime's controller
    top = max(abs(t.xdot_ref_mps) for t in telemetry)
    assert 0.04 < top <= 0.05 + 1e-9, top
    assert rt.stop() == 0, rt.stderr
    info = rt.summary()
    assert info["io"] == "sim" and info["commands_accepted"] == 2
    assert rt.domain_id != 0
"""


def test_runtime_fixture_sim_with_set(pytester):
    result = run_user_tests(pytester, RUNTIME_SIM, "--svsdp-set", "controller.trajectory.v_max=0.05",
                            "--svsdp-set", "scenario.duration=1.0")
    result.assert_outcomes(passed=1)


def test_runtime_fixture_slcan(pytester):
    result = run_user_tests(pytester, """
        def test_slcan(svsdp_runtime):
            with svsdp_runtime("slcan", initial=(0.30, 17.3e5, 25.0e5)) as rt:
                rt.client.send_command("ENABLE")
                rt.client.wait_for(lambda s: s.state_name == "READY", 30.0)
                rig = rt.rig.report()
                assert rig["drive_commands"] > 100 and abs(rig["x_m"] - 0.30) < 5e-3
                rt.client.send_command("DISABLE")
                rt.client.wait_for(lambda s: s.state_name == "DISABLED", 5.0)
                assert rt.stop() == 0, rt.stderr
                info = rt.summary()
                assert info["io"] == "slcan" and info["rx_frames"] > 100
    """)
    result.assert_outcomes(passed=1)


def test_runtime_fixture_ends_the_runtime_of_a_failed_test(pytester):
    result = run_user_tests(pytester, """
        import pathlib


        def test_fails(svsdp_runtime):
            rt = svsdp_runtime("sim")
            pathlib.Path("pid").write_text(str(rt.process.pid))
            assert rt.client.latest_status(5.0).state_name == "READY"
    """)
    result.assert_outcomes(failed=1)
    pid = int((pytester.path / "pid").read_text())
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def test_runtime_fixture_without_the_binary_fails_and_says_so(pytester):
    result = run_user_tests(pytester, """
        def test_no_binary(svsdp_runtime):
            svsdp_runtime("sim")
    """, "--svsdp-runtime", str(pytester.path / "no-such-runtime"))
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*svsdp-runtime not found at */no-such-runtime*"])
