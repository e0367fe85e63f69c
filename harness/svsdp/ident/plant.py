"""Plant identification from a recorded open-loop run.

`svsdp identify plant` fits the pump leakage coefficients, the air fraction
of the bulk-modulus model and the viscous and Coulomb friction of the plant
simulator to an MCAP record (as `svsdp simulate SCENARIO --mcap F` writes
it) by non-linear least squares (scipy.optimize.least_squares, trust-region
reflective, finite-difference Jacobian) on the chamber pressures and the
position. Stribeck friction follows Coulomb with the base's offset.

The record:
  /svsdp/inputs  wm_ref_radps, valve_a_cmd, valve_b_cmd, load_force_N: the
                 input applied over the log period that ENDS at the message
                 stamp (mcap_log.write_run writes the input of the last plant
                 step of each period); held (zero-order hold) over the plant
                 steps of that period. Exact for a sampled controller and for
                 scenarios of `step` tables; a `linear` table is replayed up
                 to one plant step early (a small model error: fig. 3);
  /svsdp/plant   x_m, pA_Pa, pB_Pa (and xdot_mps when it is fitted) at the
                 same stamps, uniformly spaced by a multiple of the plant step.
The run is replayed from rest at one log period before the first sample. The
initial x, pA, pB start at the mean of the leading samples that have the
first sample's inputs (at most REST_SAMPLES) and are fitted along as nuisance
parameters: a few noisy samples would otherwise bias the fit by several
standard errors.

The fit works on theta = log(value / initial value), so every parameter
stays positive and starts at 0 with unit scale (the initial state: offsets
in 0.1 mm and 0.1 bar). Residuals are per signal, scaled by the signal's
range in a first, coarse pass and by that pass's residual RMS of the signal
in the second (the maximum-likelihood weighting for independent Gaussian
errors of one variance per signal), so that s^2 (J^T J)^-1 of the second pass
is the covariance of theta; the 95 % intervals use Student's t with N - p
degrees of freedom and are mapped through exp, so they are asymmetric in the
value. They are only as good as the assumption of white errors: a strongly
autocorrelated residual (reported per signal, warned about above LAG1_LIMIT)
means a model error, e.g. a displacement or valve coefficient that is off,
and intervals that are too narrow; `extra` (--free KEY) fits such a
parameter too. `analyse` gives the identifiability of a record's excitation
before any fit.
"""
from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import time

import numpy as np

from ..sim.plant import INPUT_DTYPE, Plant, PlantError, param_table

PLANT_TOPIC = "/svsdp/plant"
INPUT_TOPIC = "/svsdp/inputs"
INPUT_FIELDS = ("wm_ref_radps", "valve_a_cmd", "valve_b_cmd", "load_force_N")
SIGNALS = ("pA_Pa", "pB_Pa", "x_m", "xdot_mps")
DEFAULT_SIGNALS = ("pA_Pa", "pB_Pa", "x_m")
INITIAL_FIELDS = ("x_m", "pA_Pa", "pB_Pa")
REST_SAMPLES = 50
# lag-1 autocorrelation of a residual above which the intervals are flagged
# (white noise: about 0 +- 1/sqrt(N), 0.01 for 10^4 samples)
LAG1_LIMIT = 0.2
PASS1_XTOL = 1e-3

LEAKAGE_KEYS = ("pumps.p1_leakage", "pumps.p2_leakage", "pumps.p3_leakage")
AIR_KEY = "fluid.air_fraction"
VISCOUS_KEY = "mechanics.viscous_friction"
COULOMB_KEY = "mechanics.coulomb_friction"
STRIBECK_KEY = "mechanics.stribeck_friction"
# the parameters of the separate fit, in order
FIT_KEYS = LEAKAGE_KEYS + (AIR_KEY, VISCOUS_KEY, COULOMB_KEY)
LEAKAGE_SCALE = "pumps.leakage_scale"   # the one free leakage parameter of the common fit


class IdentificationError(ValueError):
    """A record that cannot be identified from (missing channels or fields,
    bad sample times); the message names the file and what is missing."""


@dataclasses.dataclass
class Record:
    path: str
    scenario: str
    t_s: np.ndarray                 # sample stamps
    period_s: float                 # log period
    measured: dict                  # signal -> samples (N,)
    inputs: np.ndarray              # INPUT_DTYPE (N,): held over the period ending at t_s[k]
    initial: dict                   # x_m, pA_Pa, pB_Pa at t_s[0] - period_s
    rest_samples: int               # leading samples averaged for the initial state
    warnings: list


# ---------------------------------------------------------------- reading

def read_record(path: str | pathlib.Path, signals=DEFAULT_SIGNALS) -> Record:
    """Read the plant outputs and inputs of an MCAP record; raise
    IdentificationError naming the missing channels or fields."""
    from mcap.reader import make_reader

    path = pathlib.Path(path)
    signals = tuple(signals)
    unknown = [s for s in signals if s not in SIGNALS]
    if unknown:
        raise IdentificationError(f"unknown signal(s) {', '.join(unknown)}; known: {', '.join(SIGNALS)}")
    needed = {PLANT_TOPIC: tuple(dict.fromkeys(INITIAL_FIELDS + signals)), INPUT_TOPIC: INPUT_FIELDS}
    try:
        stream = open(path, "rb")
    except OSError as exc:
        raise IdentificationError(f"{path}: cannot open: {exc.strerror}") from None
    rows: dict[str, list] = {topic: [] for topic in needed}
    topics_seen: dict[str, str] = {}
    scenario = ""
    with stream:
        try:
            reader = make_reader(stream)
            for _schema, channel, message in reader.iter_messages():
                topics_seen.setdefault(channel.topic, channel.message_encoding)
                if channel.topic not in needed:
                    continue
                scenario = scenario or channel.metadata.get("scenario", "")
                if channel.message_encoding != "json":
                    raise IdentificationError(f"{path}: channel {channel.topic} has message encoding "
                                              f"{channel.message_encoding!r}; expected 'json'")
                rows[channel.topic].append((message.log_time, json.loads(message.data)))
        except IdentificationError:
            raise
        except Exception as exc:  # the mcap reader raises its own types for a bad file
            raise IdentificationError(f"{path}: not a readable MCAP file: {exc}") from None
    missing = [topic for topic in needed if not rows[topic]]
    if missing:
        lines = [f"{topic} (fields {', '.join(needed[topic])})" for topic in missing]
        hint = ""
        if INPUT_TOPIC in missing and "/svsdp/controller" in topics_seen:
            hint = ("; a closed-loop record has /svsdp/controller but not the load force: "
                    "identify from an open-loop run (svsdp simulate SCENARIO --mcap FILE)")
        raise IdentificationError(f"{path}: missing channel(s) {'; '.join(lines)}; present: "
                                  f"{', '.join(sorted(topics_seen)) or 'none'}{hint}")
    absent = {topic: [f for f in fields if any(f not in msg for _t, msg in rows[topic])]
              for topic, fields in needed.items()}
    if any(absent.values()):
        raise IdentificationError(f"{path}: missing field(s) " + "; ".join(
            f"{topic}: {', '.join(fields)} (needed: {', '.join(needed[topic])})"
            for topic, fields in absent.items() if fields))
    columns = {}
    stamps = {}
    for topic, fields in needed.items():
        rows[topic].sort(key=lambda row: row[0])
        stamps[topic] = np.array([t for t, _msg in rows[topic]], dtype=np.int64)
        try:
            columns[topic] = {f: np.array([float(msg[f]) for _t, msg in rows[topic]]) for f in fields}
        except (TypeError, ValueError) as exc:
            raise IdentificationError(f"{path}: channel {topic}: a field is not a number ({exc})") from None
        for f, values in columns[topic].items():
            if not np.all(np.isfinite(values)):
                raise IdentificationError(f"{path}: channel {topic}: field {f} has NaN or inf samples")
    t_plant = stamps[PLANT_TOPIC]
    if len(t_plant) < 10:
        raise IdentificationError(f"{path}: {PLANT_TOPIC} has {len(t_plant)} samples; at least 10 needed")
    steps = np.diff(t_plant)
    period_ns = int(np.median(steps))
    if period_ns <= 0 or np.any(np.abs(steps - period_ns) > max(1, period_ns // 1000)):
        bad = int(np.argmax(np.abs(steps - period_ns)))
        raise IdentificationError(f"{path}: {PLANT_TOPIC} samples are not uniformly spaced "
                                  f"(step {steps[bad] * 1e-9:.6g} s at t = {t_plant[bad] * 1e-9:.6g} s, "
                                  f"median {period_ns * 1e-9:.6g} s)")
    # the input held over the period ending at each plant stamp: the first
    # inputs message at or after it
    t_in = stamps[INPUT_TOPIC]
    index = np.searchsorted(t_in, t_plant, side="left")
    if index[-1] >= len(t_in):
        late = t_plant[index >= len(t_in)][0]
        raise IdentificationError(f"{path}: {INPUT_TOPIC} ends at t = {t_in[-1] * 1e-9:.6g} s, before the "
                                  f"plant sample at {late * 1e-9:.6g} s")
    if np.any(t_in[index] - t_plant >= period_ns):
        raise IdentificationError(f"{path}: {INPUT_TOPIC} has gaps longer than the log period "
                                  f"{period_ns * 1e-9:.6g} s")
    inputs = np.zeros(len(t_plant), dtype=INPUT_DTYPE)
    inputs["hold_valve_a_cmd"] = inputs["hold_valve_b_cmd"] = 1.0   # the bench as built: no hold valves
    for f in INPUT_FIELDS:
        inputs[f] = columns[INPUT_TOPIC][f][index]
    measured = {f: columns[PLANT_TOPIC][f] for f in needed[PLANT_TOPIC]}
    # initial state: the leading samples at the first sample's inputs
    same = np.ones(len(inputs), dtype=bool)
    for f in INPUT_FIELDS:
        same &= inputs[f] == inputs[f][0]
    rest = int(np.argmin(same)) if not same.all() else len(same)
    rest = max(1, min(rest, REST_SAMPLES))
    initial = {f: float(np.mean(measured[f][:rest])) for f in INITIAL_FIELDS}
    warnings = []
    first = rows[PLANT_TOPIC][0][1]
    moving = [f"{f} = {first[f]:.4g}" for f, limit in (("xdot_mps", 1e-3), ("wm_radps", 1.0))
              if f in first and abs(float(first[f])) > limit]
    if moving:
        warnings.append("the record does not start at rest (" + ", ".join(moving) + "); the replay starts "
                        "with v = w = 0 and closed spools")
    if rest < 5:
        warnings.append(f"only {rest} leading sample(s) at constant inputs: the initial state is one noisy sample")
    return Record(path=str(path), scenario=scenario, t_s=t_plant * 1e-9, period_s=period_ns * 1e-9,
                  measured=measured, inputs=inputs, initial=initial, rest_samples=rest, warnings=warnings)


# ---------------------------------------------------------------- simulation

@dataclasses.dataclass
class FreeParameter:
    name: str            # the dotted plant key, LEAKAGE_SCALE or initial.SIGNAL
    unit: str
    initial: float       # value at theta = 0
    lower: float         # bounds of theta
    upper: float
    kind: str = "log"    # log: value = initial exp(theta); offset: value = initial + scale theta
    scale: float = 1.0

    def value(self, theta: float) -> float:
        return self.initial * math.exp(theta) if self.kind == "log" else self.initial + self.scale * theta


# the initial state as nuisance parameters: its record estimate (the mean of
# a few noisy samples) would otherwise bias the fit by several standard errors
INITIAL_SCALES = {"x_m": ("m", 1e-4), "pA_Pa": ("Pa", 1e4), "pB_Pa": ("Pa", 1e4)}


class Replay:
    """The recorded inputs replayed on the plant with candidate parameters."""

    def __init__(self, record: Record, base_params: dict):
        self.record = record
        self.base = dict(base_params)
        dt = float(self.base["integration.step"])
        n_sub = int(round(record.period_s / dt))
        if n_sub < 1 or abs(n_sub * dt - record.period_s) > 1e-9 * max(1.0, record.period_s) + 1e-12:
            raise IdentificationError(f"{record.path}: log period {record.period_s:.6g} s is not a multiple of "
                                      f"the plant step integration.step = {dt:.6g} s")
        self.n_sub = n_sub
        self.step_inputs = np.repeat(record.inputs, n_sub)
        self.evaluations = 0
        self.sim_time_s = 0.0

    def params_with(self, values: dict) -> dict:
        """The base parameters with `values` substituted; stribeck follows
        coulomb with the base's offset."""
        params = dict(self.base)
        params.update(values)
        if COULOMB_KEY in values and STRIBECK_KEY not in values:
            params[STRIBECK_KEY] = values[COULOMB_KEY] + (self.base[STRIBECK_KEY] - self.base[COULOMB_KEY])
        return params

    def simulate(self, values: dict, initial: dict | None = None) -> np.ndarray:
        """The plant outputs at the recorded sample times, from the record's
        initial state with `initial` {x_m, pA_Pa, pB_Pa} substituted."""
        start = time.perf_counter()
        plant = Plant(self.params_with(values), source="candidate parameters")
        init = {**self.record.initial, **(initial or {})}
        stroke = float(self.base["cylinder.stroke"])
        floor = float(self.base["fluid.min_absolute_pressure"]) - float(self.base["fluid.atmospheric_pressure"])
        plant.reset(min(max(init["x_m"], 0.0), stroke), max(init["pA_Pa"], floor + 1.0),
                    max(init["pB_Pa"], floor + 1.0))
        log = plant.rollout(self.step_inputs, log_every=self.n_sub)
        self.evaluations += 1
        self.sim_time_s += time.perf_counter() - start
        return log


def _free_parameters(base: dict, leakage: str, extra=(), initial: dict | None = None) -> list[FreeParameter]:
    table = {row["name"]: row for row in param_table()}
    limit = math.log(1e3)

    def free(key, initial, unit, lo, hi):
        if not initial > 0:
            raise IdentificationError(f"initial {key} = {initial!r} must be positive (the fit is in log(value))")
        lower = math.log(lo / initial) if lo > 0 else -limit
        upper = math.log(hi / initial) if math.isfinite(hi) and hi > 0 else limit
        return FreeParameter(key, unit, float(initial), max(lower, -limit), min(upper, limit))

    out = []
    if leakage == "separate":
        for key in LEAKAGE_KEYS:
            row = table[key]
            out.append(free(key, base[key], row["unit"], row["min"], row["max"]))
    elif leakage == "common":
        lo = max(table[k]["min"] / base[k] if base[k] > 0 else 0.0 for k in LEAKAGE_KEYS)
        hi = min(table[k]["max"] / base[k] if base[k] > 0 else math.inf for k in LEAKAGE_KEYS)
        out.append(free(LEAKAGE_SCALE, 1.0, "1", lo, hi))
    else:
        raise IdentificationError(f"leakage model {leakage!r}; expected 'separate' or 'common'")
    for key in (AIR_KEY, VISCOUS_KEY, COULOMB_KEY):
        row = table[key]
        hi = row["max"]
        if key == COULOMB_KEY:   # stribeck = coulomb + offset must stay within its own range
            hi = min(hi, table[STRIBECK_KEY]["max"] - (base[STRIBECK_KEY] - base[COULOMB_KEY]))
        out.append(free(key, base[key], row["unit"], row["min"], hi))
    for key in extra:
        row = table.get(key)
        if row is None or row["count"] != 1:
            raise IdentificationError(f"--free {key}: not a scalar plant parameter")
        if key in FIT_KEYS or key == STRIBECK_KEY:
            raise IdentificationError(f"--free {key}: identified anyway (stribeck follows coulomb)")
        if any(p.name == key for p in out):
            raise IdentificationError(f"--free {key}: given twice")
        out.append(free(key, base[key], row["unit"], row["min"], row["max"]))
    if initial is not None:
        floor = float(base["fluid.min_absolute_pressure"]) - float(base["fluid.atmospheric_pressure"])
        limits = {"x_m": (0.0, float(base["cylinder.stroke"])), "pA_Pa": (floor, float(base["relief_valves.setting"])),
                  "pB_Pa": (floor, float(base["relief_valves.setting"]))}
        for name, (unit, scale) in INITIAL_SCALES.items():
            v0 = float(initial[name])
            lo, hi = limits[name]
            out.append(FreeParameter(f"initial.{name}", unit, v0, min(0.0, (lo - v0) / scale),
                                     max(0.0, (hi - v0) / scale), kind="offset", scale=scale))
    return out


def _values(free: list[FreeParameter], theta: np.ndarray, base: dict) -> tuple[dict, dict]:
    """(plant parameter values, initial state) of theta."""
    values, initial = {}, {}
    for p, th in zip(free, theta):
        v = p.value(th)
        if p.name == LEAKAGE_SCALE:
            for key in LEAKAGE_KEYS:
                values[key] = base[key] * v
        elif p.name.startswith("initial."):
            initial[p.name.split(".", 1)[1]] = v
        else:
            values[p.name] = v
    return values, initial


# ---------------------------------------------------------------- the fit

def identify(record: Record, base_params: dict, *, leakage: str = "separate", signals=DEFAULT_SIGNALS,
             extra=(), fit_initial: bool = True, max_nfev: int = 200, xtol: float = 1e-6,
             reweight: bool = True) -> dict:
    """Fit the free parameters to the record; returns the report (JSON-ready).
    `extra`: further scalar plant keys to fit alongside (e.g. the pump
    displacements, whose errors a leakage fit otherwise absorbs);
    `fit_initial`: fit the initial x, pA, pB as well (nuisance parameters,
    started at the record's estimate)."""
    from scipy import optimize

    signals = tuple(signals)
    for s in signals:
        if s not in record.measured:
            raise IdentificationError(f"{record.path}: signal {s} was not read from the record")
    start = time.perf_counter()
    replay = Replay(record, base_params)
    free = _free_parameters(replay.base, leakage, extra, record.initial if fit_initial else None)
    theta0 = np.zeros(len(free))
    meas = {s: record.measured[s] for s in signals}
    ranges = {s: float(np.ptp(meas[s])) or 1.0 for s in signals}
    n = len(record.t_s)
    penalty = {"value": None}

    def residuals(theta, scale):
        try:
            log = replay.simulate(*_values(free, theta, replay.base))
        except (PlantError, ValueError):
            # a candidate the plant refuses or that diverges: a large, flat residual
            return np.full(n * len(signals), penalty["value"] or 1e3)
        return np.concatenate([(log[s] - meas[s]) / scale[s] for s in signals])

    bounds = (np.array([p.lower for p in free]), np.array([p.upper for p in free]))
    try:
        replay.simulate(*_values(free, theta0, replay.base))
    except PlantError as exc:
        raise IdentificationError(f"{record.path}: the base parameters do not replay the record: {exc}") from None
    initial_res = residuals(theta0, ranges)
    penalty["value"] = 10.0 * float(np.max(np.abs(initial_res))) + 1.0
    passes = []
    # the first pass only has to come near and measure the residual RMS per
    # signal; the second pass converges tightly under those weights
    fit = optimize.least_squares(residuals, theta0, args=(ranges,), bounds=bounds, x_scale=1.0,
                                 diff_step=1e-4, xtol=xtol if not reweight else max(xtol, PASS1_XTOL),
                                 ftol=1e-10, gtol=1e-10, max_nfev=max_nfev)
    passes.append(_pass_info("range", fit, ranges))
    weights = ranges
    if reweight:
        rms1 = {s: float(np.sqrt(np.mean(fit.fun[i * n:(i + 1) * n] ** 2))) * ranges[s]
                for i, s in enumerate(signals)}
        weights = {s: (rms1[s] if rms1[s] > 0 else ranges[s] * 1e-12) for s in signals}
        fit = optimize.least_squares(residuals, fit.x, args=(weights,), bounds=bounds, x_scale=1.0,
                                     diff_step=1e-4, xtol=xtol, ftol=1e-10, gtol=1e-10, max_nfev=max_nfev)
        passes.append(_pass_info("rms", fit, weights))
    theta = fit.x
    names = [par.name for par in free]
    ana = jacobian_analysis(fit.jac, names, 2.0 * fit.cost)
    dof, s2, tq = ana["degrees_of_freedom"], ana["residual_variance_s2"], ana["t_quantile"]
    sd = np.array([ana["standard_error_theta"][nm] for nm in names])
    at_bound = [p.name for p, th in zip(free, theta)
                if (th <= p.lower + 1e-6 and p.lower < 0) or (th >= p.upper - 1e-6 and p.upper > 0)]
    values, initial_state = _values(free, theta, replay.base)
    final = replay.simulate(values, initial_state)
    final_range = np.concatenate([(final[s] - meas[s]) / ranges[s] for s in signals])
    estimates, intervals, initials, rel_sd, std_err = {}, {}, {}, {}, {}
    for i, par in enumerate(free):
        est = par.value(theta[i])
        estimates[par.name] = est
        initials[par.name] = par.initial
        if par.kind == "log":   # sd of log(value): the relative standard error
            intervals[par.name] = [est * math.exp(-tq * sd[i]), est * math.exp(tq * sd[i])]
            rel_sd[par.name] = float(sd[i])
            std_err[par.name] = float(est * sd[i])
        else:
            intervals[par.name] = [est - tq * par.scale * sd[i], est + tq * par.scale * sd[i]]
            std_err[par.name] = float(par.scale * sd[i])
    resid = {}
    for s in signals:
        e = final[s] - meas[s]
        e0 = e - np.mean(e)
        lag1 = float(np.sum(e0[1:] * e0[:-1]) / np.sum(e0 * e0)) if np.any(e0) else 0.0
        resid[s] = {"rms": float(np.sqrt(np.mean(e ** 2))), "range": ranges[s], "weight_scale": weights[s],
                    "lag1_autocorrelation": lag1}
    warnings = list(record.warnings)
    if at_bound:
        warnings.append(f"at a bound of the search: {', '.join(at_bound)}")
    if not fit.success:
        warnings.append(f"least_squares did not converge: {fit.message}")
    if any(r["lag1_autocorrelation"] > LAG1_LIMIT for r in resid.values()):
        warnings.append(f"residuals are autocorrelated (lag-1 > {LAG1_LIMIT} in "
                        + ", ".join(s for s, r in resid.items() if r["lag1_autocorrelation"] > LAG1_LIMIT)
                        + "): the model does not explain the record to the noise level and the "
                          "intervals are too narrow")
    poorly = [nm for nm in rel_sd if rel_sd[nm] > 0.1]
    if poorly:
        warnings.append(f"poorly identified (relative standard error > 10 %): {', '.join(poorly)}")
    report = {
        "input": record.path,
        "scenario": record.scenario,
        "samples": n,
        "log_period_s": record.period_s,
        "duration_s": float(record.t_s[-1] - record.t_s[0] + record.period_s),
        "initial_state_record": record.initial,
        "initial_state_samples": record.rest_samples,
        "initial_state": {**record.initial, **initial_state},
        "signals": list(signals),
        "leakage_model": leakage,
        "parameters": names,
        "units": {par.name: par.unit for par in free},
        "initial": initials,
        "estimate": estimates,
        "ci95": intervals,
        "standard_error": std_err,
        "relative_standard_error": rel_sd,
        "values": values,
        "stribeck_friction": replay.params_with(values)[STRIBECK_KEY],
        "cost": float(fit.cost),
        "cost_initial_range_scaled": float(0.5 * np.sum(initial_res ** 2)),
        "cost_range_scaled": float(0.5 * np.sum(final_range ** 2)),
        "weighting": "rms" if reweight else "range",
        "residual_variance_s2": s2,
        "degrees_of_freedom": dof,
        "t_quantile": tq,
        "residuals": resid,
        "passes": passes,
        "evaluations": replay.evaluations,
        "simulation_time_s": replay.sim_time_s,
        "wall_time_s": time.perf_counter() - start,
        "success": bool(fit.success),
        "correlation": ana["correlation"],
        "identifiability": ana["identifiability"],
        "warnings": warnings,
    }
    return report


def jacobian_analysis(J: np.ndarray, names: list[str], ssr: float) -> dict:
    """Covariance s^2 (J^T J)^-1 of theta (s^2 = ssr / (N - p)),
    standard errors, correlations, the t quantile of the 95 % interval, and
    the identifiability of J: singular values of J with unit-normalised
    columns (scale-free; 0 = a combination the data do not see), its
    condition number, the weakest direction and the largest correlations."""
    from scipy import stats

    m, p = J.shape
    dof = max(1, m - p)
    s2 = ssr / dof
    jtj = J.T @ J
    try:
        cov = s2 * np.linalg.inv(jtj)
    except np.linalg.LinAlgError:
        cov = s2 * np.linalg.pinv(jtj)
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    norms = np.linalg.norm(J, axis=0)
    _u, singular, vt = np.linalg.svd(J / np.where(norms > 0, norms, 1.0), full_matrices=False)
    weakest = vt[-1] * (1.0 if vt[-1][np.argmax(np.abs(vt[-1]))] > 0 else -1.0)
    pairs = sorted(((abs(corr[i, j]), i, j) for i in range(p) for j in range(i + 1, p)), reverse=True)
    return {
        "degrees_of_freedom": dof,
        "residual_variance_s2": float(s2),
        "t_quantile": float(stats.t.ppf(0.975, dof)),
        "standard_error_theta": {names[i]: float(sd[i]) for i in range(p)},
        "correlation": {names[i]: {names[j]: float(corr[i, j]) for j in range(p)} for i in range(p)},
        "identifiability": {
            "singular_values": [float(v) for v in singular],
            "condition_number": float(singular[0] / singular[-1]) if singular[-1] > 0 else None,
            "weakest_direction": {names[i]: float(weakest[i]) for i in range(p)},
            "largest_correlations": [{"pair": [names[i], names[j]], "correlation": float(corr[i, j])}
                                     for _c, i, j in pairs[:3]],
        },
    }


def analyse(record: Record, base_params: dict, *, leakage: str = "separate", signals=DEFAULT_SIGNALS,
            extra=(), fit_initial: bool = True, noise: dict | None = None, step: float = 1e-3) -> dict:
    """Identifiability of the parameters from this record's excitation at the
    base parameters, before any fit: the forward-difference sensitivity of
    the simulated signals to log(parameter), each signal divided by its
    noise level (`noise` {signal: standard deviation}; default its range),
    and what jacobian_analysis makes of it. With the true noise levels the
    standard errors are the ones a fit of a record with that noise would
    reach (the Cramer-Rao bound of the white-noise model, s^2 = 1); the
    relative standard error of a log parameter is its standard_error_theta."""
    signals = tuple(signals)
    replay = Replay(record, base_params)
    free = _free_parameters(replay.base, leakage, extra, record.initial if fit_initial else None)
    scale = {s: (noise or {}).get(s) or float(np.ptp(record.measured[s])) or 1.0 for s in signals}
    theta0 = np.zeros(len(free))

    def sim(theta):
        log = replay.simulate(*_values(free, theta, replay.base))
        return np.concatenate([log[s] / scale[s] for s in signals])

    y0 = sim(theta0)
    J = np.empty((len(y0), len(free)))
    for i in range(len(free)):
        theta = theta0.copy()
        theta[i] = step
        J[:, i] = (sim(theta) - y0) / step
    names = [par.name for par in free]
    out = jacobian_analysis(J, names, ssr=float(J.shape[0] - J.shape[1]))   # s^2 = 1: noise as given
    out.update({"parameters": names, "signals": list(signals), "scales": scale, "evaluations": replay.evaluations})
    return out


def _pass_info(name, fit, scale) -> dict:
    return {"weighting": name, "cost": float(fit.cost), "nfev": int(fit.nfev),
            "njev": int(fit.njev) if fit.njev is not None else None, "status": int(fit.status),
            "message": str(fit.message), "scales": {s: float(v) for s, v in scale.items()}}


# ---------------------------------------------------------------- output

def _yaml_number(v: float) -> str:
    return f"{v:.6e}"   # a dot and a signed exponent: a float to YAML 1.1 as well


def fragment_text(report: dict, base_path: str | pathlib.Path | None = None) -> str:
    """A plant YAML fragment (section -> key -> quantity) with the identified
    values; configs/plant.yaml can include it (`include:`, hosted/src/config_plant.c)."""
    table = {row["name"]: row for row in param_table()}
    ref = f"identification of {pathlib.Path(report['input']).name}"
    by_section: dict[str, list[str]] = {}

    def add(key, value, note):
        section, name = key.split(".", 1)
        unit = table[key]["unit"]
        by_section.setdefault(section, []).append(
            f"  {name}: {{value: {_yaml_number(value)}, unit: {json.dumps(unit)}, status: derived, "
            f"ref: {json.dumps(ref)}, note: {json.dumps(note)}}}")

    def ci_note(name):
        lo, hi = report["ci95"][name]
        return (f"95 % CI [{lo:.6g}, {hi:.6g}] {report['units'][name]} (relative standard error "
                f"{100 * report['relative_standard_error'][name]:.2g} %); initial {report['initial'][name]:.4g}")

    for key in FIT_KEYS:
        if key in report["estimate"]:
            add(key, report["estimate"][key], ci_note(key))
        elif key in LEAKAGE_KEYS:
            scale = report["estimate"][LEAKAGE_SCALE]
            lo, hi = report["ci95"][LEAKAGE_SCALE]
            add(key, report["values"][key],
                f"common leakage scale {scale:.4g} (95 % CI [{lo:.4g}, {hi:.4g}]) times the base value "
                f"{report['values'][key] / scale:.4g}")
    for key in report["parameters"]:   # --free extras; not the initial state
        if key not in FIT_KEYS and key != LEAKAGE_SCALE and key in table:
            add(key, report["estimate"][key], ci_note(key))
    offset = report["stribeck_friction"] - report["values"][COULOMB_KEY]
    add(STRIBECK_KEY, report["stribeck_friction"], f"coulomb_friction + {offset:.4g} N (offset kept from the base)")
    head = [f"# Plant parameters identified from {report['input']} (svsdp identify plant)",
            f"# base: {base_path or 'configs/plant.yaml'}; signals {', '.join(report['signals'])}; "
            f"leakage model {report['leakage_model']}; residual RMS "
            + ", ".join(f"{s} {r['rms']:.4g}" for s, r in report["residuals"].items()),
            "# Include it from a plant YAML with  include: [THIS_FILE]  (a list of file names)."]
    body = []
    for section, lines in by_section.items():
        body.append(f"{section}:")
        body.extend(lines)
    return "\n".join(head + body) + "\n"


def summary_lines(report: dict) -> list[str]:
    lines = [f"{report['input']}: {report['samples']} samples over {report['duration_s']:.3f} s, "
             f"signals {', '.join(report['signals'])}, leakage {report['leakage_model']}"]
    lines.append(f"  {'parameter':28s} {'initial':>11s} {'estimate':>11s} {'rel. s.e.':>9s}   95 % interval")
    for name in report["parameters"]:
        lo, hi = report["ci95"][name]
        rel = report["relative_standard_error"].get(name)
        rel_text = f"{100 * rel:8.2g}%" if rel is not None else f"{'-':>9s}"
        lines.append(f"  {name:28s} {report['initial'][name]:11.4g} {report['estimate'][name]:11.5g} "
                     f"{rel_text}   [{lo:.5g}, {hi:.5g}] {report['units'][name]}")
    lines.append("  residual RMS: " + ", ".join(f"{s} {r['rms']:.4g}" for s, r in report["residuals"].items()))
    ident = report["identifiability"]
    worst = ident["largest_correlations"][0] if ident["largest_correlations"] else None
    lines.append(f"  cost (range-scaled) {report['cost_initial_range_scaled']:.4g} -> "
                 f"{report['cost_range_scaled']:.4g}; {report['evaluations']} simulations, "
                 f"{report['wall_time_s']:.1f} s; condition number "
                 + (f"{ident['condition_number']:.3g}" if ident["condition_number"] is not None else "inf")
                 + (f", largest correlation {worst['correlation']:+.3f} ({' / '.join(worst['pair'])})"
                    if worst else ""))
    for w in report["warnings"]:
        lines.append(f"  warning: {w}")
    return lines
