"""Linear analysis of the plant (paper section 4)."""
from __future__ import annotations

import numpy as np

from ..sim.plant import Plant, hydraulic_natural_frequency_Hz


def linearize_report(plant: Plant, x_m: float, p0_Pa: float, direction: int = 1) -> dict:
    """A, B, C, D at (x, p0) with eigenvalues and the hydraulic natural frequency."""
    lin = plant.linearize(x_m, p0_Pa, direction)
    eig = np.linalg.eigvals(lin["A"])
    eig = eig[np.argsort(np.abs(eig))]
    return {
        "x_m": x_m, "p0_Pa": p0_Pa, "direction": direction,
        "states": lin["states"], "inputs": lin["inputs"], "outputs": lin["outputs"],
        "A": lin["A"].tolist(), "B": lin["B"].tolist(), "C": lin["C"].tolist(), "D": lin["D"].tolist(),
        "eigenvalues": [{"re": float(e.real), "im": float(e.imag)} for e in eig],
        "beta_Pa": lin["beta_Pa"],
        "volume_a_m3": lin["volume_a_m3"], "volume_b_m3": lin["volume_b_m3"],
        "hydraulic_natural_frequency_Hz": hydraulic_natural_frequency_Hz(lin["A"]),
        "undamped_natural_frequency_Hz": lin["natural_frequency_Hz"],
    }
