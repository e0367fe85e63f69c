"""Independent reference model of the SvSDP hydraulic plant.

Written from docs/plant-model.md only (not from the C++ plant under
harness/), to check the C++ implementation in tests.  The ODE of the spec's
"Component laws", "Pressure dynamics", "Mechanics" and "Drive" sections is
integrated with scipy's stiff solvers instead of the plant's split
backward-Euler / RK4 scheme.

State order: x, v, pA, pB, pm2, yA, yA', yB, yB', w, a.
All pressures are gauge (p = p_abs - p_atm), SI units throughout.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
import yaml
from scipy.integrate import solve_ivp

STATE_NAMES = ("x", "v", "pA", "pB", "pm2", "yA", "yA_dot", "yB", "yB_dot", "w", "a")

# Per-state absolute tolerances (x m, v m/s, pressures Pa, spool 1 and 1/s,
# w rad/s, a rad/s^2).
DEFAULT_ATOL = (1e-9, 1e-8, 1.0, 1.0, 1.0, 1e-9, 1e-7, 1e-9, 1e-7, 1e-7, 1e-5)

FLOW_NAMES = ("q_p1", "q_p2", "q_p3", "q_cvap21", "q_cvt2", "q_acva", "q_acvb",
              "q_av", "q_bv", "q_rva", "q_rvb", "q_lab")


# --------------------------------------------------------------------------
# Parameters and scenarios
# --------------------------------------------------------------------------

def load_params(path) -> dict:
    """Flat dict 'section.key' -> float (list of floats for list values)."""
    with open(path) as f:
        doc = yaml.safe_load(f)
    out = {}

    def walk(node, prefix):
        for key, val in node.items():
            name = f"{prefix}.{key}" if prefix else str(key)
            if isinstance(val, dict) and "value" in val:
                v = val["value"]
                if isinstance(v, (list, tuple)):
                    out[name] = [float(e) for e in v]
                else:
                    out[name] = float(v)
            elif isinstance(val, dict):
                walk(val, name)
            # bare scalars without {value: ...} are not parameters; skip

    walk(doc, "")
    return out


def _make_table(points, interpolation):
    ts = [float(p[0]) for p in points]
    vs = [float(p[1]) for p in points]
    if any(b < a for a, b in zip(ts, ts[1:])):
        raise ValueError("table times must be non-decreasing")
    if interpolation == "step":
        def f(t):
            # value of the latest point at or before t (first value before it)
            i = bisect.bisect_right(ts, t) - 1
            return vs[i] if i >= 0 else vs[0]
    elif interpolation == "linear":
        def f(t):
            if t <= ts[0]:
                return vs[0]
            if t >= ts[-1]:
                return vs[-1]
            i = bisect.bisect_right(ts, t) - 1      # ts[i] <= t < ts[i+1]
            t0, t1 = ts[i], ts[i + 1]
            if t1 <= t0:
                return vs[i + 1]
            return vs[i] + (vs[i + 1] - vs[i]) * (t - t0) / (t1 - t0)
    else:
        raise ValueError(f"unknown interpolation {interpolation!r}")
    return f, ts


def scenario_inputs(path):
    """(u, info): u(t) -> (speed_ref, valve_a_cmd, valve_b_cmd, load_force)."""
    with open(path) as f:
        doc = yaml.safe_load(f)
    inputs = doc["inputs"]
    fns = []
    bps = set()
    for name in ("speed_ref", "valve_a_cmd", "valve_b_cmd", "load_force"):
        tab = inputs[name]
        fn, ts = _make_table(tab["points"], tab.get("interpolation", "linear"))
        fns.append(fn)
        bps.update(ts)
    f_w, f_a, f_b, f_l = fns

    def u(t):
        return (f_w(t), f_a(t), f_b(t), f_l(t))

    init = doc["initial"]
    info = {
        "name": doc.get("scenario"),
        "duration_s": float(doc["duration"]["value"]),
        "log_period_s": float(doc["log_period"]["value"]) if "log_period" in doc else None,
        "x0_m": float(init["position"]["value"]),
        "pA0_Pa": float(init["pressure_a"]["value"]),
        "pB0_Pa": float(init["pressure_b"]["value"]),
        "breakpoints": sorted(bps),
    }
    return u, info


# --------------------------------------------------------------------------
# Model
# --------------------------------------------------------------------------

def _make_model(P, u):
    """Return core(t, y) -> (dydt list, extras tuple), pure-float math."""
    D = P["cylinder.piston_diameter"]
    d = P["cylinder.rod_diameter"]
    L = P["cylinder.stroke"]
    VA0 = P["cylinder.dead_volume_a"]
    VB0 = P["cylinder.dead_volume_b"]
    KL = P["cylinder.leakage"]
    ks = P["cylinder.end_stop_stiffness"]
    cs = P["cylinder.end_stop_damping"]
    Ap = math.pi / 4.0 * D * D
    Ar = Ap - math.pi / 4.0 * d * d

    m = P["mechanics.moving_mass"]
    FC = P["mechanics.coulomb_friction"]
    FS = P["mechanics.stribeck_friction"]
    vS = P["mechanics.stribeck_velocity"]
    Bv = P["mechanics.viscous_friction"]
    kt = P["mechanics.friction_tanh_gain"]

    betaF = P["fluid.bulk_modulus_oil"]
    eps = P["fluid.air_fraction"]
    kappa = P["fluid.polytropic_index"]
    patm = P["fluid.atmospheric_pressure"]
    pT = P["fluid.tank_pressure"]
    pabs_min = P["fluid.min_absolute_pressure"]
    p_floor = pabs_min - patm                  # gauge floor
    air_r = (1.0 - eps) / eps
    inv_kappa = 1.0 / kappa
    inv_betaF = 1.0 / betaF

    K1w = P["pumps.p1_displacement"]
    K2w = P["pumps.p2_displacement"]
    K3w = P["pumps.p3_displacement"]
    K1p = P["pumps.p1_leakage"]
    K2p = P["pumps.p2_leakage"]
    K3p = P["pumps.p3_leakage"]
    Vm2 = P["pumps.manifold_volume_p2"]

    pcr = P["check_valves.cracking_pressure"]
    pop = P["check_valves.full_open_pressure"]
    Kcv = P["check_valves.flow_coefficient"]
    inv_dcv = 1.0 / (pop - pcr)

    prel = P["relief_valves.setting"]
    Krv = P["relief_valves.flow_gain"]

    Kv = P["valve.flow_coefficient"]
    table = [float(e) for e in P["valve.opening_at_command"]]
    if len(table) != 11:
        raise ValueError("valve.opening_at_command must have 11 points")
    wv = P["valve.natural_frequency"]
    zv = P["valve.damping"]
    dpt2 = P["valve.laminar_pressure"] ** 2
    wv2 = wv * wv
    c_v = 2.0 * zv * wv

    wmax = P["drive.speed_limit"]
    amax = P["drive.acceleration_limit"]
    wd = P["drive.natural_frequency"]
    zd = P["drive.damping"]
    J = P["drive.inertia"]
    Tmax = P["drive.torque_limit"]
    wd2 = wd * wd
    c_d = 2.0 * zd * wd
    Rw = P["drive.winding_resistance"]
    ktm = P["drive.torque_constant"]

    exp = math.exp
    tanh = math.tanh
    sqrt = math.sqrt

    def beta(p):
        pabs = p + patm
        if pabs < pabs_min:
            pabs = pabs_min
        return 1.0 / (inv_betaF
                      + 1.0 / ((air_r * (pabs / patm) ** inv_kappa + 1.0) * kappa * pabs))

    def qcv(dp):
        if dp <= pcr:
            return 0.0
        z = (dp - pcr) * inv_dcv
        s = 1.0 if z >= 1.0 else z * z * (3.0 - 2.0 * z)
        return Kcv * s * sqrt(dp)

    def opening(y):
        if y <= 0.0:
            yc = 0.0
        elif y >= 1.0:
            yc = 1.0
        else:
            yc = y
        s = yc * 10.0
        i = int(s)
        if i > 9:
            i = 9
        return table[i] + (table[i + 1] - table[i]) * (s - i)

    def core(t, y, uu=None):
        x, v, pA, pB, pm2, yA, yAd, yB, yBd, w, a = y
        if uu is None:
            uu = u(t)
        w_ref, uA, uB, Fext = uu
        # command clamps
        uA = 0.0 if uA < 0.0 else (1.0 if uA > 1.0 else uA)
        uB = 0.0 if uB < 0.0 else (1.0 if uB > 1.0 else uB)
        wcmd = -wmax if w_ref < -wmax else (wmax if w_ref > wmax else w_ref)

        dpA = pA - pT
        dpB = pB - pT
        dpm = pm2 - pT

        # pumps
        q_p1 = K1w * w - K1p * dpA            # into A
        q_p2 = K2w * w - K2p * dpm            # into m2
        q_p3 = K3w * w + K3p * dpB            # out of B
        # check valves
        q_cvap21 = qcv(pm2 - pA)
        q_cvt2 = qcv(pT - pm2)
        q_acva = qcv(pT - pA)
        q_acvb = qcv(pT - pB)
        # relief valves
        e = dpA - prel
        q_rva = Krv * e if e > 0.0 else 0.0
        e = dpB - prel
        q_rvb = Krv * e if e > 0.0 else 0.0
        # proportional valves
        aA = opening(yA)
        aB = opening(yB)
        q_av = Kv * aA * dpA / (dpA * dpA + dpt2) ** 0.25
        q_bv = Kv * aB * dpB / (dpB * dpB + dpt2) ** 0.25
        # cylinder leakage
        q_lab = KL * (pA - pB)

        VA = VA0 + x * Ap
        VB = VB0 + (L - x) * Ar
        dpA_dt = beta(pA) / VA * (q_p1 + q_cvap21 + q_acva - q_av - q_rva - q_lab - Ap * v)
        dpB_dt = beta(pB) / VB * (-q_p3 + q_acvb - q_bv - q_rvb + q_lab + Ar * v)
        dpm_dt = beta(pm2) / Vm2 * (q_p2 + q_cvt2 - q_cvap21)
        # vapour-pressure floor (should not be active on normal sequences)
        if pA <= p_floor and dpA_dt < 0.0:
            dpA_dt = 0.0
        if pB <= p_floor and dpB_dt < 0.0:
            dpB_dt = 0.0
        if pm2 <= p_floor and dpm_dt < 0.0:
            dpm_dt = 0.0

        # mechanics
        av = -v if v < 0.0 else v
        Ff = (FC + (FS - FC) * exp(-av / vS)) * tanh(kt * v) + Bv * v
        if x < 0.0:
            f = -ks * x - cs * v
            Fstop = f if f > 0.0 else 0.0
        elif x > L:
            f = ks * (x - L) + cs * v
            Fstop = -f if f > 0.0 else 0.0
        else:
            Fstop = 0.0
        dv = (pA * Ap - pB * Ar - Ff - Fext + Fstop) / m

        # valve spools
        yAdd = wv2 * (uA - yA) - c_v * yAd
        yBdd = wv2 * (uB - yB) - c_v * yBd

        # drive
        Tp = K1w * dpA + K2w * dpm - K3w * dpB
        a_hi = (Tmax - Tp) / J
        if amax < a_hi:
            a_hi = amax
        a_lo = (-Tmax - Tp) / J
        if -amax > a_lo:
            a_lo = -amax
        wdot = a
        if wdot < a_lo:
            wdot = a_lo
        if wdot > a_hi:
            wdot = a_hi
        da = wd2 * (wcmd - w) - c_d * a
        if (a >= a_hi and da > 0.0) or (a <= a_lo and da < 0.0):
            da = 0.0

        Tm = J * wdot + Tp                     # motor torque
        Pcu = 3.0 * Rw * (Tm / ktm) ** 2      # copper loss

        dydt = [v, dv, dpA_dt, dpB_dt, dpm_dt, yAd, yAdd, yBd, yBdd, wdot, da]
        extras = (q_p1, q_p2, q_p3, q_cvap21, q_cvt2, q_acva, q_acvb,
                  q_av, q_bv, q_rva, q_rvb, q_lab,
                  aA, aB, Tp, Tm, Pcu, wdot, Ff, Fstop, wcmd, uA, uB)
        return dydt, extras

    geom = {"Ap": Ap, "Ar": Ar}
    return core, geom


EXTRA_NAMES = FLOW_NAMES + ("aA", "aB", "T_p", "T_m", "P_cu", "wdot", "F_f", "F_stop",
                            "w_cmd", "uA_clamped", "uB_clamped")


def simulate(params, u, duration_s, x0_m, pA0_Pa, pB0_Pa, t_eval,
             breakpoints=(), rtol=1e-8, atol=None, method="Radau",
             return_sol=False) -> dict:
    """Integrate the plant from reset state (x0, pA0, pB0) over [0, duration].

    Reset state as in the spec: v = 0, pm2 = pT, spools at 0 with zero rate,
    w = a = 0.  ``u(t)`` returns (speed_ref rad/s, valve_a_cmd, valve_b_cmd,
    load_force N).  Integrates piecewise between the input breakpoints; inside
    a segment [t0, t1] the inputs are evaluated at t clipped to
    [t0, nextafter(t1, -inf)], so zero-order-hold inputs switch exactly at the
    breakpoint and are never smeared over a step.

    Default: Radau (5th order, L-stable), rtol 1e-8, atol DEFAULT_ATOL
    (pressures 1 Pa, x 1e-9 m, ...).  On fig3 this is within ~0.6 Pa /
    5e-10 m of a Radau rtol 1e-12, atol/1000 run and takes about 1 s.

    Returns arrays at t_eval: 't', the states (STATE_NAMES: 'x', 'v', 'pA',
    'pB', 'pm2', 'yA', 'yA_dot', 'yB', 'yB_dot', 'w', 'a'), flows
    (FLOW_NAMES, m^3/s, signs as in the spec), other algebraic quantities
    (EXTRA_NAMES: valve openings, pump torque T_p, motor torque T_m, copper
    loss P_cu, wdot, friction, end-stop force, clamped commands), plus
    'floor_hit' (a sampled absolute pressure at the vapour floor), 'stats'
    (solver counters), 'geometry' (Ap, Ar) and 'y_final'.
    """
    P = params
    if atol is None:
        atol = np.array(DEFAULT_ATOL, dtype=float)
    else:
        atol = np.broadcast_to(np.asarray(atol, dtype=float), (11,)).copy()
    t_eval = np.asarray(t_eval, dtype=float)
    if np.any(np.diff(t_eval) < 0):
        raise ValueError("t_eval must be sorted")
    if t_eval.size and (t_eval[0] < 0.0 or t_eval[-1] > duration_s):
        raise ValueError("t_eval outside [0, duration]")

    core_plain, geom = _make_model(P, u)

    pT = P["fluid.tank_pressure"]
    y0 = [x0_m, 0.0, pA0_Pa, pB0_Pa, pT, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

    edges = sorted({0.0, float(duration_s)}
                   | {float(b) for b in breakpoints if 0.0 < float(b) < duration_s})

    out_y = np.full((11, t_eval.size), np.nan)
    y = np.array(y0, dtype=float)
    stats = {"nfev": 0, "njev": 0, "nlu": 0, "segments": len(edges) - 1}
    assigned = np.zeros(t_eval.size, dtype=bool)
    for k in range(len(edges) - 1):
        t0, t1 = edges[k], edges[k + 1]
        t_in = np.nextafter(t1, -np.inf)  # inputs: left limit at segment end

        def rhs(t, yy, _t0=t0, _tin=t_in):
            tt = _tin if t > _tin else (_t0 if t < _t0 else t)
            return core_plain(tt, yy)[0]

        last = (k == len(edges) - 2)
        mask = (~assigned) & (t_eval >= t0) & ((t_eval <= t1) if last else (t_eval < t1))
        idx = np.nonzero(mask)[0]
        te = t_eval[idx]
        if te.size == 0 or te[-1] != t1:
            te = np.append(te, t1)          # always get the end state
        sol = solve_ivp(rhs, (t0, t1), y, method=method, t_eval=te,
                        rtol=rtol, atol=atol)
        if not sol.success or sol.t.size != te.size or sol.t[-1] != t1:
            raise RuntimeError(f"solve_ivp failed on [{t0}, {t1}]: {sol.message}")
        if idx.size:
            out_y[:, idx] = sol.y[:, :idx.size]
            assigned[idx] = True
        y = np.array(sol.y[:, -1], dtype=float)
        stats["nfev"] += sol.nfev
        stats["njev"] += sol.njev
        stats["nlu"] += sol.nlu

    res = {"t": t_eval.copy()}
    for i, name in enumerate(STATE_NAMES):
        res[name] = out_y[i].copy()

    # algebraic quantities at the samples (inputs as seen right at each t)
    ex = np.full((len(EXTRA_NAMES), t_eval.size), np.nan)
    for j, t in enumerate(t_eval):
        ex[:, j] = core_plain(float(t), [float(e) for e in out_y[:, j]])[1]
    for i, name in enumerate(EXTRA_NAMES):
        res[name] = ex[i]
    patm = P["fluid.atmospheric_pressure"]
    pmin = P["fluid.min_absolute_pressure"]
    res["floor_hit"] = bool(np.any(np.minimum(np.minimum(res["pA"], res["pB"]), res["pm2"])
                                   + patm <= pmin * (1 + 1e-9)))
    res["stats"] = stats
    res["geometry"] = geom
    res["y_final"] = y.copy()
    return res

