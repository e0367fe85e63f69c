"""Identification of the servo drive's closed speed loop (paper section 3).

Data: the speed reference u (rad/s) and the measured speed y (rad/s) on a
uniform time grid, from a CSV (`t_s,u,y`) or an MCAP log. Convention of a
record: u[k] is the reference held from t[k] to t[k+1] (zero-order hold, as
the runtime plays it), y[k] is measured at t[k]; a delay-free continuous loop
then has a discrete delay nk = 1.

Models, in the delay operator q^-1 (all polynomials monic in A and C):

    ARX    A(q) y = q^-nk B(q) u + k + e
    ARMAX  A(q) y = q^-nk B(q) u + k + C(q) e
    A = 1 + a1 q^-1 + .. + a_na q^-na,  B = b0 + b1 q^-1 + .. + b_(nb-1) q^-(nb-1),
    C = 1 + c1 q^-1 + .. + c_nc q^-nc,  k a constant (an output offset k / A(1))

Default orders na, nb, nc = 2, 3, 2: a continuous second-order loop with any
delay d dt + theta (0 <= theta < dt) sampled with a zero-order hold is exactly
A of order 2 and B with 3 coefficients from nk = d + 1 (the third is zero
when theta = 0); white measurement noise on top of a C/A disturbance is still
ARMAX with nc = 2. The delay nk, unless given, is the one in 0..10 ms (at
least 0..5, at most 0..50 samples) with the least ARX residual on the
estimation data; the continuous delay comes from the reduction below.

ARX is ordinary least squares (numpy). ARMAX is the exact Gaussian maximum
likelihood (= prediction-error) estimate computed with statsmodels' SARIMAX:
SARIMAX is a regression with ARMA errors, y = k + X beta + eta with
phi(L) eta = theta(L) e, so it can express ARMAX exactly when the AR part is
put in the regression and the error is pure MA: order (0, 0, nc) and
X = [-y(t-1) .. -y(t-na), u(t-nk) .. u(t-nk-nb+1)] gives
eta = A(q) y - q^-nk B(q) u - k = C(q) e. The transformation from eta to y is
unit triangular, so the Kalman-filter likelihood of eta is the likelihood of y
given its first max(na, nk+nb-1) samples. (SARIMAX with u alone as exog and
an AR(na) error would be a different structure, y = B u + C/A e: not ARMAX.)

Both are fitted on the first part of the record; the fit is reported on the
held-out rest (default the last 30 %) as the NRMSE of the *simulated* output
(the model run from rest at the start of the record on u alone, no measured
outputs): fit = 100 (1 - ||y - yhat|| / ||y - mean y||).

Reduction to the continuous second-order model

    G(s) = gain wn^2 / (s^2 + 2 zeta wn s + wn^2) e^(-s delay_s)

1. start values: wn and zeta of the dominant pole pair of A (s = ln(z) / dt;
   dominant = slowest, negative-real z poles skipped), gain = B(1) / A(1),
   delay (nk - 1) dt;
2. gain, wn, zeta, delay are then fitted (scipy least_squares) so that the
   sampled step response of G equals the identified discrete model's step
   response over about 8 time constants of its slowest pole. A step is exact
   under the zero-order hold, so this compares like with like; for na = 2
   the result stays at the discrete poles, for na > 2 it is a true reduction.
   G is simulated exactly: zero-order hold with the fractional delay
   (Astrom and Wittenmark's Gamma0/Gamma1 split), see `second_order_discrete`.
"""
from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import sys
import time
import warnings

import numpy as np
from scipy import optimize, signal
from scipy.linalg import expm

CSV_COLUMNS = ("t_s", "u", "y")
TELEMETRY = "/svsdp/telemetry"
INPUTS = "/svsdp/inputs"
PLANT = "/svsdp/plant"
DT_TOLERANCE = 0.05      # a time step more than 5 % off the median step is a gap or jitter: rejected
METHODS = ("arx", "armax")
DEFAULT_ORDERS = (2, 3, 2)   # a second-order loop with any (fractional) delay, sampled with a ZOH
MIN_SAMPLES = 50


class IdentificationError(ValueError):
    """Data or a request identification cannot use; the message says where and why."""


class DataError(IdentificationError):
    """A bad input file: the message names the file and the line (CSV) or the
    channel and message (MCAP)."""

    def __init__(self, path, reason: str, line: int | None = None):
        self.path, self.line, self.reason = str(path), line, reason
        where = f"{path}: line {line}: " if line is not None else f"{path}: "
        super().__init__(where + reason)


@dataclasses.dataclass
class Record:
    t_s: np.ndarray
    u: np.ndarray
    y: np.ndarray
    path: str
    source: str           # "csv", "mcap /svsdp/telemetry", "mcap /svsdp/inputs + /svsdp/plant"
    note: str = ""

    @property
    def dt_s(self) -> float:
        """Sample time: the mean step (the steps were checked to be uniform)."""
        return float((self.t_s[-1] - self.t_s[0]) / (len(self.t_s) - 1))


class Progress:
    """A one-line progress display on stderr, shown only once the work has
    taken more than a second, when stderr is a terminal and quiet is false;
    a bar when the total is known, a counter when it is only an upper bound
    (`total=None`). `close` erases the line."""

    def __init__(self, label: str, total: int | None, quiet: bool = False, stream=None):
        self.label, self.total, self.quiet = label, total, quiet
        self.stream = stream if stream is not None else sys.stderr
        self.start = time.monotonic()
        self.last = 0.0
        self.width = 0

    def update(self, done: int, text: str = "") -> None:
        now = time.monotonic()
        if self.quiet or now - self.start < 1.0 or now - self.last < 0.1:
            return
        if not getattr(self.stream, "isatty", lambda: False)():
            return
        self.last = now
        if self.total:
            bar = "#" * int(30 * min(1.0, done / self.total))
            line = f"{self.label} [{bar:30s}] {done}/{self.total} {text} ({now - self.start:.0f} s)"
        else:
            line = f"{self.label}: {done} {text} ({now - self.start:.0f} s)"
        self.stream.write("\r" + line.ljust(self.width))
        self.stream.flush()
        self.width = max(self.width, len(line))

    def close(self) -> None:
        if self.width:
            self.stream.write("\r" + " " * self.width + "\r")
            self.stream.flush()


# --------------------------------------------------------------------- input

def load(path: str | pathlib.Path) -> Record:
    """A CSV (`t_s,u,y`) or an MCAP log, by its content (MCAP magic) or suffix."""
    path = pathlib.Path(path)
    try:
        with open(path, "rb") as stream:
            magic = stream.read(8)
    except FileNotFoundError:
        raise DataError(path, "file not found") from None
    except OSError as exc:
        raise DataError(path, f"cannot read: {exc.strerror}") from None
    if magic.startswith(b"\x89MCAP") or path.suffix.lower() == ".mcap":
        return load_mcap(path)
    return load_csv(path)


def load_csv(path: str | pathlib.Path) -> Record:
    """CSV with a header row naming at least t_s, u and y (any order, more
    columns allowed); `#` lines and blank lines are skipped. Every error names
    the line (1-based, as an editor shows it)."""
    path = pathlib.Path(path)
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise DataError(path, "not a text (CSV) file") from None
    except FileNotFoundError:
        raise DataError(path, "file not found") from None
    header, columns, rows, lines = None, None, [], []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(",")]
        if header is None:
            header = fields
            missing = [c for c in CSV_COLUMNS if c not in header]
            if missing:
                raise DataError(path, f"header {','.join(header)!r}: missing column(s) "
                                      f"{', '.join(missing)} (needed: {', '.join(CSV_COLUMNS)})", number)
            columns = [header.index(c) for c in CSV_COLUMNS]
            continue
        if len(fields) != len(header):
            raise DataError(path, f"{len(fields)} fields, the header has {len(header)}", number)
        values = []
        for name, index in zip(CSV_COLUMNS, columns):
            field = fields[index]
            if field == "":
                raise DataError(path, f"column {name} is empty", number)
            try:
                value = float(field)
            except ValueError:
                raise DataError(path, f"column {name}: {field!r} is not a number", number) from None
            if math.isnan(value):
                raise DataError(path, f"column {name} is NaN", number)
            if math.isinf(value):
                raise DataError(path, f"column {name} is infinite ({field})", number)
            values.append(value)
        rows.append(values)
        lines.append(number)
    if header is None:
        raise DataError(path, f"no header row (expected the columns {','.join(CSV_COLUMNS)})")
    data = np.array(rows, dtype=float).reshape(-1, 3)
    _check_time(data[:, 0], path, lambda i: lines[i], "line")
    return Record(data[:, 0], data[:, 1], data[:, 2], str(path), "csv")


def _check_time(t: np.ndarray, path, line_of, kind: str) -> None:
    """Strictly increasing, uniformly sampled; `line_of(i)` -> line (CSV) or
    message index (MCAP) of row i, `kind` names what that number counts."""
    if len(t) < MIN_SAMPLES:
        raise DataError(path, f"{len(t)} samples; at least {MIN_SAMPLES} needed")
    step = np.diff(t)
    bad = np.flatnonzero(step <= 0)
    where = (lambda i: {"line": line_of(i)}) if kind == "line" else (lambda i: {})
    prefix = (lambda i: "") if kind == "line" else (lambda i: f"{kind} {line_of(i)}: ")
    if len(bad):
        i = bad[0] + 1
        raise DataError(path, f"{prefix(i)}t_s = {t[i]:.9g} s is not after t_s = {t[i - 1]:.9g} s of {kind} "
                              f"{line_of(i - 1)} (time must increase)", **where(i))
    dt = float(np.median(step))
    off = np.flatnonzero(np.abs(step - dt) > DT_TOLERANCE * dt)
    if len(off):
        i = off[0] + 1
        raise DataError(path, f"{prefix(i)}time step {step[i - 1]:.9g} s (from t_s = {t[i - 1]:.9g} s) differs "
                              f"from the median step {dt:.9g} s by more than {100 * DT_TOLERANCE:g} % "
                              f"(a gap or non-uniform sampling)", **where(i))


def load_mcap(path: str | pathlib.Path) -> Record:
    """(wm_ref_radps, wm_radps) from /svsdp/telemetry, else from /svsdp/inputs
    and /svsdp/plant (as `svsdp simulate` writes them). JSON messages.

    The simulator logs, in row k, the reference applied during the step that
    *ends* at t[k]; the record's convention (held from t[k]) is restored by
    pairing y[k] with the reference of row k + 1 (exact when the reference is
    constant over each log period, e.g. an excitation at the log period).
    Telemetry is taken as is: the runtime publishes, per cycle, the speed read
    at the start of the cycle and the reference it then sends."""
    from mcap.reader import make_reader

    path = pathlib.Path(path)
    messages: dict[str, list] = {TELEMETRY: [], INPUTS: [], PLANT: []}
    topics: set[str] = set()
    try:
        with open(path, "rb") as stream:
            reader = make_reader(stream)
            for _schema, channel, message in reader.iter_messages():
                topics.add(channel.topic)
                if channel.topic in messages:
                    if channel.message_encoding != "json":
                        raise DataError(path, f"channel {channel.topic}: message encoding "
                                              f"{channel.message_encoding!r}, only 'json' is read")
                    messages[channel.topic].append((message.log_time, message.data))
    except DataError:
        raise
    except FileNotFoundError:
        raise DataError(path, "file not found") from None
    except Exception as exc:  # the mcap reader's own errors (bad magic, truncated records, ...)
        raise DataError(path, f"not a readable MCAP file ({type(exc).__name__}: {exc})") from None
    have = {topic for topic, rows in messages.items() if rows}
    if TELEMETRY in have:
        t, (u, y) = _channel(path, TELEMETRY, messages[TELEMETRY], ("wm_ref_radps", "wm_radps"))
        record = Record(t, u, y, str(path), f"mcap {TELEMETRY}")
    elif {INPUTS, PLANT} <= have:
        t_in, (u,) = _channel(path, INPUTS, messages[INPUTS], ("wm_ref_radps",))
        t_pl, (y,) = _channel(path, PLANT, messages[PLANT], ("wm_radps",))
        common, i_in, i_pl = np.intersect1d(np.round(t_in * 1e9).astype(np.int64),
                                            np.round(t_pl * 1e9).astype(np.int64), return_indices=True)
        if len(common) < MIN_SAMPLES + 1:
            raise DataError(path, f"{INPUTS} and {PLANT} share {len(common)} time stamps; "
                                  f"at least {MIN_SAMPLES + 1} needed")
        t, u, y = t_pl[i_pl], u[i_in], y[i_pl]
        record = Record(t[:-1], u[1:], y[:-1], str(path), f"mcap {INPUTS} + {PLANT}",
                        note="reference of log row k+1 paired with the speed of row k (simulator logs the "
                             "reference applied during the step ending at the row's time)")
    else:
        missing = []
        for topic in (TELEMETRY, INPUTS, PLANT):
            if topic not in have:
                missing.append(topic + (" (no messages)" if topic in topics else ""))
        raise DataError(path, f"missing channel(s) {', '.join(missing)}: needs {TELEMETRY} "
                              f"(fields wm_ref_radps, wm_radps) or {INPUTS} (wm_ref_radps) with {PLANT} "
                              f"(t_s, wm_radps); channels in the file: {', '.join(sorted(topics)) or 'none'}")
    kind = f"{TELEMETRY} message" if record.source.endswith(TELEMETRY) else f"{INPUTS} + {PLANT} sample"
    _check_time(record.t_s, path, lambda i: i, kind)
    return record


def _channel(path, topic: str, rows: list, fields: tuple[str, ...]):
    """(t, [field arrays]) of a JSON channel's messages in time order; t from
    the message's t_s when it has one (telemetry may arrive out of order: the
    log time is the recorder's receive time), else from the log time."""
    rows.sort(key=lambda r: r[0])
    t = np.empty(len(rows))
    out = [np.empty(len(rows)) for _ in fields]
    for k, (log_time, data) in enumerate(rows):
        try:
            msg = json.loads(data)
        except ValueError:
            raise DataError(path, f"channel {topic}: message {k} is not JSON") from None
        where = f"channel {topic}: message {k} (log time {log_time * 1e-9:.9g} s)"
        for j, name in enumerate(fields):
            if name not in msg:
                raise DataError(path, f"{where} has no field {name!r} (fields: {', '.join(sorted(msg))})")
            value = msg[name]
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
                raise DataError(path, f"{where}: {name} = {value!r} is not a finite number")
            out[j][k] = value
        t[k] = msg["t_s"] if isinstance(msg.get("t_s"), (int, float)) else log_time * 1e-9
    order = np.argsort(t, kind="stable")
    return t[order], [column[order] for column in out]


# -------------------------------------------------------------------- models

def _regressors(u: np.ndarray, y: np.ndarray, na: int, nb: int, nk: int, start: int) -> np.ndarray:
    """Rows t = start..N-1 of [-y(t-1) .. -y(t-na), u(t-nk) .. u(t-nk-nb+1)]."""
    n = len(y)
    cols = [-y[start - i:n - i] for i in range(1, na + 1)]
    cols += [u[start - nk - j:n - nk - j] for j in range(nb)]
    return np.column_stack(cols)


def _start(na: int, nb: int, nk: int) -> int:
    return max(na, nk + nb - 1, 1)


def arx(u: np.ndarray, y: np.ndarray, na: int, nb: int, nk: int, start: int | None = None):
    """Least squares of A(q) y = q^-nk B(q) u + k + e; returns (a, b, k, residual variance)."""
    start = _start(na, nb, nk) if start is None else start
    phi = _regressors(u, y, na, nb, nk, start)
    phi = np.column_stack([phi, np.ones(len(phi))])
    theta, *_ = np.linalg.lstsq(phi, y[start:], rcond=None)
    resid = y[start:] - phi @ theta
    return np.r_[1.0, theta[:na]], theta[na:na + nb], float(theta[-1]), float(np.mean(resid ** 2))


def armax(u: np.ndarray, y: np.ndarray, na: int, nb: int, nc: int, nk: int, maxiter: int = 500,
          quiet: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float, dict]:
    """Exact Gaussian ML of A(q) y = q^-nk B(q) u + k + C(q) e with
    statsmodels SARIMAX (see the module docstring); returns
    (a, b, c, k, noise variance, info)."""
    try:
        import statsmodels
        from statsmodels.tsa.statespace.sarimax import SARIMAX
    except ImportError:
        raise IdentificationError("ARMAX needs statsmodels (pip install statsmodels, version pinned in "
                                  "requirements.txt)") from None
    start = _start(na, nb, nk)
    exog = _regressors(u, y, na, nb, nk, start)
    # The lagged outputs are nearly collinear (slow poles against the sample
    # time), which makes the likelihood badly conditioned in the regression
    # coefficients and L-BFGS slow. The ML estimate does not change under a
    # linear reparametrisation, so fit on orthonormal columns Q sqrt(N) of
    # exog = Q R and map back: beta = (R / sqrt(N))^-1 gamma (on the drive
    # test data: a third of the iterations, 8x less time).
    q, r = np.linalg.qr(exog)
    root = math.sqrt(len(exog))
    model = SARIMAX(y[start:], exog=q * root, order=(0, 0, nc), trend="c", enforce_invertibility=True,
                    concentrate_scale=True)
    progress = Progress("ARMAX maximum likelihood", None, quiet)
    count = [0]

    def callback(_params):
        count[0] += 1
        progress.update(count[0], f"iterations (at most {maxiter})")

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # SARIMAX starts from the OLS (= ARX) regression and an MA fitted to its residuals
        result = model.fit(method="lbfgs", maxiter=maxiter, disp=False, callback=callback)
    progress.close()
    values = dict(zip(model.param_names, np.asarray(result.params, dtype=float)))
    regression = np.linalg.solve(r / root, [values[f"x{i}"] for i in range(1, na + nb + 1)])
    a = np.r_[1.0, regression[:na]]
    b = np.array(regression[na:])
    c = np.r_[1.0, [values[f"ma.L{i}"] for i in range(1, nc + 1)]]
    info = {"estimator": f"statsmodels {statsmodels.__version__} SARIMAX(0,0,{nc}) with a constant, exog = lagged "
                         "-y and u (orthonormalised), exact Gaussian ML (Kalman filter), L-BFGS",
            "converged": bool(result.mle_retvals.get("converged", False)),
            "iterations": int(result.mle_retvals.get("iterations", count[0])),
            "loglike": float(result.llf),
            # statsmodels' ConvergenceWarning is reported as "converged": false (and a warning of ours)
            "warnings": sorted({str(w.message).splitlines()[0] for w in caught
                                if w.category.__name__ != "ConvergenceWarning"})}
    return a, b, c, float(values["intercept"]), float(result.scale), info


def select_delay(u: np.ndarray, y: np.ndarray, na: int, nb: int, max_delay: int) -> tuple[int, list[float]]:
    """The delay nk in 0..max_delay with the least ARX residual (same rows for all)."""
    start = _start(na, nb, max_delay)
    losses = [arx(u, y, na, nb, nk, start)[3] for nk in range(max_delay + 1)]
    return int(np.argmin(losses)), losses


def simulate(a, b, nk: int, u: np.ndarray) -> np.ndarray:
    """Output of q^-nk B/A on u from rest (no noise)."""
    return signal.lfilter(np.r_[np.zeros(nk), b], a, u)


def nrmse_fit(y: np.ndarray, yhat: np.ndarray) -> float:
    """100 (1 - ||y - yhat|| / ||y - mean(y)||), percent (100 = perfect, may be negative)."""
    y, yhat = np.asarray(y, float), np.asarray(yhat, float)
    den = np.linalg.norm(y - y.mean())
    if den == 0:
        return float("nan")
    return float(100.0 * (1.0 - np.linalg.norm(y - yhat) / den))


# ---------------------------------------------------------------- reduction

def second_order_discrete(gain: float, wn: float, zeta: float, delay_s: float, dt_s: float):
    """(b, a) in q^-1 of the exact zero-order-hold sampling of
    gain wn^2 / (s^2 + 2 zeta wn s + wn^2) e^(-s delay_s), any delay >= 0
    (delay = d dt + theta: the input u[k-d] acts for dt - theta of the
    step, u[k-d-1] for the first theta)."""
    A = np.array([[0.0, 1.0], [-wn * wn, -2.0 * zeta * wn]])
    B = np.array([0.0, gain * wn * wn])

    def integral(t):
        m = np.zeros((3, 3))
        m[:2, :2], m[:2, 2] = A * t, B * t
        e = expm(m)
        return e[:2, :2], e[:2, 2]

    d = int(math.floor(delay_s / dt_s + 1e-12))
    theta = max(0.0, delay_s - d * dt_s)
    phi, _ = integral(dt_s)
    phi_rest, gamma0 = integral(dt_s - theta)
    _, g_theta = integral(theta)
    gamma1 = phi_rest @ g_theta
    ad = np.zeros((3, 3))
    ad[:2, :2], ad[:2, 2] = phi, gamma1
    bd = np.r_[gamma0, 1.0].reshape(3, 1)
    num, den = signal.ss2tf(ad, bd, np.array([[1.0, 0.0, 0.0]]), np.zeros((1, 1)))
    return np.r_[np.zeros(d), num[0]], den


def _pole_pair(a: np.ndarray, dt_s: float) -> tuple[float, float, np.ndarray]:
    """wn, zeta of the dominant (slowest) pole pair of A; also all poles (z)."""
    z = np.roots(a)
    s = np.log(z.astype(complex)) / dt_s
    usable = [i for i in range(len(z)) if not (abs(z[i].imag) < 1e-9 and z[i].real <= 0)]
    if not usable:
        usable = list(range(len(z)))
    order = sorted(usable, key=lambda i: -abs(z[i]))
    first = s[order[0]]
    if abs(first.imag) > 1e-9 * max(1.0, abs(first)):
        pair = (first, np.conj(first))
    elif len(order) > 1:
        second = s[order[1]]
        pair = (first, second if abs(second.imag) < 1e-9 * max(1.0, abs(second)) else second.real + 0j)
    else:
        pair = (first, first)
    prod = (pair[0] * pair[1]).real
    wn = math.sqrt(abs(prod))
    zeta = -(pair[0] + pair[1]).real / (2.0 * wn) if wn > 0 else 1.0
    return wn, zeta, z


def reduce_second_order(a, b, nk: int, dt_s: float) -> dict:
    """The continuous second-order model with delay of a stable discrete model."""
    z = np.roots(a)
    if len(z) and np.max(np.abs(z)) >= 1.0:
        raise IdentificationError(f"the identified model is not stable (pole |z| = {np.max(np.abs(z)):.4f}); "
                                  f"no second-order reduction (more excitation, other orders or delay?)")
    bq = np.r_[np.zeros(nk), b]
    dc = float(np.sum(bq) / np.sum(a))
    wn0, zeta0, _ = _pole_pair(a, dt_s)
    slowest = float(np.max(np.abs(z))) if len(z) else 0.5
    tau_slow = -dt_s / math.log(max(slowest, 1e-6))
    horizon = int(min(50000, max(60, math.ceil(8 * tau_slow / dt_s) + nk + 10)))
    target = signal.lfilter(bq, a, np.ones(horizon))
    scale = max(abs(dc), float(np.max(np.abs(target))), 1e-12)
    wn_max = math.pi / dt_s

    def residual(p):
        g, wn, zeta, tau = p
        bb, aa = second_order_discrete(g, wn, zeta, tau, dt_s)
        return (signal.lfilter(bb, aa, np.ones(horizon)) - target) / scale

    lower = [-np.inf, 1e-3 * wn_max, 1e-3, 0.0]
    upper = [np.inf, wn_max, 10.0, 0.5 * horizon * dt_s]
    best = None
    for tau0 in sorted({0.0, max(0.0, (nk - 1) * dt_s), nk * dt_s}):
        p0 = [dc, min(max(wn0, 1.01 * lower[1]), 0.99 * wn_max), min(max(zeta0, 0.01), 9.0), tau0]
        sol = optimize.least_squares(residual, p0, bounds=(lower, upper), x_scale=[scale, wn0 or 1.0, 1.0, dt_s],
                                     xtol=1e-12, ftol=1e-12, gtol=1e-12)
        if best is None or sol.cost < best.cost:
            best = sol
    g, wn, zeta, tau = (float(v) for v in best.x)
    warn = []
    if not 0.5 < wn / max(wn0, 1e-12) < 2.0:
        warn.append(f"the fitted wn {wn:.4g} rad/s is far from the dominant poles' {wn0:.4g} rad/s: the discrete "
                    f"model is not close to second order (orders, delay, excitation?)")
    rms = float(np.sqrt(np.mean(best.fun ** 2)))
    if rms > 0.02:
        warn.append(f"the second-order step response misses the discrete model's by {100 * rms:.1f} % rms")
    return {"warnings": warn, "gain": g, "wn_radps": wn, "wn_Hz": wn / (2 * math.pi), "zeta": zeta, "delay_s": tau,
            "step_response_rms_error": rms,
            "step_response_samples": horizon,
            "dominant_poles": {"wn_radps": wn0, "zeta": zeta0},
            "method": ("start: dominant pole pair of A (s = ln z / dt) and B(1)/A(1); then gain, wn, zeta, delay "
                       "fitted (least squares) to the discrete model's step response; exact ZOH sampling with "
                       "fractional delay")}


# ------------------------------------------------------------------- drive

def _f90(u: np.ndarray, dt_s: float) -> float:
    """The frequency below which 90 % of the power of u (mean removed) lies."""
    power = np.cumsum(np.abs(np.fft.rfft(u - np.mean(u))) ** 2)
    if power[-1] == 0:
        return 0.0
    return float(np.fft.rfftfreq(len(u), dt_s)[np.searchsorted(power, 0.9 * power[-1])])


def parse_orders(text: str) -> tuple[int, int, int]:
    """'na,nb' or 'na,nb,nc' -> (na, nb, nc); nc defaults to na."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = [int(p) for p in parts]
    except ValueError:
        raise IdentificationError(f"orders {text!r}: expected na,nb[,nc] as integers, e.g. 2,3,2") from None
    if len(values) not in (2, 3):
        raise IdentificationError(f"orders {text!r}: expected na,nb[,nc], e.g. 2,3,2")
    if len(values) == 2:
        values.append(values[0])
    na, nb, nc = values
    if na < 1 or nb < 1 or nc < 0 or max(values) > 20:
        raise IdentificationError(f"orders {text!r}: need na >= 1, nb >= 1, nc >= 0, each at most 20")
    return na, nb, nc


def identify_drive(record: Record, method: str = "armax", orders=DEFAULT_ORDERS, delay: int | None = None,
                   validation_fraction: float = 0.3, max_delay: int | None = None, quiet: bool = False) -> dict:
    """Identify, validate and reduce; returns the JSON-able report."""
    if method not in METHODS:
        raise IdentificationError(f"method {method!r}; expected one of {list(METHODS)}")
    na, nb, nc = orders
    if method == "arx":
        nc = 0
    if not 0.05 <= validation_fraction <= 0.9:
        raise IdentificationError(f"validation fraction {validation_fraction} outside 0.05 .. 0.9")
    dt = record.dt_s
    n = len(record.y)
    n_est = int(math.floor((1.0 - validation_fraction) * n))
    if n_est < MIN_SAMPLES + 3 * (na + nb + nc) or n - n_est < MIN_SAMPLES:
        raise IdentificationError(f"{record.path}: {n} samples are too few for orders {na},{nb},{nc} and a "
                                  f"{validation_fraction:g} validation part")
    u, y = record.u, record.y
    if np.std(u[:n_est]) == 0:
        raise IdentificationError(f"{record.path}: the speed reference is constant in the estimation part "
                                  f"(no excitation)")
    if max_delay is None:
        max_delay = int(max(5, min(50, round(0.01 / dt))))
    losses = None
    if delay is None:
        nk, losses = select_delay(u[:n_est], y[:n_est], na, nb, max_delay)
    else:
        if delay < 0:
            raise IdentificationError(f"delay {delay} must be >= 0 samples")
        nk = int(delay)
    if method == "arx":
        a, b, k, var = arx(u[:n_est], y[:n_est], na, nb, nk)
        c = np.array([1.0])
        info = {"estimator": "ordinary least squares (numpy.linalg.lstsq)"}
    else:
        a, b, c, k, var, info = armax(u[:n_est], y[:n_est], na, nb, nc, nk, quiet=quiet)
    offset = float(k / np.sum(a))
    yhat = simulate(a, b, nk, u) + offset
    val = slice(n_est, n)
    est = slice(_start(na, nb, nk), n_est)
    poles = np.roots(a)
    reduced = reduce_second_order(a, b, nk, dt)
    bb, aa = second_order_discrete(reduced["gain"], reduced["wn_radps"], reduced["zeta"], reduced["delay_s"], dt)
    yhat2 = signal.lfilter(bb, aa, u) + offset
    reduced["output_offset"] = offset
    reduced["fit"] = {"validation_nrmse_percent": nrmse_fit(y[val], yhat2[val]),
                      "estimation_nrmse_percent": nrmse_fit(y[est], yhat2[est])}
    warn = list(info.pop("warnings", []))
    if method == "armax" and not info.get("converged", True):
        warn.append(f"the ARMAX likelihood optimisation did not report convergence after {info['iterations']} "
                    f"iterations (normal for nearly noise-free data; check the fit)")
    warn += reduced.pop("warnings")
    f90 = _f90(u[:n_est], dt), _f90(u[val], dt)
    if f90[0] < 0.5 * f90[1]:
        warn.append(f"90 % of the reference's power lies below {f90[0]:.4g} Hz in the estimation part but below "
                    f"{f90[1]:.4g} Hz in the validation part: the model never saw the top of the band (a single "
                    f"sweep? use prbs or multisine, or repeat the sweep)")
    if reduced["wn_radps"] > 0.5 * math.pi / dt:
        warn.append(f"wn {reduced['wn_radps']:.4g} rad/s is above half the Nyquist frequency "
                    f"{math.pi / dt:.4g} rad/s: sample faster")
    report = {
        "input": {"file": record.path, "source": record.source, "samples": n, "dt_s": dt,
                  "t0_s": float(record.t_s[0]), "estimation_samples": n_est, "validation_samples": n - n_est,
                  "validation_fraction": validation_fraction,
                  "convention": "u[k] held from t[k] (ZOH), y[k] measured at t[k]" +
                                (f"; {record.note}" if record.note else "")},
        "method": method,
        "discrete": {
            "structure": ("A(q) y = q^-nk B(q) u + k + C(q) e" if method == "armax"
                          else "A(q) y = q^-nk B(q) u + k + e"),
            "orders": {"na": na, "nb": nb, "nc": nc}, "delay_samples": nk,
            "delay_selected": "given" if delay is not None else f"least ARX residual over 0..{max_delay}",
            "a": a.tolist(), "b": b.tolist(), "c": c.tolist(), "intercept": float(k), "dt_s": dt,
            "output_offset": offset, "noise_variance": var,
            "dc_gain": float(np.sum(b) / np.sum(a)),
            "poles_z": [[float(p.real), float(p.imag)] for p in poles],
            **info,
        },
        "fit": {"validation_nrmse_percent": nrmse_fit(y[val], yhat[val]),
                "estimation_nrmse_percent": nrmse_fit(y[est], yhat[est]),
                "definition": "100 (1 - ||y - yhat|| / ||y - mean(y)||) of the simulated output yhat = "
                              "q^-nk B/A u + k/A(1) (run on u from rest at the start of the record, no measured "
                              "outputs), on the held-out last part"},
        "second_order": reduced,
        "warnings": warn,
    }
    if losses is not None:
        report["discrete"]["delay_scan_arx_residual_variance"] = losses
    return report


def validation_signals(record: Record, report: dict) -> dict:
    """Measured, discrete-model and second-order outputs over the record."""
    d, r = report["discrete"], report["second_order"]
    yhat = simulate(np.array(d["a"]), np.array(d["b"]), d["delay_samples"], record.u) + d["output_offset"]
    bb, aa = second_order_discrete(r["gain"], r["wn_radps"], r["zeta"], r["delay_s"], d["dt_s"])
    yhat2 = signal.lfilter(bb, aa, record.u) + d["output_offset"]
    return {"t_s": record.t_s, "u": record.u, "y": record.y, "model": yhat, "second_order": yhat2}


def plot_validation(path: str | pathlib.Path, record: Record, report: dict) -> None:
    """Paper fig. 2 style: measured speed, z-domain model and simplified
    second-order model on the validation data; their step responses."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sig = validation_signals(record, report)
    d, r = report["discrete"], report["second_order"]
    n_est, dt = report["input"]["estimation_samples"], d["dt_s"]
    window = min(len(record.y) - n_est, max(100, int(round(0.1 / dt))))
    k = slice(n_est, n_est + window)
    t = sig["t_s"][k]
    fig, axes = plt.subplots(2, 1, figsize=(10, 7))
    ax = axes[0]
    ax.step(t, sig["u"][k], "0.6", where="post", lw=0.8, label=r"$\omega_{m,ref}$")
    ax.plot(t, sig["y"][k], "k", lw=1.0, label=r"measured $\omega_m$")
    ax.plot(t, sig["model"][k], "C0--", lw=1.2,
            label=f"z-domain {report['method'].upper()} model ({report['fit']['validation_nrmse_percent']:.1f} %)")
    ax.plot(t, sig["second_order"][k], "C3:", lw=1.5,
            label=f"second order ({r['fit']['validation_nrmse_percent']:.1f} %)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("speed [rad/s]")
    ax.set_title(f"(a) validation data, first {window * dt:.3g} s (fits: NRMSE over the whole validation part)")
    low, high = ax.get_ylim()
    ax.set_ylim(low, high + 0.3 * (high - low))
    ax.legend(fontsize=8, loc="upper center", ncol=4)
    ax = axes[1]
    steps = r["step_response_samples"]
    ts = np.arange(steps) * dt
    ax.plot(ts * 1e3, signal.lfilter(np.r_[np.zeros(d["delay_samples"]), d["b"]], d["a"], np.ones(steps)),
            "C0o", ms=3, label="z-domain model")
    bb, aa = second_order_discrete(r["gain"], r["wn_radps"], r["zeta"], r["delay_s"], dt)
    ax.plot(ts * 1e3, signal.lfilter(bb, aa, np.ones(steps)), "C3-",
            label=(f"second order: gain {r['gain']:.3f}, $\\omega_n$ {r['wn_radps']:.1f} rad/s, "
                   f"$\\zeta$ {r['zeta']:.3f}, delay {r['delay_s'] * 1e3:.2f} ms"))
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("unit step response")
    ax.set_title("(b) step responses")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
