"""Figures in the paper's style."""
from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def open_loop_figure(path: str | pathlib.Path, title: str, log: np.ndarray, inputs: np.ndarray) -> None:
    """Paper fig. 3 layout: (a) speed and valve commands, (b) pressures in
    bar, (c) position in mm, (d) velocity in mm/s."""
    t = log["t_s"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    ax = axes[0, 0]
    ax.plot(t, inputs["wm_ref_radps"], "k--", label=r"$\omega_{m,ref}$")
    ax.plot(t, log["wm_radps"], "C0", label=r"$\omega_m$")
    ax.set_ylabel("speed [rad/s]")
    right = ax.twinx()
    right.step(t, 100 * inputs["valve_a_cmd"], "C1", where="post", label=r"$x_{AV}$")
    right.step(t, 100 * inputs["valve_b_cmd"], "C2", where="post", label=r"$x_{BV}$")
    right.set_ylabel("valve command [%]")
    right.set_ylim(-5, 105)
    lines = ax.get_legend_handles_labels()[0] + right.get_legend_handles_labels()[0]
    ax.legend(lines, [line.get_label() for line in lines], loc="upper left", fontsize=8)
    ax.set_title("(a) input sequence")
    ax = axes[0, 1]
    ax.plot(t, log["pA_Pa"] / 1e5, label="$p_A$")
    ax.plot(t, log["pB_Pa"] / 1e5, label="$p_B$")
    ax.set_ylabel("pressure [bar]")
    ax.legend(fontsize=8)
    ax.set_title("(b) chamber pressures")
    ax = axes[1, 0]
    ax.plot(t, log["x_m"] * 1e3)
    ax.set_ylabel("x [mm]")
    ax.set_title("(c) cylinder position")
    ax = axes[1, 1]
    ax.plot(t, log["xdot_mps"] * 1e3)
    ax.set_ylabel(r"$\dot{x}$ [mm/s]")
    ax.set_title("(d) cylinder velocity")
    _finish(fig, axes, title, path)


def tracking_figure(path: str | pathlib.Path, title: str, log: np.ndarray, ctrl: np.ndarray) -> None:
    """Paper fig. 9 layout: (a) position and reference in mm, (b) tracking
    error in mm, (c) chamber pressures in bar, (d) valve flow references in
    L/min."""
    t = log["t_s"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    axes[0, 0].plot(t, ctrl["x_ref_m"] * 1e3, "k--", label=r"$x_{ref}$")
    axes[0, 0].plot(t, log["x_m"] * 1e3, "C0", label="$x$")
    axes[0, 0].set_ylabel("x [mm]")
    axes[0, 0].legend(fontsize=8)
    axes[0, 0].set_title("(a) position")
    # the error once the drive holds or tracks (READY, TRACKING, HOLD)
    error = np.where((ctrl["state"] >= 2) & (ctrl["state"] <= 4), ctrl["x_ref_m"] - log["x_m"], np.nan)
    axes[0, 1].plot(t, error * 1e3)
    axes[0, 1].set_ylabel("$e_x$ [mm]")
    axes[0, 1].set_title("(b) tracking error (READY, TRACKING, HOLD)")
    axes[1, 0].plot(t, log["pA_Pa"] / 1e5, label="$p_A$")
    axes[1, 0].plot(t, log["pB_Pa"] / 1e5, label="$p_B$")
    axes[1, 0].set_ylabel("pressure [bar]")
    axes[1, 0].legend(fontsize=8)
    axes[1, 0].set_title("(c) chamber pressures")
    axes[1, 1].plot(t, ctrl["q_av_ref_m3ps"] * 6e4, label="$Q_{AV,ref}$")
    axes[1, 1].plot(t, ctrl["q_bv_ref_m3ps"] * 6e4, label="$Q_{BV,ref}$")
    axes[1, 1].set_ylabel("valve flow [L/min]")
    axes[1, 1].legend(fontsize=8)
    axes[1, 1].set_title("(d) valve flow references")
    _finish(fig, axes, title, path)


def level_figure(path: str | pathlib.Path, title: str, log: np.ndarray, ctrl: np.ndarray) -> None:
    """Paper fig. 7 layout: (a) valve commands in %, (b) pressures in bar,
    (c) load flow in L/min, (d) velocity in mm/s."""
    t = log["t_s"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    axes[0, 0].plot(t, ctrl["valve_a_cmd"] * 100, label="$x_{AV}$")
    axes[0, 0].plot(t, ctrl["valve_b_cmd"] * 100, label="$x_{BV}$")
    axes[0, 0].set_ylabel("valve command [%]")
    axes[0, 0].legend(fontsize=8)
    axes[0, 0].set_title("(a) valve commands")
    axes[0, 1].plot(t, log["pA_Pa"] / 1e5, label="$p_A$")
    axes[0, 1].plot(t, log["pB_Pa"] / 1e5, label="$p_B$")
    axes[0, 1].set_ylabel("pressure [bar]")
    axes[0, 1].legend(fontsize=8)
    axes[0, 1].set_title("(b) chamber pressures")
    axes[1, 0].plot(t, ctrl["ql_m3ps"] * 6e4)
    axes[1, 0].set_ylabel("$Q_L$ [L/min]")
    axes[1, 0].set_title("(c) load flow reference")
    axes[1, 1].plot(t, log["xdot_mps"] * 1e3)
    axes[1, 1].set_ylabel(r"$\dot{x}$ [mm/s]")
    axes[1, 1].set_title("(d) cylinder velocity")
    _finish(fig, axes, title, path)


def _finish(fig, axes, title, path) -> None:
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
