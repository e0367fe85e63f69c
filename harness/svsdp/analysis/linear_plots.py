"""Figures of the linear analysis: poles over the stroke, RGA numbers
(paper fig. 5) and the loop margins over the stroke."""
from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def poles_figure(path: str | pathlib.Path, sweep: dict) -> None:
    """(a) eigenvalues coloured by position, (b) hydraulic natural frequency."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5))
    xs = [row["x_m"] for row in sweep["positions"]]
    for row in sweep["positions"]:
        eig = np.array([complex(e["re"], e["im"]) for e in row["eigenvalues"]])
        points = ax.scatter(eig.real, eig.imag, c=np.full(len(eig), row["x_m"]), cmap="viridis", s=10,
                            vmin=min(xs), vmax=max(xs))
    fig.colorbar(points, ax=ax, label="x [m]")
    ax.set_xscale("symlog", linthresh=10.0)
    ax.set_xlabel("Re [1/s]")
    ax.set_ylabel("Im [rad/s]")
    ax.set_title(f"(a) plant poles over the stroke, p0 = {sweep['p0_Pa'] / 1e5:g} bar")
    bx.plot(xs, [row["hydraulic_natural_frequency_Hz"] for row in sweep["positions"]], "C0")
    bx.axvline(sweep["slowest_x_m"], color="k", ls="--", lw=0.8,
               label=f"slowest: x = {sweep['slowest_x_m']:.3f} m, {sweep['slowest_natural_frequency_Hz']:.1f} Hz")
    bx.set_xlabel("x [m]")
    bx.set_ylabel("hydraulic natural frequency [Hz]")
    bx.set_title("(b) hydraulic natural frequency")
    bx.legend(fontsize=8)
    for a in (ax, bx):
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def rga_figure(path: str | pathlib.Path, report: dict) -> None:
    """RGA number over frequency, original and compensated (fig. 5)."""
    w = report["w_radps"]
    fig, ax = plt.subplots(figsize=(8, 5))
    orig, comp = report["original"], report["compensated"]
    ax.semilogx(w, orig["rga_number"], "C3",
                label=f"original G: {', '.join(orig['outputs'])} from {', '.join(orig['inputs'])}")
    ax.semilogx(w, comp["rga_number"], "C0", label=r"compensated $W_2 G W_1$: x(QL), pH(QH)")
    ax.semilogx(w, comp["rga_number_anti_diagonal"], "C0--", label="compensated: x(QH), pH(QL)")
    ax.set_yscale("log")
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("RGA number")
    ax.set_title(f"RGA number at x = {report['x_m']:g} m, p0 = {report['p0_Pa'] / 1e5:g} bar")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def margins_figure(path: str | pathlib.Path, table: dict) -> None:
    """Phase and gain margins over the stroke, one line per loop and pressure."""
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    pressures = sorted({row["p0_Pa"] for row in table["loops"]})
    for loop, style in (("motion", "-"), ("level", "--"), ("force", ":")):
        for k, p0 in enumerate(pressures):
            rows = [r for r in table["loops"] if r["loop"] == loop and r["p0_Pa"] == p0]
            x = [r["x_m"] for r in rows]
            label = f"{loop}, {p0 / 1e5:g} bar"
            ax.plot(x, [r["pm_deg"] for r in rows], style, color=f"C{k}", marker="o", ms=3, label=label)
            bx.plot(x, [r["gm_dB"] for r in rows], style, color=f"C{k}", marker="o", ms=3, label=label)
    ax.set_ylabel("phase margin [deg]")
    bx.set_ylabel("gain margin [dB]")
    bx.set_xlabel("x [m]")
    ax.set_title(f"loop margins (broken at the controller outputs, delay {table['delay_s'] * 1e3:g} ms)")
    for a in (ax, bx):
        a.grid(True, alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
