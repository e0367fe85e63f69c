"""Excitation signals for identifying the drive's speed loop.

Three kinds, each a sequence `u[k]` held for one sample time `dt` (zero-order
hold, the way the runtime plays a speed reference):

prbs       maximum-length binary sequence (Fibonacci LFSR, n bits, period
           N = 2^n - 1 clocks), values offset +- amplitude, each bit held
           for a clock of m samples (Tc = m dt). Over whole periods the
           spectrum of the sequence consists of lines at multiples of
           1 / (N Tc) (DC excepted, of equal power) under the envelope of
           an m-sample hold, (sin(pi f m dt) / (m sin(pi f dt)))^2: flat
           for m = 1, about sinc^2(f Tc) (-3 dB near 0.443 / Tc) for large
           m. m is the largest whose -3 dB point is still >= f_max; n the
           smallest with a line spacing 1 / (N Tc) <= f_min. The seed picks
           the LFSR's (non-zero) start state, i.e. a circular shift.
multisine  sum of cosines at every harmonic k f0 of f0 = 1 / (P dt) inside
           [f_min, f_max] (P = round(1 / (f_min dt)) samples per period),
           equal amplitudes, random phases drawn from the seed, scaled so
           that the peak of one period is `amplitude`. Over whole periods its
           spectrum is exactly those lines and nothing else.
chirp      logarithmic sine sweep from f_min to f_max over the duration,
           amplitude `amplitude`, starting at zero phase (deterministic: the
           seed is not used).

The CSV has the columns `t_s,u`; its `#` header lines state the frequency
content as `# key: value` with JSON values (`read_header` parses them back).
"""
from __future__ import annotations

import json
import math
import pathlib

import numpy as np

KINDS = ("prbs", "multisine", "chirp")
# Maximum-length LFSR taps (bit positions, 1-based, of x^n + ... + 1), Xilinx XAPP052.
LFSR_TAPS = {
    2: (2, 1), 3: (3, 2), 4: (4, 3), 5: (5, 3), 6: (6, 5), 7: (7, 6), 8: (8, 6, 5, 4), 9: (9, 5),
    10: (10, 7), 11: (11, 9), 12: (12, 6, 4, 1), 13: (13, 4, 3, 1), 14: (14, 5, 3, 1), 15: (15, 14),
    16: (16, 15, 13, 4), 17: (17, 14), 18: (18, 11), 19: (19, 6, 2, 1), 20: (20, 17), 21: (21, 19),
    22: (22, 21), 23: (23, 18), 24: (24, 23, 22, 17), 25: (25, 22), 26: (26, 6, 2, 1), 27: (27, 5, 2, 1),
    28: (28, 25), 29: (29, 27), 30: (30, 6, 4, 1), 31: (31, 28),
}


class ExcitationError(ValueError):
    """A parameter of an excitation signal that cannot be met."""


def lfsr_bits(n_bits: int, count: int, state: int) -> np.ndarray:
    """`count` output bits (0/1) of the n-bit Fibonacci LFSR from a non-zero state."""
    if n_bits not in LFSR_TAPS:
        raise ExcitationError(f"PRBS: {n_bits} bits not supported ({min(LFSR_TAPS)}..{max(LFSR_TAPS)})")
    mask = (1 << n_bits) - 1
    state &= mask
    if state == 0:
        raise ExcitationError("PRBS: the LFSR state must not be zero")
    shifts = [n_bits - t for t in LFSR_TAPS[n_bits]]
    out = np.empty(count, dtype=np.int8)
    for k in range(count):
        out[k] = state & 1
        feedback = 0
        for s in shifts:
            feedback ^= state >> s
        state = (state >> 1) | ((feedback & 1) << (n_bits - 1))
    return out


def prbs_hold_envelope(f_hz, clock: int, dt_s: float):
    """Power envelope of a PRBS line spectrum whose bits are held `clock` samples, 1 at f -> 0."""
    x = np.pi * np.asarray(f_hz, dtype=float) * dt_s
    with np.errstate(invalid="ignore", divide="ignore"):
        e = (np.sin(clock * x) / (clock * np.sin(x))) ** 2
    return np.where(np.abs(x) < 1e-12, 1.0, e)


def prbs_band_edge(clock: int, dt_s: float) -> float:
    """-3 dB frequency of `prbs_hold_envelope` (the Nyquist frequency for clock = 1)."""
    if clock == 1:
        return 0.5 / dt_s
    from scipy.optimize import brentq

    return float(brentq(lambda f: prbs_hold_envelope(f, clock, dt_s) - 0.5, 1e-9 / dt_s, 1.0 / (clock * dt_s),
                        xtol=1e-12 / dt_s))


def _samples(duration_s: float, dt_s: float) -> int:
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise ExcitationError(f"dt {dt_s} s must be positive")
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ExcitationError(f"duration {duration_s} s must be positive")
    n = int(round(duration_s / dt_s))
    if n < 2:
        raise ExcitationError(f"duration {duration_s} s is less than two samples of {dt_s} s")
    return n


def _band(f_min_hz, f_max_hz, dt_s: float) -> tuple[float, float]:
    nyquist = 0.5 / dt_s
    f_min = 1.0 if f_min_hz is None else float(f_min_hz)
    f_max = 0.4 / dt_s if f_max_hz is None else float(f_max_hz)
    if not (math.isfinite(f_min) and f_min > 0):
        raise ExcitationError(f"f_min {f_min} Hz must be positive")
    if not (math.isfinite(f_max) and f_min < f_max < nyquist):
        raise ExcitationError(f"f_max {f_max} Hz must lie between f_min {f_min} Hz and the Nyquist "
                              f"frequency {nyquist:g} Hz of dt {dt_s} s")
    return f_min, f_max


def prbs(duration_s: float, amplitude: float, dt_s: float = 1e-3, seed: int = 1, f_min_hz: float | None = None,
         f_max_hz: float | None = None, offset: float = 0.0) -> tuple[np.ndarray, dict]:
    n = _samples(duration_s, dt_s)
    f_min, f_max = _band(f_min_hz, f_max_hz, dt_s)
    clock = 1
    while prbs_band_edge(clock + 1, dt_s) >= f_max:
        clock += 1
    tc = clock * dt_s
    bits = next((b for b in sorted(LFSR_TAPS) if 1.0 / ((2 ** b - 1) * tc) <= f_min * (1 + 1e-9)), None)
    if bits is None:
        raise ExcitationError(f"PRBS: f_min {f_min} Hz needs more than {max(LFSR_TAPS)} bits")
    period = 2 ** bits - 1
    rng = np.random.default_rng(seed)
    state = int(rng.integers(1, 2 ** bits))
    chips = lfsr_bits(bits, -(-n // clock), state)
    u = offset + amplitude * (2.0 * np.repeat(chips, clock)[:n] - 1.0)
    spacing = 1.0 / (period * tc)
    top = prbs_band_edge(clock, dt_s)
    header = {
        "kind": "prbs", "dt_s": dt_s, "samples": n, "duration_s": n * dt_s, "amplitude": amplitude,
        "offset": offset, "seed": seed, "band_Hz": [spacing, top],
        "lines": int(math.floor(top / spacing + 1e-9)), "line_spacing_Hz": spacing,
        "bits": bits, "lfsr_taps": list(LFSR_TAPS[bits]), "lfsr_start_state": state,
        "clock_samples": clock, "period_samples": period * clock, "periods": n / (period * clock),
        "note": (f"maximum-length sequence, values offset +- amplitude, clock {clock} samples = {tc:g} s; lines "
                 f"every {spacing:.6g} Hz of equal power under the {clock}-sample hold envelope "
                 + ("(flat: the band ends at Nyquist)" if clock == 1 else f"(-3 dB at {top:.6g} Hz)")
                 + "; the reference played with a zero-order hold adds sinc^2(f dt)"
                 + ("" if n >= period * clock else "; shorter than one period: no line spectrum")),
    }
    return u, header


def multisine(duration_s: float, amplitude: float, dt_s: float = 1e-3, seed: int = 1,
              f_min_hz: float | None = None, f_max_hz: float | None = None,
              offset: float = 0.0) -> tuple[np.ndarray, dict]:
    n = _samples(duration_s, dt_s)
    f_min, f_max = _band(f_min_hz, f_max_hz, dt_s)
    period = int(round(1.0 / (f_min * dt_s)))
    f0 = 1.0 / (period * dt_s)
    k_lo = max(1, int(math.ceil(f_min / f0 - 1e-9)))
    k_hi = min(int(math.floor(f_max / f0 + 1e-9)), (period - 1) // 2)
    if k_hi < k_lo:
        raise ExcitationError(f"multisine: no harmonic of {f0:g} Hz inside {f_min:g} .. {f_max:g} Hz")
    harmonics = np.arange(k_lo, k_hi + 1)
    phases = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, len(harmonics))
    k = np.arange(period)
    one = np.zeros(period)
    for h, phi in zip(harmonics, phases):
        one += np.cos(2.0 * np.pi * h * k / period + phi)
    peak = np.max(np.abs(one))
    one *= amplitude / peak
    u = offset + np.resize(one, n)
    rms = float(np.sqrt(np.mean(one ** 2)))
    header = {
        "kind": "multisine", "dt_s": dt_s, "samples": n, "duration_s": n * dt_s, "amplitude": amplitude,
        "offset": offset, "seed": seed, "band_Hz": [float(harmonics[0] * f0), float(harmonics[-1] * f0)],
        "lines": len(harmonics), "line_spacing_Hz": f0, "harmonics": [int(harmonics[0]), int(harmonics[-1])],
        "line_amplitude": float(amplitude / peak), "period_samples": period, "periods": n / period,
        "rms": rms, "crest_factor": float(amplitude / rms) if rms > 0 else None,
        "note": (f"every harmonic {harmonics[0]}..{harmonics[-1]} of {f0:.6g} Hz, equal amplitudes, random phases "
                 f"(seed), peak = amplitude" + ("" if n % period == 0 else
                                                 "; the duration is not a whole number of periods")),
    }
    return u, header


def chirp(duration_s: float, amplitude: float, dt_s: float = 1e-3, seed: int = 1, f_min_hz: float | None = None,
          f_max_hz: float | None = None, offset: float = 0.0) -> tuple[np.ndarray, dict]:
    n = _samples(duration_s, dt_s)
    f_min, f_max = _band(f_min_hz, f_max_hz, dt_s)
    t = np.arange(n) * dt_s
    span = n * dt_s
    rate = math.log(f_max / f_min) / span
    # instantaneous frequency f_min exp(rate t): phase 2 pi f_min (exp(rate t) - 1) / rate
    u = offset + amplitude * np.sin(2.0 * np.pi * f_min * np.expm1(rate * t) / rate)
    header = {
        "kind": "chirp", "dt_s": dt_s, "samples": n, "duration_s": span, "amplitude": amplitude,
        "offset": offset, "seed": seed, "band_Hz": [f_min, f_max], "lines": None, "sweep": "logarithmic",
        "decades_per_s": math.log10(f_max / f_min) / span,
        "note": "continuous spectrum over the band (no lines); the seed is not used",
    }
    return u, header


GENERATORS = {"prbs": prbs, "multisine": multisine, "chirp": chirp}


def generate(kind: str, duration_s: float, amplitude: float, dt_s: float = 1e-3, seed: int = 1,
             f_min_hz: float | None = None, f_max_hz: float | None = None,
             offset: float = 0.0) -> tuple[np.ndarray, np.ndarray, dict]:
    """(t_s, u, header) of an excitation; header describes the frequency content."""
    if kind not in GENERATORS:
        raise ExcitationError(f"kind {kind!r}; expected one of {list(KINDS)}")
    if not (math.isfinite(amplitude) and amplitude > 0):
        raise ExcitationError(f"amplitude {amplitude} must be positive")
    if not math.isfinite(offset):
        raise ExcitationError(f"offset {offset} must be finite")
    u, header = GENERATORS[kind](duration_s, amplitude, dt_s, seed, f_min_hz, f_max_hz, offset)
    return np.arange(len(u)) * dt_s, u, header


def write_csv(path: str | pathlib.Path, t_s: np.ndarray, u: np.ndarray, header: dict) -> None:
    lines = [f"# svsdp excite: {header['kind']}"]
    lines += [f"# {key}: {json.dumps(value)}" for key, value in header.items()]
    lines.append("t_s,u")
    lines += [f"{t:.12g},{v:.12g}" for t, v in zip(t_s, u)]
    pathlib.Path(path).write_text("\n".join(lines) + "\n")


def read_header(path: str | pathlib.Path) -> dict:
    """The `# key: value` lines at the top of an excitation CSV."""
    out = {}
    with open(path) as stream:
        for line in stream:
            if not line.startswith("#"):
                break
            key, sep, value = line[1:].strip().partition(": ")
            if sep and key != "svsdp excite":
                out[key] = json.loads(value)
    return out
