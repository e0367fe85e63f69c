"""Open-loop transfer functions and stability margins of the motion and the
level loop (paper eq. 23 and table II), with the controller's own gains.

The loop is

    [QL, QH] -> W1 -> plant (drive, valves, hydraulics, mechanics) -> [x, pA, pB]
             -> W2 -> [x, pL, pH] -> controllers -> delay -> [QL, QH]

linearised about rest at (x, p0) with the references held (x_ref, pH_ref,
pL_ff constant), so the controllers act on -x, -pL, -pH:

    motion:  QL = -(Ap Kp (1 + 1/(Ti s)) x + Kad(x) HP(s) pL)
             HP(s) = tau s/(tau s + 1) if the library's motion block has the
             high-pass (params.motion.pressure_lowpass), else HP = 1
    level:   QH = -(wc C_H(x) (1 + 1/(ti s)) LP2(s) pH),  C_H = VA (alpha + H)/beta_design

with Kad(x) from the C library's `svsdp_motion_schedule` and the gains of
`svsdp_design` (at pset = 30 bar, whatever p0 is: only the plant's beta moves
with p0). The pH reference is taken as an external input: the reference
generator's dependence on pL is a feed-forward branch that switches with the
sign of the load, and the decoupling makes pL independent of QH anyway.

The force loop (svsdp/force.h) replaces the motion controller while the
piston presses a workpiece: the plant gets the contact as a spring-damper
on the piston (m xddot = ... - k_c x - c_c xdot; k_c the analysis'
parameter, by default the stiffness the design assumed) and

    force:   QL = -(C_eff(x) wc (1 + 1/(ti s)) pL),  C_eff = C_L(x) + Ap^2/k_design

with C_L from `svsdp_motion_schedule`, the level loop closed as above.

A loop is broken at its controller's output (QL for the motion loop, QH for
the level loop) with the other loop closed; L(s) is minus the transfer from
the injected flow to the flow the controller returns (negative-feedback
convention of `control.stability_margins`). The sampled controller (1 ms
period, output held over the period) is approximated by a delay `delay_s` in
both controller outputs as a 2nd-order Pade approximant; the default 1 ms is
the hold's T/2 plus T/2 for I/O latency (the harness itself applies the
output at the measurement instant, 0.5 ms would model it alone). Filter
discretisation (Tustin, ZOH, forward-Euler integrals) is not modelled.
"""
from __future__ import annotations

import math

import control
import numpy as np

from . import linear
from ..sim.plant import Plant

DEFAULT_DELAY_S = 1.0e-3
PADE_ORDER = 2


def schedule(ctrl, geo: linear.Geometry) -> dict:
    """Kad and C_L from the C library, C_H as in svsdp_level_step."""
    g = ctrl.ffi.new("svsdp_w2_t *")
    ctrl.lib.svsdp_decoupler_w2(ctrl.ffi.addressof(ctrl.params, "decoupler"), geo.x_m, 0.0, 0.0, g)
    kad, cap = ctrl.ffi.new("svsdp_real *"), ctrl.ffi.new("svsdp_real *")
    ctrl.lib.svsdp_motion_schedule(ctrl.ffi.addressof(ctrl.params, "motion"),
                                   ctrl.ffi.addressof(ctrl.params, "decoupler"), g, kad, cap)
    c_h = g.volume_a_m3 * (g.alpha + g.h) / ctrl.params.level.bulk_modulus_Pa
    return {"kad_m3psPa": kad[0], "capacitance_l_m3pPa": cap[0], "capacitance_h_m3pPa": c_h}


def pressure_highpass_tau_s(ctrl) -> float:
    """tau of the high-pass on pL: the damping acts on pL less the static
    load estimate, which low-passes pL with tau_load (svsdp/motion.h)."""
    return float(ctrl.params.motion.load_time_constant_s)


def motion_controller(ctrl, geo: linear.Geometry) -> control.StateSpace:
    """[x, pL] -> QL (sign included: QL = -K [x, pL])."""
    mo = ctrl.params.motion
    s = control.tf("s")
    ap = ctrl.params.decoupler.area_a_m2
    kp, ti = mo.position_pi.kp, mo.position_pi.ti_s
    k_x = control.ss(-ap * kp * (1 + 1 / (ti * s)))
    tau = pressure_highpass_tau_s(ctrl)
    k_p = control.ss(-schedule(ctrl, geo)["kad_m3psPa"] * tau * s / (tau * s + 1))
    return control.ss(control.ss([], [], [], [[1.0, 1.0]]) * control.append(k_x, k_p),
                      inputs=["x_m", "pL"], outputs=["QL_c"], name="motion")


def level_controller(ctrl, geo: linear.Geometry) -> control.StateSpace:
    """pH -> QH (sign included)."""
    le = ctrl.params.level
    s = control.tf("s")
    wn, zeta = le.filter.wn_radps, le.filter.zeta
    lp2 = wn ** 2 / (s ** 2 + 2 * zeta * wn * s + wn ** 2)
    gain = le.crossover_radps * schedule(ctrl, geo)["capacitance_h_m3pPa"] * le.pi.kp
    return control.ss(-gain * (1 + 1 / (le.pi.ti_s * s)) * lp2, inputs=["pH"], outputs=["QH_c"], name="level")


def force_controller(ctrl, geo: linear.Geometry) -> control.StateSpace:
    """pL -> QL of the force loop (sign included; the setpoint held)."""
    fo = ctrl.params.force
    ap = ctrl.params.decoupler.area_a_m2
    c_eff = schedule(ctrl, geo)["capacitance_l_m3pPa"] + ap * ap / fo.contact_stiffness_Npm
    s = control.tf("s")
    k = control.ss(-c_eff * fo.crossover_radps * (1 + 1 / (fo.ti_s * s)))
    return control.ss(k, inputs=["pL"], outputs=["QL_c"], name="force")


def plant_in_contact(plant: Plant, x_m: float, p0_Pa: float, stiffness_Npm: float, damping_Nspm: float,
                     direction: int = 1) -> control.StateSpace:
    """The plant's linear model with the piston on a workpiece: the contact's
    spring and damper act on the piston's acceleration."""
    lin = plant.linearize(x_m, p0_Pa, direction)
    a = np.array(lin["A"], dtype=float)
    ix, iv = lin["states"].index("x_m"), lin["states"].index("xdot_mps")
    mass = plant.params["mechanics.moving_mass"]
    a[iv, ix] -= stiffness_Npm / mass
    a[iv, iv] -= damping_Nspm / mass
    return control.ss(a, lin["B"], lin["C"], lin["D"], inputs=linear.PLANT_INPUTS, outputs=linear.PLANT_OUTPUTS,
                      name="plant")


def contact_of(plant: Plant, ctrl, stiffness_Npm: float | None = None) -> tuple[float, float]:
    """(stiffness, damping) of the workpiece the force loop is analysed on:
    the given stiffness (default the design's contact stiffness) with the
    plant's contact damping ratio (none when the plant has no contact)."""
    k = float(ctrl.params.force.contact_stiffness_Npm) if stiffness_Npm is None else float(stiffness_Npm)
    k_plant, c_plant = plant.params.get("contact.stiffness", 0.0), plant.params.get("contact.damping", 0.0)
    zeta = c_plant / (2.0 * math.sqrt(k_plant * plant.params["mechanics.moving_mass"])) if k_plant > 0 else 0.0
    return k, 2.0 * zeta * math.sqrt(k * plant.params["mechanics.moving_mass"])


def _delay(name_in: str, name_out: str, delay_s: float) -> control.StateSpace:
    if delay_s > 0:
        num, den = control.pade(delay_s, PADE_ORDER)
        return control.ss(control.tf(num, den), inputs=[name_in], outputs=[name_out], name=f"delay_{name_in}")
    return control.ss([], [], [], [[1.0]], inputs=[name_in], outputs=[name_out], name=f"delay_{name_in}")


LOOPS = ("motion", "level", "force")


def open_loop(plant: Plant, ctrl, x_m: float, p0_Pa: float, loop: str, delay_s: float = DEFAULT_DELAY_S,
              direction: int = 1, other_closed: bool = True,
              contact_stiffness_Npm: float | None = None) -> control.StateSpace:
    """L(s) of the motion, level or force loop, broken at its controller
    output (QL for motion and force). The force loop's plant presses a
    workpiece (contact_of; contact_stiffness_Npm default: the design's)."""
    if loop not in LOOPS:
        raise ValueError(f"loop must be one of {', '.join(LOOPS)}, got {loop!r}")
    geo = linear.geometry(ctrl, x_m)
    w1 = control.ss([], [], [], linear.w1_matrix(ctrl, geo, direction), inputs=["QL", "QH"],
                    outputs=linear.PLANT_INPUTS, name="W1")
    w2 = control.ss([], [], [], linear.w2_matrix(geo), inputs=linear.PLANT_OUTPUTS, outputs=["x_m", "pL", "pH"],
                    name="W2")
    cut, other = ("QH", "QL") if loop == "level" else ("QL", "QH")
    if loop == "force":
        k_c, c_c = contact_of(plant, ctrl, contact_stiffness_Npm)
        plant_sys, ql_controller = plant_in_contact(plant, x_m, p0_Pa, k_c, c_c, direction), force_controller(ctrl, geo)
    else:
        plant_sys, ql_controller = linear.plant_ss(plant, x_m, p0_Pa, direction), motion_controller(ctrl, geo)
    # the broken loop returns into "<cut>_ret"; the other one closes onto its input name
    blocks = [plant_sys, w1, w2, ql_controller,
              level_controller(ctrl, geo), _delay(f"{cut}_c", f"{cut}_ret", delay_s),
              _delay(f"{other}_c", other if other_closed else f"{other}_ret", delay_s)]
    inputs = [cut] if other_closed else [cut, other]
    sys = control.interconnect(blocks, inplist=inputs, outlist=[f"{cut}_ret"], check_unused=False)
    return -(sys[0, 0] if not other_closed else sys)


def to_tf(sys: control.StateSpace) -> control.TransferFunction:
    """SISO transfer function of L(s), exactly cancelling pole/zero pairs
    removed (the modes W1 cannot reach, e.g. valve B's apart from H QAV)."""
    return control.minreal(control.ss2tf(sys), verbose=False)


def margins(loop_tf: control.TransferFunction) -> dict:
    """Gain and phase margins by control.stability_margins."""
    with np.errstate(over="ignore", invalid="ignore"):  # its high-order polynomials overflow far out
        gm, pm, sm, w180, wc, _wms = control.stability_margins(loop_tf)
    return {"pm_deg": float(pm), "gm_dB": float(20 * math.log10(gm)) if gm > 0 else -math.inf,
            "wc_radps": float(wc), "w180_radps": float(w180), "stability_margin": float(sm)}


def closed_loop_stable(loop: control.StateSpace) -> bool:
    """Poles of 1/(1 + L) all in the open left half plane."""
    cl = control.feedback(control.ss(loop), 1)
    return bool(np.all(np.real(cl.poles()) < 0))


def loop_report(plant: Plant, ctrl, x_m: float, p0_Pa: float, loop: str, delay_s: float = DEFAULT_DELAY_S,
                direction: int = 1, contact_stiffness_Npm: float | None = None) -> dict:
    """One row of the margins table (num/den in descending powers of s)."""
    sys = open_loop(plant, ctrl, x_m, p0_Pa, loop, delay_s, direction,
                    contact_stiffness_Npm=contact_stiffness_Npm)
    tf = to_tf(sys)
    return {"loop": loop, "x_m": float(x_m), "p0_Pa": float(p0_Pa),
            "num": [float(c) for c in np.atleast_1d(tf.num[0][0])],
            "den": [float(c) for c in np.atleast_1d(tf.den[0][0])],
            **margins(tf), "closed_loop_stable": closed_loop_stable(sys)}


def margin_table(plant: Plant, ctrl, positions_m, pressures_Pa, delay_s: float = DEFAULT_DELAY_S,
                 direction: int = 1, progress: bool = False, loops=("motion", "level"),
                 contact_stiffness_Npm: float | None = None) -> dict:
    """The loops (of LOOPS) at every (position, pressure); the force loop
    on the contact of contact_of. progress: a progress bar on stderr
    (svsdp.progress) when the table takes over a second."""
    from ..progress import progress as progress_bar

    points = [(round(float(x), 9), float(p), loop) for p in pressures_Pa for loop in loops for x in positions_m]
    rows = []
    with progress_bar(len(points), "margins", quiet=not progress, unit="point") as bar:
        for x, p, loop in points:
            rows.append(loop_report(plant, ctrl, x, p, loop, delay_s, direction, contact_stiffness_Npm))
            bar.update(1)
    table = {"delay_s": delay_s, "pade_order": PADE_ORDER, "direction": direction, "other_loop_closed": True,
             "loops": rows}
    if "force" in loops:
        table["contact_stiffness_Npm"], table["contact_damping_Nspm"] = contact_of(plant, ctrl,
                                                                                   contact_stiffness_Npm)
    return table
