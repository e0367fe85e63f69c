"""The valve-controlled drive baseline (svsdp_vcd.h, svsdp.sim.vcd): parameter
checks, volume and power balances recomputed here from the outputs, step
halving, direction, input rejection, and the closed loop on fig9-tracking
under the paper's 20 kN load (fig. 10)."""
import math
import pathlib

import numpy as np
import pytest

from svsdp import config
from svsdp.control import controller
from svsdp.sim import scenario, vcd
from svsdp.sim.plant import ffi, lib
from svsdp.sim.cstruct import to_record

CONFIGS = pathlib.Path(__file__).resolve().parents[1] / "configs"
FIG9 = CONFIGS / "scenarios" / "fig9-tracking.yaml"
LOAD_N = 20e3


@pytest.fixture(scope="module")
def vcd_values():
    return vcd.load_values(CONFIGS / "vcd.yaml")


@pytest.fixture(scope="module")
def controller_values():
    return controller.load_config(CONFIGS / "controller.yaml")


def beta_doc(P, p):
    """Effective bulk modulus written from docs/plant-model.md (not the C++)."""
    patm, kappa, eps = P["fluid.atmospheric_pressure"], P["fluid.polytropic_index"], P["fluid.air_fraction"]
    pabs = p + patm
    air = ((1 - eps) / eps * (pabs / patm) ** (1 / kappa) + 1) * kappa * pabs
    return 1 / (1 / P["fluid.bulk_modulus_oil"] + 1 / air)


def areas(P):
    Ap = math.pi / 4 * P["cylinder.piston_diameter"] ** 2
    return Ap, Ap - math.pi / 4 * P["cylinder.rod_diameter"] ** 2


def hold_pressure_a(P, pB_Pa, load_N=LOAD_N):
    """pA that carries the load at rest with pB: pA Ap - pB Ar = F."""
    Ap, Ar = areas(P)
    return (load_N + pB_Pa * Ar) / Ap


# open-loop program: (duration s, valve command) under 20 kN, switching on
# the 250 us grid; extends, then retracts (the load overruns), then holds
PROGRAM = [(0.4, 0.5), (0.4, -0.4), (0.2, 0.0)]


def rollout(plant_params, vcd_values, dt_s, program=PROGRAM, load_N=LOAD_N, x0=0.3):
    """Outputs after every step (with the reset state first) as a structured array."""
    drive = vcd.Vcd(plant_params, vcd_values)
    pB0 = 25e5
    drive.reset(x0, hold_pressure_a(plant_params, pB0, load_N), pB0)
    rows = [to_record(ffi, drive.state.out, vcd.OUTPUT_DTYPE)]
    for duration, u in program:
        for _ in range(int(round(duration / dt_s))):
            assert drive.step(u, load_N, dt_s) == lib.SVSDP_PLANT_OK
            rows.append(to_record(ffi, drive.state.out, vcd.OUTPUT_DTYPE))
    return np.array(rows), drive


def trapz(y, t):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


# --- parameters -------------------------------------------------------------

def test_parameter_out_of_range_names_parameter_value_and_unit(plant_params, vcd_values):
    bad = dict(vcd_values, **{"supply.pressure": 140.0})   # bar typed for Pa
    with pytest.raises(ValueError) as err:
        vcd.Vcd(plant_params, bad)
    message = str(err.value)
    assert "supply.pressure" in message and "140" in message and "Pa" in message
    bad = dict(vcd_values, **{"valve.flow_coefficient": 2.5e-3})
    with pytest.raises(ValueError, match=r"valve\.flow_coefficient.*0\.0025.*m\^3/\(s\*Pa\^0\.5\)"):
        vcd.Vcd(plant_params, bad)
    bad = dict(vcd_values, **{"integration.step": 5e-4})
    with pytest.raises(ValueError, match=r"integration\.step.*0\.0005.* s"):
        vcd.Vcd(plant_params, bad)


def test_supply_below_tank_and_invalid_cylinder_refused(plant_params, vcd_values):
    bad = dict(vcd_values, **{"supply.pressure": 1.1e6})   # in range, but a 10 bar tank
    with pytest.raises(ValueError, match="supply.pressure.*tank pressure"):
        vcd.Vcd(dict(plant_params, **{"fluid.tank_pressure": 1.0e6}), bad)
    model = ffi.new("svsdp_vcd_model_t *")
    zeroed = ffi.new("svsdp_plant_model_t *")
    params = vcd.Vcd(plant_params, vcd_values)._raw
    err = ffi.new("char[256]")
    assert lib.svsdp_vcd_create(model, zeroed, params, err, 256) == lib.SVSDP_PLANT_E_PARAM
    assert "svsdp_plant_create" in ffi.string(err).decode()


def test_yaml_unit_and_key_checked(tmp_path):
    text = (CONFIGS / "vcd.yaml").read_text()
    wrong_unit = tmp_path / "vcd.yaml"
    wrong_unit.write_text(text.replace("pressure: {value: 140.0e5, unit: Pa", "pressure: {value: 140.0, unit: bar"))
    with pytest.raises(config.ConfigError, match=r"supply\.pressure: unit 'bar' given, expected 'Pa'"):
        vcd.load_values(wrong_unit)
    with pytest.raises(config.ConfigError, match="valve.dampign.*no such key"):
        vcd.load_values(CONFIGS / "vcd.yaml", {"valve.dampign": 0.7})


def test_every_table_row_is_in_the_yaml(vcd_values):
    names = {row["name"] for row in vcd.param_table()}
    assert names <= set(vcd_values)
    assert set(vcd_values) - names == set(vcd.CONTROLLER_KEYS)


# --- conservation ------------------------------------------------------------

@pytest.fixture(scope="module")
def program_run(plant_params, vcd_values):
    return rollout(plant_params, vcd_values, vcd_values["integration.step"])


def test_volume_balance_per_chamber(plant_params, program_run):
    """Integrated valve flow = swept volume + compressed volume, per chamber:
    int q_a dt - int q_LAB dt = Ap dx + int VA/beta dpA (and B likewise),
    with beta from the documented law, not the model's output."""
    log, drive = program_run
    P = plant_params
    Ap, Ar = areas(P)
    t, x = log["t_s"], log["x_m"]
    va = P["cylinder.dead_volume_a"] + x * Ap
    vb = P["cylinder.dead_volume_b"] + (P["cylinder.stroke"] - x) * Ar
    leak = trapz(log["q_leak_ab_m3ps"], t)
    for name, flow_in, swept, volume, p in (
            ("A", trapz(log["q_a_m3ps"], t) - leak, Ap * (x[-1] - x[0]), va, log["pA_Pa"]),
            ("B", -trapz(log["q_b_m3ps"], t) + leak, -Ar * (x[-1] - x[0]), vb, log["pB_Pa"])):
        c = volume / beta_doc(P, p)
        compressed = float(np.sum(0.5 * (c[1:] + c[:-1]) * np.diff(p)))
        throughput = trapz(np.abs(np.gradient(volume, t)), t)
        # the test means something only if compression is a real part of it
        assert abs(compressed) > 0.02 * throughput, name
        residual = flow_in - swept - compressed
        assert abs(residual) < 0.01 * abs(compressed), (name, residual, compressed)
    assert drive.state.cavitation_events == 0


def test_power_balance(plant_params, vcd_values, program_run):
    """ps q_supply = output + throttling + friction + kinetic + compression +
    tank return (pT q_tank) + cylinder leakage, integrated over the program."""
    log, drive = program_run
    P = plant_params
    ps = vcd_values["supply.pressure"]
    np.testing.assert_allclose(log["supply_power_W"], ps * log["q_supply_m3ps"], rtol=1e-12, atol=1e-9)
    Ap, Ar = areas(P)
    t, x, v = log["t_s"], log["x_m"], log["xdot_mps"]
    e_supply = trapz(log["supply_power_W"], t)
    e_out = trapz(log["hydraulic_output_power_W"], t)
    np.testing.assert_allclose(log["hydraulic_output_power_W"][1:], v[1:] * LOAD_N, rtol=1e-12)
    e_throttle = trapz(log["throttling_loss_W"], t)
    assert np.all(log["throttling_loss_W"] >= 0.0)
    e_friction = trapz(log["friction_force_N"] * v, t)
    e_stop = -trapz(log["end_stop_force_N"] * v, t)
    e_kinetic = 0.5 * P["mechanics.moving_mass"] * (v[-1] ** 2 - v[0] ** 2)
    e_tank = trapz(P["fluid.tank_pressure"] * log["q_tank_m3ps"], t)
    e_leak = trapz((log["pA_Pa"] - log["pB_Pa"]) * log["q_leak_ab_m3ps"], t)
    e_comp = 0.0
    for volume, p in ((P["cylinder.dead_volume_a"] + x * Ap, log["pA_Pa"]),
                      (P["cylinder.dead_volume_b"] + (P["cylinder.stroke"] - x) * Ar, log["pB_Pa"])):
        c = p * volume / beta_doc(P, p)
        e_comp += float(np.sum(0.5 * (c[1:] + c[:-1]) * np.diff(p)))
    assert e_supply >= e_out + e_throttle
    accounted = e_out + e_throttle + e_friction + e_stop + e_kinetic + e_comp + e_tank + e_leak
    # closes to the integration error (about 1e-7 here); 0.1 % still sees the
    # P->T leakage (1.3 % of the supply energy) or any single term left out
    assert accounted == pytest.approx(e_supply, rel=1e-3), (e_supply, e_out, e_throttle, e_friction, e_comp, e_tank)
    # at rest with the spool centred only the P->T leakage is drawn
    rest = log[-1]
    leak_flow = vcd_values["valve.leakage"] * (ps - P["fluid.tank_pressure"])
    assert rest["q_supply_m3ps"] == pytest.approx(leak_flow, rel=1e-3)


# --- numerics and directions ----------------------------------------------------

def test_halving_the_step_changes_x_and_pressures_by_less_than_0p1_percent(plant_params, vcd_values):
    coarse, _ = rollout(plant_params, vcd_values, 2.5e-4)
    fine, _ = rollout(plant_params, vcd_values, 1.25e-4)
    fine = fine[::2]
    assert len(fine) == len(coarse)
    travel = np.max(np.abs(coarse["x_m"] - coarse["x_m"][0]))
    assert travel > 0.02
    assert np.max(np.abs(fine["x_m"] - coarse["x_m"])) < 1e-3 * travel
    for name in ("pA_Pa", "pB_Pa"):
        assert np.max(np.abs(fine[name] - coarse[name]) / np.abs(coarse[name])) < 1e-3, name


@pytest.mark.parametrize("load_N", [0.0, LOAD_N])
def test_positive_command_extends_negative_retracts(plant_params, vcd_values, load_N):
    for u, sign in ((0.3, 1.0), (-0.3, -1.0)):
        log, _ = rollout(plant_params, vcd_values, 2.5e-4, program=[(0.3, u)], load_N=load_N)
        dx = log["x_m"][-1] - log["x_m"][0]
        assert sign * dx > 0.01, (u, load_N, dx)
        assert sign * log["xdot_mps"][-1] > 0.0
        assert sign * log["q_a_m3ps"][-1] > 0.0 and sign * log["q_b_m3ps"][-1] > 0.0


def test_command_clamped_and_flagged(plant_params, vcd_values):
    over, _ = rollout(plant_params, vcd_values, 2.5e-4, program=[(0.1, 1.5)])
    full, _ = rollout(plant_params, vcd_values, 2.5e-4, program=[(0.1, 1.0)])
    assert np.all(over["valve_cmd_clamped"][1:] == 1) and np.all(full["valve_cmd_clamped"] == 0)
    np.testing.assert_array_equal(over["x_m"], full["x_m"])


def test_nan_input_and_bad_step_rejected_state_unchanged(plant_params, vcd_values):
    drive = vcd.Vcd(plant_params, vcd_values)
    drive.reset(0.3, 80e5, 25e5)
    before = list(drive.state.s)
    for u, f in ((math.nan, 0.0), (0.0, math.nan), (math.inf, 0.0), (0.0, -math.inf)):
        assert drive.step(u, f) == lib.SVSDP_PLANT_E_INPUT
    for dt in (0.0, -1e-4, math.nan, 3e-4):
        assert drive.step(0.1, 0.0, dt) == lib.SVSDP_PLANT_E_STEP
    assert list(drive.state.s) == before and drive.state.steps == 0
    assert lib.svsdp_vcd_reset(drive.model, drive.state, 0.8, 1e5, 1e5) == lib.SVSDP_PLANT_E_INPUT
    assert lib.svsdp_vcd_reset(drive.model, drive.state, 0.3, math.nan, 1e5) == lib.SVSDP_PLANT_E_INPUT


# --- closed loop -------------------------------------------------------------------

def fig9_at_20kN(plant_params, equilibrium: bool):
    """fig9-tracking with the 20 kN load table; equilibrium: chamber A
    starts at the pressure that carries the load (as after holding it)."""
    overrides = {"inputs.load_force.points": [[0.0, LOAD_N]]}
    if equilibrium:
        base = scenario.load(FIG9)
        overrides["initial.pressure_a"] = hold_pressure_a(plant_params, base.pB0_Pa)
    return scenario.load(FIG9, overrides)


@pytest.mark.parametrize("equilibrium", [False, True])
def test_fig9_tracking_at_20kN(plant_params, vcd_values, controller_values, equilibrium):
    sc = fig9_at_20kN(plant_params, equilibrium)
    run = vcd.run_vcd(sc, plant_params, vcd_values, controller_values)
    assert run["sequence_done"] and not run["refusals"]
    assert run["cavitation_events"] == 0 and run["u_clamped_cycles"] == 0
    t, error = run["t_s"], run["x_ref_m"] - run["x_m"]
    moves = [r for r in run["requests"] if r["request"] == "move"]
    assert [m["target_m"] for m in moves] == [0.60, 0.15, 0.40]
    first_move = moves[0]["t_s"]
    tracking = t >= first_move
    assert np.max(np.abs(error[tracking])) < 1e-3
    # the load is taken up before the first move (the scenario starts with
    # chamber A at 17 bar, not at the 81 bar that carry 20 kN)
    assert np.max(np.abs(error[(t > first_move - 0.1) & (t < first_move)])) < 0.1e-3
    if equilibrium:
        assert np.max(np.abs(error)) < 1e-3
    assert run["x_m"][-1] == pytest.approx(0.40, abs=0.1e-3)
    # the reference is the library's S-curve: a long move of D takes
    # D/v + v/a + a/j, its speed is the derivative of its position
    v_max, a_max, j_max = (controller_values[f"trajectory.{k}"] for k in ("v_max", "a_max", "j_max"))
    assert np.max(np.abs(run["v_ref_mps"])) == pytest.approx(v_max, rel=1e-9)
    starts = np.flatnonzero(np.diff((run["v_ref_mps"] != 0).astype(int)) == 1)
    ends = np.flatnonzero(np.diff((run["v_ref_mps"] != 0).astype(int)) == -1)
    for (s, e), distance in zip(zip(starts, ends), (0.55, 0.45, 0.25)):
        duration = (e - s) * sc.control_period_s
        assert duration == pytest.approx(distance / v_max + v_max / a_max + a_max / j_max, abs=2e-3)
    np.testing.assert_allclose(np.gradient(run["x_ref_m"], t)[tracking], run["v_ref_mps"][tracking], atol=3e-3)
    # no sustained oscillation of the hydraulic mode while cruising
    cruise = (t > 2.0) & (t < 4.0)
    assert np.ptp(run["pA_Pa"][cruise]) < 0.5e5
    # power: the sampled mean and the energy over every step agree, and the
    # supply delivers more than the useful output
    mean_in = float(np.mean(run["power_in_W"]))
    assert run["energy_in_J"] / sc.duration_s == pytest.approx(mean_in, rel=0.01)
    np.testing.assert_allclose(run["power_out_W"], run["xdot_mps"] * run["load_force_N"])
    assert mean_in > float(np.mean(run["power_out_W"])) + float(np.mean(run["throttling_loss_W"]))
