"""Linear analysis of the decoupled drive (paper sections 4 and 6): the
compensators W1 and W2 as matrices at an operating point, the plant's poles
over the stroke and the relative gain array (RGA) of the original and the
compensated system (paper fig. 5).

The geometry (alpha, H, VA, VB) comes from the C library's
`svsdp_decoupler_w2` with the controller's own decoupler parameters, so the
matrices here are the ones the controller applies.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import control
import numpy as np

from ..sim.plant import Plant, hydraulic_natural_frequency_Hz

PLANT_INPUTS = ["w_ref", "qav_ref", "qbv_ref"]
PLANT_OUTPUTS = ["x", "pA", "pB"]


@dataclass(frozen=True)
class Geometry:
    """Operating-point geometry of W2 (docs/control.md "Decoupling")."""
    x_m: float
    alpha: float
    h: float
    volume_a_m3: float
    volume_b_m3: float


def geometry(ctrl, x_m: float) -> Geometry:
    """alpha, H, VA, VB at x_m from the C library's W2."""
    g = ctrl.ffi.new("svsdp_w2_t *")
    ctrl.lib.svsdp_decoupler_w2(ctrl.ffi.addressof(ctrl.params, "decoupler"), x_m, 0.0, 0.0, g)
    return Geometry(g.x_m, g.alpha, g.h, g.volume_a_m3, g.volume_b_m3)


def lambda_delta(ctrl, geo: Geometry, direction: int = 1) -> tuple[float, float]:
    """Lambda = K12w + K3w/H and Delta = K12w - K3w/alpha for the direction
    (K12w = K1w + K2w with P2 connected, direction +1, else K1w)."""
    dec = ctrl.params.decoupler
    k12 = dec.p1_displacement_m3prad + (dec.p2_displacement_m3prad if direction > 0 else 0.0)
    k3 = dec.p3_displacement_m3prad
    return k12 + k3 / geo.h, k12 - k3 / geo.alpha


def forward_matrix(ctrl, geo: Geometry, direction: int = 1) -> np.ndarray:
    """[QL, QH, Q0] from [wm, QAV, QBV] (docs/control.md "Decoupling", paper eq. 18
    with the method-1 constraint Q0 = QAV - QBV/H)."""
    a, h = geo.alpha, geo.h
    lam, dlt = lambda_delta(ctrl, geo, direction)
    return np.array([[h / (a + h) * lam, -h / (a + h), 1.0 / (a + h)],
                     [(a + h) * dlt, -(a + h), -(a + h) / a],
                     [0.0, 1.0, -1.0 / h]])


def w1_matrix(ctrl, geo: Geometry, direction: int = 1) -> np.ndarray:
    """W1 (paper eq. 20, Q0 = 0): [wm, QAV, QBV] from [QL, QH]."""
    a, h = geo.alpha, geo.h
    lam, dlt = lambda_delta(ctrl, geo, direction)
    q_av = [a * dlt / (h * lam), -a / (a + h) ** 2]
    return np.array([[(a + h) / (h * lam), 0.0], q_av, [h * q_av[0], h * q_av[1]]])


def w2_matrix(geo: Geometry) -> np.ndarray:
    """W2 (paper eq. 17): [x, pL, pH] from [x, pA, pB]."""
    return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, -geo.alpha], [0.0, 1.0, geo.h]])


def plant_ss(plant: Plant, x_m: float, p0_Pa: float, direction: int = 1) -> control.StateSpace:
    """The plant's reduced linear model with named signals."""
    lin = plant.linearize(x_m, p0_Pa, direction)
    return control.ss(lin["A"], lin["B"], lin["C"], lin["D"], inputs=PLANT_INPUTS, outputs=PLANT_OUTPUTS,
                      name="plant")


# ---- poles over the stroke ---------------------------------------------------

def pole_sweep(plant: Plant, p0_Pa: float, n: int = 50, direction: int = 1, end_margin_m: float = 0.0) -> dict:
    """Eigenvalues and hydraulic natural frequency at n positions."""
    stroke = plant.params["cylinder.stroke"]
    rows = []
    for x in np.linspace(end_margin_m, stroke - end_margin_m, n):
        lin = plant.linearize(float(x), p0_Pa, direction)
        eig = np.linalg.eigvals(lin["A"])
        eig = eig[np.argsort(np.abs(eig))]
        rows.append({"x_m": round(float(x), 9), "hydraulic_natural_frequency_Hz": hydraulic_natural_frequency_Hz(lin["A"]),
                     "eigenvalues": [{"re": float(e.real), "im": float(e.imag)} for e in eig]})
    slowest = min(rows, key=lambda r: r["hydraulic_natural_frequency_Hz"])
    return {"p0_Pa": p0_Pa, "direction": direction, "positions": rows, "slowest_x_m": slowest["x_m"],
            "slowest_natural_frequency_Hz": slowest["hydraulic_natural_frequency_Hz"]}


# ---- relative gain array -----------------------------------------------------

def rga(g: np.ndarray) -> np.ndarray:
    """Relative gain array G .* inv(G)^T of a square (complex) matrix."""
    return g * np.linalg.inv(g).T


def rga_number(g: np.ndarray, pairing: np.ndarray | None = None) -> float:
    """sum |RGA(G) - P| for the pairing permutation P (default diagonal)."""
    pairing = np.eye(len(g)) if pairing is None else pairing
    return float(np.sum(np.abs(rga(g) - pairing)))


def frequency_response(sys: control.StateSpace, w_radps: np.ndarray) -> np.ndarray:
    """G(jw) as an array [frequency, output, input]."""
    resp = sys(1j * np.asarray(w_radps))
    return np.moveaxis(np.reshape(resp, (sys.noutputs, sys.ninputs, len(w_radps))), -1, 0)


ANTI_DIAGONAL = np.array([[0.0, 1.0], [1.0, 0.0]])
ORIGINAL_PAIRING = {"inputs": ["w_ref", "qav_ref"], "outputs": ["x", "pA"]}


def rga_sweep(plant: Plant, ctrl, x_m: float, p0_Pa: float, w_radps: np.ndarray, direction: int = 1) -> dict:
    """RGA numbers per frequency.

    original: G from [w_ref, QAV_ref] to [x, pA] with QBV_ref = 0, the plant
      as it is (motor moves the piston, valve A sets the pressure), diagonal
      pairing; every other 2x2 subsystem of the 3x3 G is listed as well.
      (Both valves moved together as QBV = H QAV do not reach x at all, so any
      such pairing is triangular and its RGA is I: the constraint is already
      half of the decoupling.)
    compensated: W2 G W1 from [QL, QH] to [x, pH], diagonal pairing
      x(QL), pH(QH) and the anti-diagonal x(QH), pH(QL) (both curves of fig. 5).
    """
    geo = geometry(ctrl, x_m)
    g = frequency_response(plant_ss(plant, x_m, p0_Pa, direction), w_radps)   # [f, 3 out, 3 in]
    w2 = w2_matrix(geo)[[0, 2]]                                               # rows x, pH
    gc = w2 @ g @ w1_matrix(ctrl, geo, direction)
    iu = [PLANT_INPUTS.index(s) for s in ORIGINAL_PAIRING["inputs"]]
    iy = [PLANT_OUTPUTS.index(s) for s in ORIGINAL_PAIRING["outputs"]]
    go = g[:, iy][:, :, iu]
    subsystems = []
    for ys, us in itertools.product(itertools.combinations(range(3), 2), repeat=2):
        numbers = [rga_number(gk[list(ys)][:, list(us)]) for gk in g]
        subsystems.append({"inputs": [PLANT_INPUTS[i] for i in us], "outputs": [PLANT_OUTPUTS[i] for i in ys],
                           "rga_number_min": min(numbers), "rga_number_max": max(numbers)})
    return {
        "x_m": x_m, "p0_Pa": p0_Pa, "direction": direction, "h": geo.h, "alpha": geo.alpha,
        "w_radps": [float(w) for w in w_radps],
        "original": {**ORIGINAL_PAIRING, "rga_number": [rga_number(gk) for gk in go]},
        "compensated": {"inputs": ["QL", "QH"], "outputs": ["x", "pH"],
                        "rga_number": [rga_number(gk) for gk in gc],
                        "rga_number_anti_diagonal": [rga_number(gk, ANTI_DIAGONAL) for gk in gc]},
        "original_subsystems": subsystems,
    }
