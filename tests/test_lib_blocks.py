"""Library blocks PI and low-pass (lib/include/svsdp/pi.h, filter.h) through
cffi, double and float builds, against independent references: SciPy's
discretizations and closed-form sums. Float values are rounded to float32
before they go into a reference, so the comparison sees only the block's
arithmetic."""
import math

import numpy as np
import pytest
from scipy import signal

from svsdp.control.lib import REALS, load

RTOL = {"double": 1e-12, "float": 1e-5}


@pytest.fixture(params=REALS)
def real(request):
    return request.param


@pytest.fixture
def blk(real):
    ffi, lib = load(real)
    return Blocks(ffi, lib, real)


class Blocks:
    """The library plus per-build rounding and tolerance."""

    def __init__(self, ffi, lib, real):
        self.ffi, self.lib, self.real = ffi, lib, real
        self.rtol = RTOL[real]
        self.r = (lambda x: float(np.float32(x))) if real == "float" else float

    def close(self, got, want, scale=None):
        got, want = np.asarray(got), np.asarray(want)
        scale = np.max(np.abs(want)) if scale is None else scale
        np.testing.assert_allclose(got, want, rtol=0, atol=self.rtol * max(scale, 1e-300))

    # ---- filters --------------------------------------------------------
    def lowpass2(self, wn, zeta, dt, u, initial=0.0):
        ffi, lib = self.ffi, self.lib
        p = ffi.new("svsdp_lowpass2_params_t *", {"wn_radps": wn, "zeta": zeta})
        s = ffi.new("svsdp_lowpass2_state_t *")
        assert lib.svsdp_lowpass2_init(p, s, initial) == lib.SVSDP_OK
        return self._run(lib.svsdp_lowpass2_step, "svsdp_lowpass2", p, s, dt, u)

    def lowpass1(self, tau, dt, u, initial=0.0):
        ffi, lib = self.ffi, self.lib
        p = ffi.new("svsdp_lowpass1_params_t *", {"tau_s": tau})
        s = ffi.new("svsdp_lowpass1_state_t *")
        assert lib.svsdp_lowpass1_init(p, s, initial) == lib.SVSDP_OK
        return self._run(lib.svsdp_lowpass1_step, "svsdp_lowpass1", p, s, dt, u)

    def _run(self, step, prefix, p, s, dt, u):
        inp = self.ffi.new(f"{prefix}_inputs_t *")
        out = self.ffi.new(f"{prefix}_outputs_t *")
        dts = np.broadcast_to(dt, np.shape(u))
        y = np.empty(len(u))
        for k, (uk, dk) in enumerate(zip(u, dts)):
            inp.u, inp.dt_s = uk, dk
            step(p, s, inp, out)
            assert out.flags == 0
            y[k] = out.y
        return y

    # ---- PI -------------------------------------------------------------
    def pi(self, kp, ti, out_min, out_max, initial=0.0):
        ffi, lib = self.ffi, self.lib
        p = ffi.new("svsdp_pi_params_t *", {"kp": kp, "ti_s": ti, "out_min": out_min, "out_max": out_max})
        s = ffi.new("svsdp_pi_state_t *")
        assert lib.svsdp_pi_init(p, s, initial) == lib.SVSDP_OK
        return Pi(self, p, s)


class Pi:
    def __init__(self, blk, p, s):
        self.lib, self.p, self.s = blk.lib, p, s
        self.inp = blk.ffi.new("svsdp_pi_inputs_t *")
        self.out = blk.ffi.new("svsdp_pi_outputs_t *")

    def step(self, error, dt, lo=None, hi=None, track=0, track_value=0.0):
        i = self.inp
        i.error, i.dt_s, i.track, i.track_value = error, dt, track, track_value
        i.lo = self.p.out_min if lo is None else lo
        i.hi = self.p.out_max if hi is None else hi
        self.lib.svsdp_pi_step(self.p, self.s, i, self.out)
        return self.out


# ---- second-order low-pass ------------------------------------------------

LOWPASS2_CASES = [  # (wn rad/s, zeta, dt s)
    (2 * math.pi * 20, 0.7, 1e-3),
    (2 * math.pi * 5, 0.2, 1e-3),
    (2 * math.pi * 100, 1.5, 1e-3),
    (2 * math.pi * 20, 0.7, 1e-2),
    (2800.0, 0.7, 1e-3),  # wn dt / 2 = 1.4, close to the 0.95 pi / 2 limit
]


def prewarped_tustin(wn, zeta, dt):
    """SciPy's bilinear transform of the prototype prewarped so that the
    discrete filter has its natural frequency at wn: (b, a)."""
    wa = 2.0 / dt * math.tan(wn * dt / 2.0)
    num, den, _ = signal.cont2discrete(([wa * wa], [1.0, 2 * zeta * wa, wa * wa]), dt, method="bilinear")
    return np.ravel(num), np.ravel(den)


def settle_steps(a, floor=1e-17):
    """Samples until the slowest pole has decayed below floor."""
    r = max(abs(np.roots(a)))
    return int(math.ceil(math.log(floor) / math.log(r))) + 10


@pytest.mark.parametrize("wn,zeta,dt", LOWPASS2_CASES)
def test_lowpass2_matches_scipy_in_time(blk, wn, zeta, dt):
    wn, zeta, dt = blk.r(wn), blk.r(zeta), blk.r(dt)
    b, a = prewarped_tustin(wn, zeta, dt)
    rng = np.random.default_rng(1)
    n = 1500
    u = np.concatenate([np.ones(n // 2), rng.uniform(-1, 1, n - n // 2)])
    u = np.array([blk.r(x) for x in u])
    _, want = signal.dlsim((b, a, dt), u)
    blk.close(blk.lowpass2(wn, zeta, dt, u), want.ravel())
    # from a steady state at 3: the same response on top of it
    blk.close(blk.lowpass2(wn, zeta, dt, u + 3.0, initial=3.0) - 3.0, want.ravel(), scale=4.0)


@pytest.mark.parametrize("wn,zeta,dt", LOWPASS2_CASES)
def test_lowpass2_frequency_response_and_prewarp(blk, wn, zeta, dt):
    wn, zeta, dt = blk.r(wn), blk.r(zeta), blk.r(dt)
    b, a = prewarped_tustin(wn, zeta, dt)
    u = np.zeros(settle_steps(a))
    u[0] = 1.0
    h = blk.lowpass2(wn, zeta, dt, u)
    w = np.array([0.1, 0.5, 1.0, 2.0, 0.9 * math.pi / (wn * dt)]) * wn  # rad/s
    k = np.arange(len(h))
    got = np.array([np.sum(h * np.exp(-1j * wk * dt * k)) for wk in w])
    _, want = signal.dfreqresp((b, a, dt), w=w * dt)
    blk.close(np.abs(got - want), 0.0, scale=np.max(np.abs(want)))
    # prewarp: the discrete response at wn is the continuous one, 1/(2 zeta) at -90 deg
    _, analog = signal.freqs([wn * wn], [1.0, 2 * zeta * wn, wn * wn], worN=[wn])
    blk.close(abs(got[2] - analog[0]), 0.0, scale=abs(analog[0]))
    assert abs(abs(analog[0]) - 1 / (2 * zeta)) < 1e-12


def test_prewarp_check_discriminates():
    """Plain (unwarped) bilinear misses |H(j wn)| by far more than the
    tolerance at the coarse case, so the prewarp assertion above has teeth."""
    wn, zeta, dt = 2 * math.pi * 20, 0.7, 1e-2
    num, den, _ = signal.cont2discrete(([wn * wn], [1, 2 * zeta * wn, wn * wn]), dt, method="bilinear")
    _, h = signal.dfreqresp((np.ravel(num), np.ravel(den), dt), w=[wn * dt])
    assert abs(abs(h[0]) - 1 / (2 * zeta)) > 0.05


def test_lowpass2_rejects_periods_near_nyquist(blk):
    ffi, lib = blk.ffi, blk.lib
    wn = 2 * math.pi * 20
    p = ffi.new("svsdp_lowpass2_params_t *", {"wn_radps": wn, "zeta": 0.7})
    s = ffi.new("svsdp_lowpass2_state_t *")
    assert lib.svsdp_lowpass2_init(p, s, 1.0) == lib.SVSDP_OK
    out = ffi.new("svsdp_lowpass2_outputs_t *")
    limit_dt = 0.95 * math.pi / wn  # wn dt / 2 = 0.95 pi / 2
    for dt, ok in [(0.99 * limit_dt, True), (1.01 * limit_dt, False), (0.0, False), (-1e-3, False)]:
        lib.svsdp_lowpass2_step(p, s, ffi.new("svsdp_lowpass2_inputs_t *", {"u": 5.0, "dt_s": dt}), out)
        assert (out.flags == 0) == ok
    assert out.y == s.y and math.isfinite(out.y)


def test_lowpass2_caches_coefficients_per_dt(blk):
    ffi, lib = blk.ffi, blk.lib
    p = ffi.new("svsdp_lowpass2_params_t *", {"wn_radps": 100.0, "zeta": 0.7})
    s = ffi.new("svsdp_lowpass2_state_t *")
    assert lib.svsdp_lowpass2_init(p, s, 0.0) == lib.SVSDP_OK
    out = ffi.new("svsdp_lowpass2_outputs_t *")
    seen = []
    for dt in [1e-3] * 3 + [2e-3] * 3:
        lib.svsdp_lowpass2_step(p, s, ffi.new("svsdp_lowpass2_inputs_t *", {"u": 1.0, "dt_s": dt}), out)
        seen.append((s.dt_s, s.c_yd, s.c_yu, s.c_du, s.c_dd))
    assert seen[0] == seen[1] == seen[2] and seen[3] == seen[4] == seen[5]
    assert seen[3][0] == blk.r(2e-3) and seen[3] != seen[0]


# ---- first-order low-pass -------------------------------------------------

@pytest.mark.parametrize("tau,dt", [(0.1, 1e-3), (0.02, 5e-3), (1e-3, 1e-2), (0.5, 1e-4)])
def test_lowpass1_matches_scipy_zoh(blk, tau, dt):
    tau, dt = blk.r(tau), blk.r(dt)
    sys = tuple(np.array([[v]]) for v in (-1 / tau, 1 / tau, 1.0, 0.0))
    ad, bd, _, _, _ = signal.cont2discrete(sys, dt, method="zoh")
    rng = np.random.default_rng(2)
    u = np.array([blk.r(x) for x in np.concatenate([np.ones(300), rng.uniform(-2, 2, 300)])])
    # the block returns the state at the end of the held interval: output
    # matrices (ad, bd) instead of (1, 0) advance dlsim by one sample
    _, want, _ = signal.dlsim((ad, bd, ad, bd, dt), u, x0=[0.5])
    blk.close(blk.lowpass1(tau, dt, u, initial=0.5), want.ravel())


def test_lowpass1_coefficient_keeps_precision_at_small_dt(blk):
    """alpha = 1 - exp(-dt/tau) with dt/tau = 1e-5: computed as -expm1, it
    keeps full relative precision (1 - expf would lose about 3e-3)."""
    tau, dt = blk.r(1.0), blk.r(1e-5)
    ffi, lib = blk.ffi, blk.lib
    p = ffi.new("svsdp_lowpass1_params_t *", {"tau_s": tau})
    s = ffi.new("svsdp_lowpass1_state_t *")
    assert lib.svsdp_lowpass1_init(p, s, 0.0) == lib.SVSDP_OK
    lib.svsdp_lowpass1_step(p, s, ffi.new("svsdp_lowpass1_inputs_t *", {"u": 1.0, "dt_s": dt}),
                            ffi.new("svsdp_lowpass1_outputs_t *"))
    assert s.dt_s == dt
    want = -math.expm1(-dt / tau)
    blk.close(s.alpha, want)
    blk.close(s.y, want)


def test_lowpass1_exact_across_dt_changes(blk):
    tau = blk.r(0.05)
    dts = np.array([blk.r(d) for d in np.repeat([1e-3, 3e-3, 5e-4], 100)])
    t = np.cumsum(dts)
    blk.close(blk.lowpass1(tau, dts, np.full(len(dts), 2.0)), 2.0 * -np.expm1(-t / tau), scale=2.0)


# ---- PI ---------------------------------------------------------------------

def test_pi_unsaturated_ramp_is_p_plus_sum(blk):
    """out_k = kp e_k + I0 + kp/ti sum_{j<k} e_j dt_j (forward Euler, each
    call's dt_s the length of the step it starts), with a jittering dt."""
    kp, ti, i0 = blk.r(2.5), blk.r(0.3), blk.r(1.0)
    rng = np.random.default_rng(3)
    n = 200
    e = np.array([blk.r(x) for x in 0.2 + 0.01 * np.arange(n)])
    dt = np.array([blk.r(x) for x in rng.uniform(5e-4, 2e-3, n)])
    pi = blk.pi(kp, ti, -1e3, 1e3, initial=i0)
    got = np.array([pi.step(e[k], dt[k]).out for k in range(n)])
    past = np.concatenate([[0.0], np.cumsum(e * dt)[:-1]])
    want = kp * e + i0 + kp / ti * past
    blk.close(got, want)


def test_pi_leaves_the_limit_when_the_error_changes_sign(blk):
    pi = blk.pi(2.0, 0.5, 0.0, 10.0, initial=5.0)
    for _ in range(5000):  # 5 s at the limit; an unclamped integral would reach 100
        out = pi.step(5.0, 1e-3)
        assert out.out == 10.0 and out.flags == blk.lib.SVSDP_FLAG_SATURATED
        assert pi.s.integral == 5.0  # conditional integration: frozen, not wound up to the limit
    out = pi.step(-0.01, 1e-3)
    assert out.out < 10.0 and out.flags == 0
    for _ in range(5000):
        out = pi.step(-5.0, 1e-3)
    assert out.out == 0.0
    assert pi.step(0.01, 1e-3).out > 0.0


def test_pi_shrinking_dynamic_limit(blk):
    pi = blk.pi(1.0, 0.2, 0.0, 10.0, initial=8.0)
    for _ in range(50):  # the feasibility bound falls below the integral
        out = pi.step(0.5, 1e-3, hi=3.0)
        assert out.out == 3.0 and out.flags == blk.lib.SVSDP_FLAG_SATURATED
    out = pi.step(-0.1, 1e-3, hi=3.0)
    assert 2.8 < out.out < 3.0


def test_pi_output_within_dynamic_limits(blk):
    rng = np.random.default_rng(4)
    out_min, out_max = -5.0, 5.0
    pi = blk.pi(3.0, 0.1, out_min, out_max)
    for _ in range(2000):
        e, lo, hi = (blk.r(x) for x in (rng.normal(0, 2), rng.uniform(-8, 6), rng.uniform(-6, 8)))
        out = pi.step(e, 1e-3, lo=lo, hi=hi)
        if lo > hi:  # crossed: their midpoint, then the static range wins
            lo = hi = blk.r(0.5 * (lo + hi))
        lo, hi = min(max(lo, out_min), out_max), min(max(hi, out_min), out_max)
        assert lo - 1e-6 <= out.out <= hi + 1e-6
        if out.flags & blk.lib.SVSDP_FLAG_SATURATED:
            assert out.out in (blk.r(lo), blk.r(hi))


def test_pi_tracking_and_bumpless_return(blk):
    kp, ti, dt = 4.0, 0.5, 1e-3
    pi = blk.pi(kp, ti, -100.0, 100.0)
    rng = np.random.default_rng(5)
    for _ in range(100):
        pi.step(rng.normal(), dt)
    for k in range(100):  # manual mode: follow a ramp while the error wanders
        e = blk.r(rng.normal())
        out = pi.step(e, dt, track=1, track_value=blk.r(20.0 + 0.1 * k))
        assert out.out == blk.r(20.0 + 0.1 * k)
    last = out.out
    first = pi.step(e, dt).out  # back to automatic at the same error
    blk.close(first, last, scale=abs(last))
    # with a new error the jump is the proportional part only
    pi.step(e, dt, track=1, track_value=last)
    e2 = blk.r(e + 0.5)
    blk.close(pi.step(e2, dt).out, last + kp * (e2 - e), scale=abs(last))


def test_pi_tracking_value_is_clamped(blk):
    pi = blk.pi(1.0, 1.0, 0.0, 10.0)
    out = pi.step(0.0, 1e-3, hi=6.0, track=1, track_value=50.0)
    assert out.out == 6.0 and out.flags == blk.lib.SVSDP_FLAG_SATURATED


# ---- non-finite inputs never reach an output ------------------------------

BAD = [math.nan, math.inf, -math.inf]


def test_pi_nonfinite_inputs_are_held(blk):
    rng = np.random.default_rng(6)
    pi = blk.pi(2.0, 0.4, -10.0, 10.0)
    invalid = blk.lib.SVSDP_FLAG_INPUT_INVALID
    for _ in range(3000):
        v = {"error": rng.normal(0, 3), "dt": rng.uniform(1e-4, 2e-3), "lo": rng.uniform(-12, 0),
             "hi": rng.uniform(0, 12), "track_value": rng.uniform(-12, 12)}
        for key in v:
            if rng.random() < 0.08:
                v[key] = BAD[rng.integers(3)]
        track = int(rng.random() < 0.2)
        before = (pi.s.out, pi.s.integral)
        out = pi.step(v["error"], v["dt"], v["lo"], v["hi"], track, v["track_value"])
        used = [v["error"], v["dt"], v["lo"], v["hi"]] + ([v["track_value"]] if track else [])
        bad = not all(map(math.isfinite, used))
        assert bool(out.flags & invalid) == bad
        assert all(map(math.isfinite, (out.out, out.p_part, out.i_part, pi.s.out, pi.s.integral)))
        if bad:
            assert out.out == before[0] and (pi.s.out, pi.s.integral) == before


@pytest.mark.parametrize("which", ["lowpass1", "lowpass2"])
def test_filters_nonfinite_inputs_are_held(blk, which):
    ffi, lib = blk.ffi, blk.lib
    params = {"lowpass1": {"tau_s": 0.01}, "lowpass2": {"wn_radps": 200.0, "zeta": 0.5}}[which]
    p = ffi.new(f"svsdp_{which}_params_t *", params)
    s = ffi.new(f"svsdp_{which}_state_t *")
    assert getattr(lib, f"svsdp_{which}_init")(p, s, 0.0) == lib.SVSDP_OK
    step = getattr(lib, f"svsdp_{which}_step")
    inp, out = ffi.new(f"svsdp_{which}_inputs_t *"), ffi.new(f"svsdp_{which}_outputs_t *")
    rng = np.random.default_rng(7)
    last = 0.0
    for _ in range(3000):
        inp.u = BAD[rng.integers(3)] if rng.random() < 0.1 else rng.normal()
        inp.dt_s = BAD[rng.integers(3)] if rng.random() < 0.1 else 1e-3
        step(p, s, inp, out)
        bad = not (math.isfinite(inp.u) and math.isfinite(inp.dt_s))
        assert bool(out.flags & lib.SVSDP_FLAG_INPUT_INVALID) == bad
        assert math.isfinite(out.y) and math.isfinite(s.y)
        if bad:
            assert out.y == last
        last = out.y
