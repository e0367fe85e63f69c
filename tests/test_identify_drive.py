"""Drive identification (paper section 3): excitation files and their
spectra, ARX/ARMAX on a simulated speed loop with the drive parameters of
configs/plant.yaml, the reduction to a second-order model, the CLI, MCAP
input (telemetry, simulator log, the plant simulator end to end) and the
rejection of bad input with the line or channel at fault.

The test data are generated here, independently of svsdp.ident.drive: the
continuous loop wn^2 / (s^2 + 2 zeta wn s + wn^2) with an input delay of
0.75 ms (1.5 samples) is sampled exactly with scipy's cont2discrete (zoh) at
dt / 4, where the delay is 6 whole steps, run with dlsim on the held input
and read back every 4th step."""
import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import yaml
from scipy import optimize, signal

from conftest import PLANT_YAML
from svsdp.cli import identify_drive as cli_ident
from svsdp.ident import drive as identify, excite

_drive = yaml.safe_load(PLANT_YAML.read_text())["drive"]
WN = float(_drive["natural_frequency"]["value"])       # 753.98 rad/s
ZETA = float(_drive["damping"]["value"])               # 0.5
DT = 5e-4
DELAY = 0.75e-3
SUB = 4                                                # DELAY = 6 steps of DT / SUB
C_NOISE = (1.0, 0.5)                                   # C(q) of the coloured disturbance
WHITE_STD = 0.15                                       # rad/s measurement noise
COLOURED_E_STD = 0.03                                  # innovation of C/A e (about 0.17 rad/s after 1/A)


def loop_response(u: np.ndarray, delay_s: float = DELAY, dt: float = DT, sub: int = SUB) -> np.ndarray:
    """Exact sampled response of the delayed second-order loop to u held per sample."""
    h = dt / sub
    steps = int(round(delay_s / h))
    assert abs(steps * h - delay_s) < 1e-12
    a, b, c, d, _ = signal.cont2discrete(signal.tf2ss([WN ** 2], [1.0, 2 * ZETA * WN, WN ** 2]), h, method="zoh")
    fine = np.repeat(u, sub)
    fine = np.r_[np.zeros(steps), fine[:len(fine) - steps]]
    _, y, _ = signal.dlsim((a, b, c, d, h), fine)
    return y[::sub, 0]


def noisy_record(u, t, seed=3):
    y0 = loop_response(u)
    rng = np.random.default_rng(seed)
    a_true = signal.cont2discrete(([WN ** 2], [1.0, 2 * ZETA * WN, WN ** 2]), DT, method="zoh")[1]
    coloured = signal.lfilter(C_NOISE, a_true, COLOURED_E_STD * rng.standard_normal(len(u)))
    white = WHITE_STD * rng.standard_normal(len(u))
    return identify.Record(t, u, y0 + coloured + white, "synthetic", "csv"), y0


def read_excite(path) -> np.ndarray:
    """The (t_s, u) rows of an excitation CSV, after its '#' lines and the column names."""
    lines = [line for line in pathlib.Path(path).read_text().splitlines() if line and not line.startswith("#")]
    assert lines[0] == "t_s,u"
    return np.array([[float(v) for v in line.split(",")] for line in lines[1:]])


def errors(report):
    r = report["second_order"]
    return r["wn_radps"] / WN - 1.0, r["zeta"] / ZETA - 1.0


@pytest.fixture(scope="module")
def prbs_signal():
    return excite.generate("prbs", 6.0, 5.0, dt_s=DT, seed=1, f_max_hz=250.0)


@pytest.fixture(scope="module")
def coloured(prbs_signal):
    t, u, _ = prbs_signal
    record, y0 = noisy_record(u, t)
    return record, identify.identify_drive(record, "armax", quiet=True), identify.identify_drive(record, "arx")


# ------------------------------------------------------------ excitation

@pytest.mark.parametrize("bits", range(2, 17))
def test_lfsr_taps_are_maximal_length(bits):
    period = 2 ** bits - 1
    x = excite.lfsr_bits(bits, 2 * period, 1)
    assert np.array_equal(x[:period], x[period:])
    # no shorter period: a maximal sequence has exactly 2^(n-1) ones per period and no proper divisor period
    assert x[:period].sum() == 2 ** (bits - 1)
    for p in range(1, period):
        if period % p == 0:
            assert not np.array_equal(x[:period - p], x[p:period]), p


def _line_spectrum(u, period_samples):
    """|FFT| / n over whole periods and the bin index step of one line spacing."""
    periods = len(u) // period_samples
    assert periods >= 1
    seg = u[:periods * period_samples]
    return np.abs(np.fft.rfft(seg)) / len(seg), periods


def test_prbs_spectrum_is_what_the_header_says(tmp_path):
    path = tmp_path / "prbs.csv"
    t, u, header = excite.generate("prbs", 4.0, 2.0, dt_s=DT, seed=7, f_min_hz=2.0, f_max_hz=250.0, offset=10.0)
    excite.write_csv(path, t, u, header)
    h = excite.read_header(path)
    data = read_excite(path)
    assert h["kind"] == "prbs" and h["seed"] == 7 and h["dt_s"] == DT and h["amplitude"] == 2.0
    assert np.allclose(data[:, 0], np.arange(len(data)) * DT) and len(data) == h["samples"] == 8000
    assert set(np.unique(data[:, 1])) == {8.0, 12.0}
    clock = h["clock_samples"]

    def hold(f, m):                                           # power envelope of an m-sample hold
        x = np.pi * np.asarray(f) * DT
        return (np.sin(m * x) / (m * np.sin(x))) ** 2

    top = h["band_Hz"][1]
    assert clock == 3 and hold(top, 3) == pytest.approx(0.5, abs=1e-9) and top >= 250.0
    assert hold(250.0, 4) < 0.5                               # the slowest clock that still reaches f_max
    assert h["period_samples"] == (2 ** h["bits"] - 1) * clock
    assert h["line_spacing_Hz"] <= 2.0 < 2 * h["line_spacing_Hz"] and h["band_Hz"][0] == h["line_spacing_Hz"]
    spec, periods = _line_spectrum(data[:, 1] - 10.0, h["period_samples"])
    f = np.fft.rfftfreq(periods * h["period_samples"], DT)
    lines = np.arange(periods, len(spec), periods)             # bins of k / (N Tc)
    assert f[lines[0]] == pytest.approx(h["line_spacing_Hz"])
    others = np.setdiff1d(np.arange(1, len(spec)), lines)
    assert np.max(spec[others]) < 1e-9 * np.max(spec)          # nothing between the lines
    in_band = lines[f[lines] <= h["band_Hz"][1]]
    assert len(in_band) == h["lines"]
    power = spec[in_band] ** 2
    assert power.min() >= 0.5 * power[0]                       # within 3 dB up to the stated band edge ...
    beyond = lines[f[lines] > h["band_Hz"][1]][0]
    assert spec[beyond] ** 2 < 0.5 * power[0]                 # ... and not beyond it
    envelope = hold(f[in_band], clock)                         # shaped by the 3-sample hold
    assert np.allclose(power / power[0], envelope / envelope[0], rtol=1e-9)
    n = 2 ** h["bits"] - 1                                     # m-sequence: every line (N + 1) / N^2 of A^2
    assert np.allclose(power / envelope, 4.0 * (n + 1) / n ** 2, rtol=1e-9)


def test_multisine_spectrum_is_what_the_header_says(tmp_path):
    path = tmp_path / "ms.csv"
    t, u, header = excite.generate("multisine", 3.0, 4.0, dt_s=DT, seed=3, f_min_hz=2.0, f_max_hz=300.0)
    excite.write_csv(path, t, u, header)
    h = excite.read_header(path)
    u = read_excite(path)[:, 1]
    assert h["kind"] == "multisine" and h["periods"] == 6.0 and h["period_samples"] == 1000
    assert np.max(np.abs(u)) == pytest.approx(4.0, rel=1e-9)   # amplitude = peak
    spec, periods = _line_spectrum(u, h["period_samples"])
    f = np.fft.rfftfreq(len(u), DT)
    present = np.flatnonzero(spec > 1e-6 * spec.max())
    assert len(present) == h["lines"] == 150
    assert f[present[0]] == pytest.approx(h["band_Hz"][0]) and f[present[-1]] == pytest.approx(h["band_Hz"][1])
    assert np.allclose(np.diff(f[present]), h["line_spacing_Hz"])
    assert np.allclose(2 * spec[present], h["line_amplitude"], rtol=1e-9)  # equal amplitudes
    assert np.sqrt(np.mean(u ** 2)) == pytest.approx(h["rms"]) and h["crest_factor"] == pytest.approx(4.0 / h["rms"])


def test_chirp_spectrum_covers_the_stated_band(tmp_path):
    path = tmp_path / "chirp.csv"
    t, u, header = excite.generate("chirp", 4.0, 3.0, dt_s=DT, f_min_hz=2.0, f_max_hz=256.0)
    excite.write_csv(path, t, u, header)
    h = excite.read_header(path)
    u = read_excite(path)[:, 1]
    assert h["band_Hz"] == [2.0, 256.0] and h["sweep"] == "logarithmic" and h["lines"] is None
    power = np.abs(np.fft.rfft(u)) ** 2
    f = np.fft.rfftfreq(len(u), DT)
    assert power[(f >= 2.0) & (f <= 256.0)].sum() > 0.95 * power.sum()
    octaves = [power[(f >= lo) & (f < 2 * lo)].sum() for lo in 2.0 * 2.0 ** np.arange(7)]
    assert max(octaves) < 2.0 * min(octaves)                  # equal time, about equal energy per octave
    assert u[0] == 0.0 and np.max(np.abs(u)) <= 3.0


def test_excite_rejects_impossible_requests():
    with pytest.raises(ValueError, match="Nyquist"):
        excite.generate("multisine", 1.0, 1.0, dt_s=1e-3, f_max_hz=600.0)
    with pytest.raises(ValueError, match="amplitude"):
        excite.generate("prbs", 1.0, 0.0)
    with pytest.raises(ValueError, match="kind"):
        excite.generate("square", 1.0, 1.0)


# ------------------------------------------------------- identification

def test_second_order_discrete_matches_the_independent_sampling():
    """The reduced model's simulator (fractional delay) against the fine-grid cont2discrete data."""
    u = np.r_[np.zeros(3), np.ones(60), -0.5 * np.ones(40)]
    b, a = identify.second_order_discrete(1.0, WN, ZETA, DELAY, DT)
    assert np.allclose(signal.lfilter(b, a, u), loop_response(u), atol=1e-12)
    b, a = identify.second_order_discrete(1.0, WN, ZETA, 2 * DT, DT)
    assert np.allclose(signal.lfilter(b, a, u), loop_response(u, 2 * DT), atol=1e-12)


def test_noise_free_data_are_recovered_exactly(prbs_signal):
    t, u, _ = prbs_signal
    record = identify.Record(t, u, loop_response(u), "synthetic", "csv")
    report = identify.identify_drive(record, "arx")
    e_wn, e_zeta = errors(report)
    assert abs(e_wn) < 1e-6 and abs(e_zeta) < 1e-6
    assert report["second_order"]["delay_s"] == pytest.approx(DELAY, abs=1e-9)
    assert report["second_order"]["gain"] == pytest.approx(1.0, abs=1e-9)
    assert report["discrete"]["delay_samples"] == 2            # d + 1 with DELAY = 1.5 dt
    assert report["fit"]["validation_nrmse_percent"] > 99.9999
    assert report["second_order"]["fit"]["validation_nrmse_percent"] > 99.9999


def test_armax_recovers_the_drive_from_noisy_data(coloured):
    record, armax, _ = coloured
    e_wn, e_zeta = errors(armax)
    print(f"ARMAX: wn {100 * e_wn:+.2f} %, zeta {100 * e_zeta:+.2f} %, fit {armax['fit']['validation_nrmse_percent']:.2f} %,"
          f" second order {armax['second_order']['fit']['validation_nrmse_percent']:.2f} %")
    assert abs(e_wn) < 0.05 and abs(e_zeta) < 0.05
    assert armax["fit"]["validation_nrmse_percent"] > 90.0
    assert armax["second_order"]["fit"]["validation_nrmse_percent"] > 90.0
    assert armax["second_order"]["delay_s"] == pytest.approx(DELAY, abs=0.1e-3)
    assert armax["second_order"]["gain"] == pytest.approx(1.0, abs=0.02)
    d = armax["discrete"]
    assert d["orders"] == {"na": 2, "nb": 3, "nc": 2} and len(d["a"]) == 3 and len(d["b"]) == 3 and len(d["c"]) == 3
    assert d["converged"] and armax["warnings"] == []
    assert armax["input"]["validation_samples"] == 3600 and armax["input"]["estimation_samples"] == 8400


def test_armax_beats_arx_on_coloured_noise(coloured):
    """Metric: the worst relative error of wn and zeta, and the validation fit.
    ARX's equation error A w + C e is far from white, which biases it."""
    _, armax, arx = coloured
    worst_armax = max(map(abs, errors(armax)))
    worst_arx = max(map(abs, errors(arx)))
    print(f"worst |error| of wn, zeta: ARMAX {100 * worst_armax:.2f} %, ARX {100 * worst_arx:.2f} %; validation fit "
          f"ARMAX {armax['fit']['validation_nrmse_percent']:.2f} %, ARX {arx['fit']['validation_nrmse_percent']:.2f} %")
    assert worst_arx > 0.05                                    # the case does discriminate
    assert worst_armax < 0.25 * worst_arx
    assert armax["fit"]["validation_nrmse_percent"] > arx["fit"]["validation_nrmse_percent"] + 2.0


def test_armax_is_the_prediction_error_minimum(coloured):
    """The statsmodels-based estimate against an independent prediction-error
    fit: e = (A y - q^-nk B u - k) / C minimised with scipy least_squares."""
    record, armax, _ = coloured
    d = armax["discrete"]
    nk, n_est = d["delay_samples"], armax["input"]["estimation_samples"]
    u, y = record.u[:n_est], record.y[:n_est]
    start = max(2, nk + 2)

    def residual(p):
        a, b, c, k = np.r_[1.0, p[0:2]], p[2:5], np.r_[1.0, p[5:7]], p[7]
        eq = signal.lfilter(a, [1.0], y) - signal.lfilter(np.r_[np.zeros(nk), b], [1.0], u) - k
        return signal.lfilter([1.0], c, eq[start:])

    p0 = np.r_[d["a"][1:], d["b"], 0.0, 0.0, d["intercept"]]
    pem = optimize.least_squares(residual, p0, method="lm", xtol=1e-12, ftol=1e-12).x
    assert np.allclose(pem[0:5], np.r_[d["a"][1:], d["b"]], atol=3e-4)
    assert np.allclose(pem[5:7], d["c"][1:], atol=3e-3)


# ------------------------------------------------------------------ CLI

def _write_csv(path, t, u, y, extra_header="# drive test\n"):
    rows = "\n".join(f"{a:.12g},{b:.12g},{c:.12g}" for a, b, c in zip(t, u, y))
    path.write_text(extra_header + "t_s,u,y\n" + rows + "\n")


def test_cli_excite_then_identify_end_to_end(tmp_path, prbs_signal):
    exc = tmp_path / "prbs.csv"
    run = [sys.executable, "-m", "svsdp.cli"]
    proc = subprocess.run(run + ["excite", "--kind", "prbs", "--duration", "4", "--amplitude", "5", "--dt", str(DT),
                                 "--seed", "2", "--f-max", "250", "--out", str(exc)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "prbs" in proc.stdout and str(exc) in proc.stdout
    h = excite.read_header(exc)
    assert h["kind"] == "prbs" and h["seed"] == 2 and h["samples"] == 8000
    t, u = read_excite(exc).T
    record, _ = noisy_record(u, t, seed=5)
    data = tmp_path / "drive.csv"
    _write_csv(data, record.t_s, record.u, record.y)
    out, png = tmp_path / "drive.json", tmp_path / "drive.png"
    proc = subprocess.run(run + ["--quiet", "identify", "drive", "--input", str(data), "--json", str(out),
                                 "--plot", str(png)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(out.read_text())
    assert report["method"] == "armax" and report["input"]["dt_s"] == pytest.approx(DT)
    e_wn, e_zeta = errors(report)
    assert abs(e_wn) < 0.05 and abs(e_zeta) < 0.05 and report["fit"]["validation_nrmse_percent"] > 90.0
    assert {"gain", "wn_radps", "zeta", "delay_s", "fit"} <= set(report["second_order"])
    assert {"orders", "a", "b", "c", "dt_s", "delay_samples"} <= set(report["discrete"])
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    assert "wn" in proc.stdout and "validation fit" in proc.stdout and proc.stderr == ""


def test_register_adds_the_commands_to_a_parser(tmp_path, prbs_signal, capsys):
    import argparse

    parser = argparse.ArgumentParser(prog="svsdp")
    cli_ident.register(parser.add_subparsers(dest="command", required=True))
    t, u, _ = prbs_signal
    data = tmp_path / "d.csv"
    _write_csv(data, t, u, loop_response(u))
    args = parser.parse_args(["identify", "drive", "--input", str(data), "--method", "arx", "--orders", "2,3",
                              "--delay", "2", "--json", str(tmp_path / "r.json")])
    assert args.func(args) == 0
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["discrete"]["delay_samples"] == 2 and report["discrete"]["delay_selected"] == "given"
    assert report["discrete"]["c"] == [1.0] and report["discrete"]["orders"]["nb"] == 3
    assert "ARX" in capsys.readouterr().out
    assert cli_ident.METHODS == identify.METHODS and cli_ident.DEFAULT_ORDERS == identify.DEFAULT_ORDERS
    with pytest.raises(SystemExit) as exc:
        parser.parse_args(["identify", "drive", "--input", "x", "--json", "y", "--orders", "2"])
    assert exc.value.code == 2


# ------------------------------------------------------------------ MCAP

def _telemetry_mcap(path, t, u, y, topic="/svsdp/telemetry", fields=("wm_ref_radps", "wm_radps")):
    from mcap.writer import Writer

    with open(path, "wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library="test")
        schema = writer.register_schema(name="svsdp.Telemetry", encoding="jsonschema", data=json.dumps(
            {"type": "object", "properties": {f: {"type": "number"} for f in ("t_s", *fields)}}).encode())
        channel = writer.register_channel(topic=topic, message_encoding="json", schema_id=schema)
        for k in range(len(t)):
            values = {"wm_ref_radps": float(u[k]), "wm_radps": float(y[k])}
            msg = {"cycle": k, "t_s": float(t[k]), **{f: values[f] for f in fields}}
            stamp = int(round(t[k] * 1e9))
            writer.add_message(channel_id=channel, log_time=stamp, publish_time=stamp, data=json.dumps(msg).encode())
        writer.finish()


def test_mcap_telemetry_and_simulator_log_give_the_delay_right(tmp_path, prbs_signal):
    from svsdp.io import mcap_log
    from svsdp.sim.plant import INPUT_DTYPE, OUTPUT_DTYPE

    t, u, _ = prbs_signal
    t, u = t[:4000], u[:4000]
    y = loop_response(u)
    tele = tmp_path / "tele.mcap"
    _telemetry_mcap(tele, t, u, y)
    # the simulator logs row k at t[k+1]: the speed then, and the reference applied during the step before
    log = np.zeros(len(t) - 1, dtype=OUTPUT_DTYPE)
    log["t_s"], log["wm_radps"] = t[1:], y[1:]
    inputs = np.zeros(len(t) - 1, dtype=INPUT_DTYPE)
    inputs["wm_ref_radps"] = u[:-1]
    sim = tmp_path / "sim.mcap"
    mcap_log.write_run(sim, "drive-ident", log, inputs=inputs)
    for path, source in ((tele, "mcap /svsdp/telemetry"), (sim, "mcap /svsdp/inputs + /svsdp/plant")):
        record = identify.load(path)
        assert record.source == source
        report = identify.identify_drive(record, "arx")
        assert report["second_order"]["delay_s"] == pytest.approx(DELAY, abs=1e-9), source
        assert max(map(abs, errors(report))) < 1e-6, source


def test_plant_simulator_end_to_end(tmp_path):
    """excite -> scenario -> `svsdp simulate --mcap` -> identify: the plant's
    own drive model (configs/plant.yaml) comes back."""
    t, u, _ = excite.generate("prbs", 3.0, 5.0, dt_s=DT, seed=4, f_max_hz=250.0, offset=10.0)
    scenario = {
        "scenario": "drive-ident", "description": "PRBS on the speed reference, valves as in fig. 3",
        "duration": {"value": 3.0, "unit": "s"}, "log_period": {"value": DT, "unit": "s"},
        "initial": {"position": {"value": 0.05, "unit": "m"}, "pressure_a": {"value": 20e5, "unit": "Pa"},
                    "pressure_b": {"value": 20e5, "unit": "Pa"}},
        "inputs": {"speed_ref": {"unit": "rad/s", "interpolation": "step",
                                 "points": [[float(a), float(b)] for a, b in zip(t, u)]},
                   "valve_b_cmd": {"unit": "1", "interpolation": "step", "points": [[0.0, 0.35]]}},
    }
    path = tmp_path / "drive-ident.yaml"
    path.write_text(yaml.safe_dump(scenario))
    mcap = tmp_path / "run.mcap"
    proc = subprocess.run([sys.executable, "-m", "svsdp.cli", "simulate", str(path), "--mcap", str(mcap)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    report = identify.identify_drive(identify.load(mcap), "arx")
    assert max(map(abs, errors(report))) < 1e-3
    assert abs(report["second_order"]["delay_s"]) < 1e-5 and report["fit"]["validation_nrmse_percent"] > 99.9


# ------------------------------------------------------------ bad input

def _csv(tmp_path, text, name="bad.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _good_rows(n=60, start=0):
    return "".join(f"{k * DT:.6f},{math.sin(k):.6f},{math.cos(k):.6f}\n" for k in range(start, start + n))


def test_csv_missing_columns_are_named(tmp_path):
    path = _csv(tmp_path, "# comment\n\nt_s,u,speed\n" + _good_rows())
    with pytest.raises(identify.DataError) as exc:
        identify.load(path)
    assert isinstance(exc.value, ValueError) and exc.value.line == 3
    assert "missing column(s) y" in str(exc.value) and "line 3" in str(exc.value)
    path = _csv(tmp_path, "time\n1\n")
    with pytest.raises(identify.DataError, match="missing column\\(s\\) t_s, u, y"):
        identify.load(path)


def test_csv_non_monotonic_time_names_the_line(tmp_path):
    rows = _good_rows(60).splitlines()
    rows[40] = rows[38]                                       # data row 41 -> file line 42 (header on line 1)
    path = _csv(tmp_path, "t_s,u,y\n" + "\n".join(rows) + "\n")
    with pytest.raises(identify.DataError) as exc:
        identify.load(path)
    assert exc.value.line == 42 and "line 42" in str(exc.value) and "line 41" in str(exc.value)
    assert "time must increase" in str(exc.value)


def test_csv_nan_and_garbage_name_the_line_and_column(tmp_path):
    rows = _good_rows(60).splitlines()
    rows[10] = f"{10 * DT:.6f},0.5,nan"
    path = _csv(tmp_path, "# header comment\nt_s,u,y\n" + "\n".join(rows) + "\n")
    with pytest.raises(identify.DataError, match=r"line 13: column y is NaN"):
        identify.load(path)
    rows[10] = f"{10 * DT:.6f},abc,0.5"
    path = _csv(tmp_path, "t_s,u,y\n" + "\n".join(rows) + "\n")
    with pytest.raises(identify.DataError, match=r"line 12: column u: 'abc' is not a number"):
        identify.load(path)
    rows[10] = f"{10 * DT:.6f},0.5"
    path = _csv(tmp_path, "t_s,u,y\n" + "\n".join(rows) + "\n")
    with pytest.raises(identify.DataError, match=r"line 12: 2 fields, the header has 3"):
        identify.load(path)


def test_csv_gap_in_time_names_the_line(tmp_path):
    path = _csv(tmp_path, "t_s,u,y\n" + _good_rows(30) + _good_rows(40, start=31))
    with pytest.raises(identify.DataError, match=r"line 32: time step .* median step"):
        identify.load(path)


def test_mcap_without_the_channels_names_the_missing_ones(tmp_path, prbs_signal):
    t, u, _ = prbs_signal
    path = tmp_path / "inputs-only.mcap"
    _telemetry_mcap(path, t[:100], u[:100], u[:100], topic="/svsdp/inputs", fields=("wm_ref_radps",))
    with pytest.raises(identify.DataError) as exc:
        identify.load(path)
    text = str(exc.value)
    assert "missing channel(s) /svsdp/telemetry, /svsdp/plant" in text and "/svsdp/inputs" not in text.split(":")[1]
    assert "channels in the file: /svsdp/inputs" in text
    path = tmp_path / "no-field.mcap"
    _telemetry_mcap(path, t[:100], u[:100], u[:100], fields=("wm_ref_radps",))
    with pytest.raises(identify.DataError, match=r"channel /svsdp/telemetry: message 0 .* no field 'wm_radps'"):
        identify.load(path)
    path = tmp_path / "gap.mcap"
    keep = np.r_[0:60, 61:100]                                # message 60 lost (best-effort DDS)
    _telemetry_mcap(path, t[keep], u[keep], u[keep])
    with pytest.raises(identify.DataError, match=r"/svsdp/telemetry message 60: time step 0.001 s .* gap"):
        identify.load(path)
    path = tmp_path / "not.mcap"
    path.write_bytes(b"not an mcap file at all")
    with pytest.raises(identify.DataError, match="not a readable MCAP file"):
        identify.load(path)


def test_cli_exits_2_with_the_message(tmp_path):
    path = _csv(tmp_path, "t_s,u\n" + "0,1\n" * 3)
    proc = subprocess.run([sys.executable, "-m", "svsdp.cli", "identify", "drive", "--input", str(path),
                           "--json", str(tmp_path / "r.json")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "line 1" in proc.stderr and "missing column(s) y" in proc.stderr
    assert not (tmp_path / "r.json").exists()


def test_progress_bar_only_after_a_second_and_not_quiet():
    import io

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    out = Terminal()
    bar = identify.Progress("ARMAX", 10, quiet=False, stream=out)
    bar.update(1)
    assert out.getvalue() == ""                               # not within the first second
    bar.start -= 2.0
    bar.update(5, "iterations")
    bar.close()
    assert "ARMAX" in out.getvalue() and "5/10" in out.getvalue() and out.getvalue().endswith("\r")
    counter = Terminal()
    bar = identify.Progress("ARMAX", None, stream=counter)
    bar.start -= 2.0
    bar.update(7, "iterations")
    assert "ARMAX: 7 iterations" in counter.getvalue()
    quiet = Terminal()
    bar = identify.Progress("ARMAX", 10, quiet=True, stream=quiet)
    bar.start -= 2.0
    bar.update(5)
    bar.close()
    assert quiet.getvalue() == ""


def test_a_single_sweep_is_flagged():
    """A chirp puts the top of its band in the held-out part only; the report says so."""
    t, u, _ = excite.generate("chirp", 6.0, 5.0, dt_s=DT, f_max_hz=250.0)
    record, _ = noisy_record(u, t)
    report = identify.identify_drive(record, "arx")
    assert any("never saw the top of the band" in w for w in report["warnings"])
