"""Linear analysis: the compensators W1/W2, the RGA of the original and the
compensated system (paper fig. 5) and the loop margins of the controller as
designed (paper eq. 23, table II; the acceptance in docs/control.md, "Loop margins")."""
import json
import math

import control
import numpy as np
import pytest

from conftest import CONFIGS

X_MID, P_MID = 0.35, 30.0e5
POSITIONS = np.linspace(0.05, 0.65, 13)
PRESSURES = (4.0e5, 30.0e5, 100.0e5)


@pytest.fixture(scope="module")
def ctrl(plant_params):
    from svsdp.control import controller as cm
    return cm.Controller(plant_params, cm.load_config(CONFIGS / "controller.yaml"))


@pytest.fixture(scope="module")
def lin_plant(plant_params):
    from svsdp.sim.plant import Plant
    return Plant(plant_params)


@pytest.fixture(scope="module")
def table(lin_plant, ctrl):
    from svsdp.analysis.loops import margin_table
    return margin_table(lin_plant, ctrl, POSITIONS, PRESSURES)


def rows(table, loop, p0):
    return [r for r in table["loops"] if r["loop"] == loop and r["p0_Pa"] == p0]


# ---- W1, W2 ------------------------------------------------------------------

@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("x", [0.0, 0.05, 0.35, 0.65, 0.7])
def test_w1_inverts_the_forward_map(ctrl, x, direction):
    from svsdp.analysis import linear
    geo = linear.geometry(ctrl, x)
    forward = linear.forward_matrix(ctrl, geo, direction)   # [QL, QH, Q0] from [wm, QAV, QBV]
    w1 = linear.w1_matrix(ctrl, geo, direction)             # [wm, QAV, QBV] from [QL, QH]
    np.testing.assert_allclose(forward @ w1, [[1, 0], [0, 1], [0, 0]], atol=1e-12)
    scale = np.abs(w1).max(axis=1, keepdims=True)            # rows in rad/s and m^3/s per m^3/s
    np.testing.assert_allclose(w1 / scale, np.linalg.inv(forward)[:, :2] / scale, atol=1e-12)


def test_w2_gives_load_and_level_pressure(ctrl):
    from svsdp.analysis import linear
    geo = linear.geometry(ctrl, X_MID)
    pA, pB = 41e5, 33e5
    np.testing.assert_allclose(linear.w2_matrix(geo) @ [X_MID, pA, pB],
                               [X_MID, pA - geo.alpha * pB, pA + geo.h * pB])
    assert geo.h == pytest.approx(geo.volume_b_m3 / (geo.alpha * geo.volume_a_m3))


@pytest.mark.parametrize("x", [0.05, 0.35, 0.65])
@pytest.mark.parametrize("ql, qh", [(2e-4, 1e-5), (2e-4, -3e-5), (-2e-4, 1e-5), (-1e-4, -2e-5)])
def test_c_w1_agrees_with_python_w1(ctrl, x, ql, qh):
    from svsdp.analysis import linear
    ffi, lib = ctrl.ffi, ctrl.lib
    dec = ffi.addressof(ctrl.params, "decoupler")
    g, scm, out = ffi.new("svsdp_w2_t *"), ffi.new("svsdp_scm_state_t *"), ffi.new("svsdp_w1_t *")
    lib.svsdp_decoupler_w2(dec, x, 30e5, 30e5, g)
    lib.svsdp_scm_init(scm)
    lib.svsdp_decoupler_w1(dec, scm, g, ql, qh, out)
    direction = 1 if ql > 0 else -1
    assert out.direction == direction
    geo = linear.geometry(ctrl, x)
    expected = linear.w1_matrix(ctrl, geo, direction) @ [ql, qh]
    np.testing.assert_allclose([out.wm_radps, out.q_av_m3ps, out.q_bv_m3ps], expected, rtol=1e-9)
    lam, dlt = linear.lambda_delta(ctrl, geo, direction)
    assert out.qh_max_m3ps == pytest.approx((geo.alpha + geo.h) * dlt * expected[0], rel=1e-9)


# ---- the linear controllers are the C blocks ---------------------------------

def test_motion_controller_model_matches_the_c_block(ctrl):
    """Constant position error and load pressure: the C block's output over
    100 cycles against the step response of loops.motion_controller. The
    block's static-load estimate starts at zero and low-passes pL with
    tau_load (the reference creeps at 1 nm/s: no friction band blend), so
    the damping acts on a high-pass of pL, which the model carries."""
    from svsdp.analysis import linear, loops
    ffi, lib = ctrl.ffi, ctrl.lib
    dt, n, err, pA, pB = 1e-3, 100, 1e-3, 40e5, 30e5
    g, state = ffi.new("svsdp_w2_t *"), ffi.new("svsdp_motion_state_t *")
    lib.svsdp_decoupler_w2(ffi.addressof(ctrl.params, "decoupler"), X_MID, pA, pB, g)
    assert lib.svsdp_motion_init(ffi.addressof(ctrl.params, "motion"), state) == lib.SVSDP_OK
    inp, out = ffi.new("svsdp_motion_inputs_t *"), ffi.new("svsdp_motion_outputs_t *")
    inp.x_ref_m, inp.x_m, inp.dt_s, inp.v_ref_mps = X_MID + err, X_MID, dt, 1e-9
    state.pL_load_Pa, state.load_known = 0.0, 1
    c_out = []
    for _ in range(n):
        lib.svsdp_motion_step(ffi.addressof(ctrl.params, "motion"), ffi.addressof(ctrl.params, "decoupler"),
                              state, g, inp, out)
        c_out.append(out.ql_m3ps)
    t = np.arange(n) * dt
    model = loops.motion_controller(ctrl, linear.geometry(ctrl, X_MID))
    u = np.vstack([np.full(n, -err), np.full(n, g.pL_Pa)])   # controller inputs: x - x_ref, pL - pL_ff
    resp = np.ravel(control.forced_response(model, t, u).outputs)
    # the response crosses zero (the high-pass decays as the PI grows): 1 % of its peak absolute
    np.testing.assert_allclose(c_out, resp, rtol=0.03, atol=0.01 * np.max(np.abs(resp)))


def test_level_controller_model_matches_the_c_block(ctrl):
    from svsdp.analysis import linear, loops
    ffi, lib = ctrl.ffi, ctrl.lib
    dt, n = 1e-3, 400
    g, state = ffi.new("svsdp_w2_t *"), ffi.new("svsdp_level_state_t *")
    lib.svsdp_decoupler_w2(ffi.addressof(ctrl.params, "decoupler"), X_MID, 28e5, 28e5, g)
    assert lib.svsdp_level_init(ffi.addressof(ctrl.params, "level"), state) == lib.SVSDP_OK
    inp, out = ffi.new("svsdp_level_inputs_t *"), ffi.new("svsdp_level_outputs_t *")
    inp.qh_min_m3ps, inp.qh_max_m3ps, inp.dt_s = -1.0, 1.0, dt
    c_out = []
    for _ in range(n):
        lib.svsdp_level_step(ffi.addressof(ctrl.params, "level"), state, g, inp, out)
        c_out.append(out.qh_m3ps)
    error = out.error_Pa
    assert error > 1e5
    t = np.arange(n) * dt
    resp = control.forced_response(loops.level_controller(ctrl, linear.geometry(ctrl, X_MID)), t,
                                   np.full(n, -error)).outputs.ravel()      # input pH - pH_ref
    # Tustin filter and forward-Euler integral: about one sample apart once the filter has settled
    np.testing.assert_allclose(c_out[100:], resp[100:], rtol=0.02)


# ---- RGA (paper fig. 5) --------------------------------------------------------

@pytest.fixture(scope="module")
def rga(lin_plant, ctrl):
    from svsdp.analysis.linear import rga_sweep
    return rga_sweep(lin_plant, ctrl, X_MID, P_MID, np.logspace(0, 3, 301))


def band(rga, key, lo=1.0, hi=100.0, which="rga_number"):
    w = np.array(rga["w_radps"])
    return np.array(rga[key][which])[(w >= lo) & (w <= hi)]


def test_rga_of_a_triangular_matrix_is_identity():
    from svsdp.analysis.linear import rga, rga_number
    g = np.array([[2.0 + 1j, 0.0], [5.0, -3.0j]])
    np.testing.assert_allclose(rga(g), np.eye(2), atol=1e-15)
    assert rga_number(np.array([[1.0, 1.0], [-1.0, 1.0]])) == pytest.approx(2.0)


def test_compensated_system_is_decoupled(rga):
    numbers = band(rga, "compensated")
    assert numbers.max() < 0.1, f"RGA number of W2 G W1 up to {numbers.max():.3g} in 1-100 rad/s"
    # the other pairing is the wrong one: RGA number 4 for a decoupled 2x2
    np.testing.assert_allclose(band(rga, "compensated", which="rga_number_anti_diagonal"), 4.0, atol=0.1)


def test_original_system_is_coupled(rga):
    numbers = band(rga, "original")
    assert numbers.max() > 1.0, f"original RGA number only up to {numbers.max():.3g} in 1-100 rad/s"
    assert numbers.min() > 0.2   # even below the hydraulic resonance the diagonal relative gains are far from 1
    assert all(s["rga_number_max"] > 1.0 for s in rga["original_subsystems"])


# ---- margins -------------------------------------------------------------------

@pytest.mark.parametrize("p0", [4.0e5, 30.0e5])
def test_motion_loop_margins(table, p0):
    bad = [(r["x_m"], round(r["pm_deg"], 1), round(r["gm_dB"], 1)) for r in rows(table, "motion", p0)
           if not (r["pm_deg"] >= 45.0 and r["gm_dB"] >= 6.0 and r["closed_loop_stable"])]
    assert not bad, f"motion loop at {p0 / 1e5:g} bar below 45 deg / 6 dB at (x, PM, GM) {bad}"


@pytest.mark.parametrize("p0", PRESSURES)
def test_level_loop_margins(table, p0):
    bad = [(r["x_m"], round(r["pm_deg"], 1), round(r["gm_dB"], 1)) for r in rows(table, "level", p0)
           if not (r["pm_deg"] >= 50.0 and r["gm_dB"] >= 10.0 and r["closed_loop_stable"])]
    assert not bad, f"level loop at {p0 / 1e5:g} bar below 50 deg / 10 dB at (x, PM, GM) {bad}"


def test_margins_json_round_trip(table):
    doc = json.loads(json.dumps(table))
    assert len(doc["loops"]) == 2 * len(POSITIONS) * len(PRESSURES)
    for row in doc["loops"]:
        assert set(row) >= {"loop", "x_m", "p0_Pa", "num", "den", "pm_deg", "gm_dB", "wc_radps"}
        with np.errstate(over="ignore", invalid="ignore"):
            gm, pm, _sm, _w180, wc, _wms = control.stability_margins(control.tf(row["num"], row["den"]))
        assert pm == pytest.approx(row["pm_deg"], rel=1e-9, abs=1e-9)
        assert 20 * math.log10(gm) == pytest.approx(row["gm_dB"], rel=1e-9, abs=1e-9)
        assert wc == pytest.approx(row["wc_radps"], rel=1e-9)


@pytest.mark.parametrize("loop", ["motion", "level"])
@pytest.mark.parametrize("x, p0", [(0.05, 30e5), (0.35, 4e5), (0.65, 100e5)])
def test_exported_transfer_function_is_the_loop(lin_plant, ctrl, loop, x, p0):
    """num/den reproduce the state-space loop's frequency response."""
    from svsdp.analysis import loops
    row = loops.loop_report(lin_plant, ctrl, x, p0, loop)
    sys = loops.open_loop(lin_plant, ctrl, x, p0, loop)
    w = np.logspace(-1, 3.5, 200)
    tf = control.tf(row["num"], row["den"])
    np.testing.assert_allclose(tf(1j * w), sys(1j * w).ravel(), rtol=1e-3)


def test_margins_see_the_delay(lin_plant, ctrl):
    """Phase margin falls by about wc * delay when the 1 ms delay is added."""
    from svsdp.analysis import loops
    with_delay = loops.loop_report(lin_plant, ctrl, X_MID, P_MID, "level")
    without = loops.loop_report(lin_plant, ctrl, X_MID, P_MID, "level", delay_s=0.0)
    drop = without["pm_deg"] - with_delay["pm_deg"]
    assert drop == pytest.approx(math.degrees(with_delay["wc_radps"] * 1e-3), rel=0.1)


# ---- command line ----------------------------------------------------------------

def test_cli_writes_json_and_plots(tmp_path):
    import pathlib
    import subprocess
    import sys
    svsdp = str(pathlib.Path(sys.executable).with_name("svsdp"))
    for tool, extra in (("poles", ["--n", "5"]), ("rga", ["--n", "31"]), ("margins", ["--n", "3"])):
        proc = subprocess.run([svsdp, "analyze", tool, *extra, "--json", str(tmp_path / f"{tool}.json"),
                               "--plot", str(tmp_path / f"{tool}.png")], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert (tmp_path / f"{tool}.png").stat().st_size > 10000
    poles = json.loads((tmp_path / "poles.json").read_text())
    assert len(poles["positions"]) == 5 and len(poles["positions"][0]["eigenvalues"]) == 10
    rga = json.loads((tmp_path / "rga.json").read_text())
    assert len(rga["compensated"]["rga_number"]) == 31
    margins = json.loads((tmp_path / "margins.json").read_text())
    assert {(r["loop"], r["p0_Pa"]) for r in margins["loops"]} == {(l, p) for l in ("motion", "level", "force")
                                                                   for p in PRESSURES}
