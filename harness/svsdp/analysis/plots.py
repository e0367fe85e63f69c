"""Figures in the paper's style, built from one panel helper per quantity
(shared by the simulation plots and the reports of recorded runs)."""
from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def figure():
    """A 2 x 2 figure in the paper's layout."""
    return plt.subplots(2, 2, figsize=(11, 7), sharex=True)


def lines(ax, t, series, ylabel: str, title: str) -> None:
    """One panel: series is [(values, label, style)]; a legend when labelled."""
    for values, label, style in series:
        ax.plot(t, values, style, label=label)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if any(label for _v, label, _s in series):
        ax.legend(fontsize=8)


def position_panel(ax, t, x_ref_m, x_m, title="(a) position") -> None:
    lines(ax, t, [(x_ref_m * 1e3, r"$x_{ref}$", "k--"), (x_m * 1e3, "$x$", "C0")], "x [mm]", title)


def error_panel(ax, t, error_m, title="(b) tracking error (READY, TRACKING, HOLD)") -> None:
    lines(ax, t, [(error_m * 1e3, None, "C0")], "$e_x$ [mm]", title)


def pressure_panel(ax, t, pA_Pa, pB_Pa, title) -> None:
    lines(ax, t, [(pA_Pa / 1e5, "$p_A$", "C0"), (pB_Pa / 1e5, "$p_B$", "C1")], "pressure [bar]", title)


def valve_command_panel(ax, t, a, b, title="(a) valve commands") -> None:
    lines(ax, t, [(a * 100, "$x_{AV}$", "C0"), (b * 100, "$x_{BV}$", "C1")], "valve command [%]", title)


def load_flow_panel(ax, t, ql_m3ps, title="(c) load flow reference") -> None:
    lines(ax, t, [(ql_m3ps * 6e4, None, "C0")], "$Q_L$ [L/min]", title)


def velocity_label() -> str:
    return r"$\dot{x}$ [mm/s]"


def open_loop_figure(path: str | pathlib.Path, title: str, log: np.ndarray, inputs: np.ndarray) -> None:
    """Paper fig. 3 layout: (a) speed and valve commands, (b) pressures in
    bar, (c) position in mm, (d) velocity in mm/s."""
    t = log["t_s"]
    fig, axes = figure()
    ax = axes[0, 0]
    ax.plot(t, inputs["wm_ref_radps"], "k--", label=r"$\omega_{m,ref}$")
    ax.plot(t, log["wm_radps"], "C0", label=r"$\omega_m$")
    ax.set_ylabel("speed [rad/s]")
    right = ax.twinx()
    right.step(t, 100 * inputs["valve_a_cmd"], "C1", where="post", label=r"$x_{AV}$")
    right.step(t, 100 * inputs["valve_b_cmd"], "C2", where="post", label=r"$x_{BV}$")
    right.set_ylabel("valve command [%]")
    right.set_ylim(-5, 105)
    handles = ax.get_legend_handles_labels()[0] + right.get_legend_handles_labels()[0]
    ax.legend(handles, [h.get_label() for h in handles], loc="upper left", fontsize=8)
    ax.set_title("(a) input sequence")
    pressure_panel(axes[0, 1], t, log["pA_Pa"], log["pB_Pa"], "(b) chamber pressures")
    lines(axes[1, 0], t, [(log["x_m"] * 1e3, None, "C0")], "x [mm]", "(c) cylinder position")
    lines(axes[1, 1], t, [(log["xdot_mps"] * 1e3, None, "C0")], velocity_label(), "(d) cylinder velocity")
    finish(fig, axes, title, path)


def tracking_figure(path: str | pathlib.Path, title: str, log: np.ndarray, ctrl: np.ndarray) -> None:
    """Paper fig. 9 layout: (a) position and reference in mm, (b) tracking
    error in mm, (c) chamber pressures in bar, (d) valve flow references in
    L/min."""
    t = log["t_s"]
    fig, axes = figure()
    position_panel(axes[0, 0], t, ctrl["x_ref_m"], log["x_m"])
    # the error once the drive holds or tracks (READY, TRACKING, HOLD)
    enabled = (ctrl["state"] >= 2) & (ctrl["state"] <= 4)
    error_panel(axes[0, 1], t, np.where(enabled, ctrl["x_ref_m"] - log["x_m"], np.nan))
    pressure_panel(axes[1, 0], t, log["pA_Pa"], log["pB_Pa"], "(c) chamber pressures")
    lines(axes[1, 1], t, [(ctrl["q_av_ref_m3ps"] * 6e4, "$Q_{AV,ref}$", "C0"),
                          (ctrl["q_bv_ref_m3ps"] * 6e4, "$Q_{BV,ref}$", "C1")],
          "valve flow [L/min]", "(d) valve flow references")
    finish(fig, axes, title, path)


def level_figure(path: str | pathlib.Path, title: str, log: np.ndarray, ctrl: np.ndarray) -> None:
    """Paper fig. 7 layout: (a) valve commands in %, (b) pressures in bar,
    (c) load flow in L/min, (d) velocity in mm/s."""
    t = log["t_s"]
    fig, axes = figure()
    valve_command_panel(axes[0, 0], t, ctrl["valve_a_cmd"], ctrl["valve_b_cmd"])
    pressure_panel(axes[0, 1], t, log["pA_Pa"], log["pB_Pa"], "(b) chamber pressures")
    load_flow_panel(axes[1, 0], t, ctrl["ql_m3ps"])
    lines(axes[1, 1], t, [(log["xdot_mps"] * 1e3, None, "C0")], velocity_label(), "(d) cylinder velocity")
    finish(fig, axes, title, path)


def power_panel(ax, t, drives, title="(b) input and output power") -> None:
    """Paper fig. 10b: drives is [(label, power_in_W, power_out_W)], in kW."""
    series = []
    for i, (label, p_in, p_out) in enumerate(drives):
        series += [(p_in / 1e3, f"$W_i$ {label}", f"C{i}"), (p_out / 1e3, f"$W_O$ {label}", f"C{i}--")]
    lines(ax, t, series, "power [kW]", title)


def hold_power_panel(ax, t, electrical_W, pump_W, copper_W, window, title="(c) power during the hold") -> None:
    """Paper fig. 11: the estimated electrical input, the pump's mechanical
    power (eq. 32) and the motor's copper loss (eq. 31) over the hold."""
    inside = (t >= window[0]) & (t < window[1]) if window else np.ones_like(t, dtype=bool)
    lines(ax, t[inside], [(electrical_W[inside], "$P_{el}$ (input estimate)", "k"),
                          (pump_W[inside], "$P_{pump}$", "C0"), (copper_W[inside], "$P_{motor}$ (copper)", "C1"),
                          ((pump_W + copper_W)[inside], "$P_{pump} + P_{motor}$", "C2--")], "P [W]", title)


def line_pressure_panel(ax, t, p_chamber_Pa, p_line_Pa, side: str, title: str) -> None:
    """Paper fig. 14a/b: a chamber pressure and the manifold side of its
    load-hold valve, in bar."""
    lines(ax, t, [(p_chamber_Pa / 1e5, f"$p_{side}$", "C0"),
                  (p_line_Pa / 1e5, f"$p_{{L{side}}}$ (line)", "C1--")], "pressure [bar]", title)


def hold_valve_panel(ax, t, a, b, title="(d) load-hold valve openings") -> None:
    lines(ax, t, [(a * 100, "A", "C0"), (b * 100, "B", "C1")], "opening [%]", title)


def power_figure(path: str | pathlib.Path, title: str, t, x_ref_m, positions, drives) -> None:
    """Paper fig. 10: (a) the trajectory and each drive's position, (b) input
    and output power. positions: [(label, x_m)], drives as power_panel."""
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    lines(axes[0], t, [(x_ref_m * 1e3, r"$x_{ref}$", "k--")] +
          [(x * 1e3, f"$x$ {label}", f"C{i}") for i, (label, x) in enumerate(positions)],
          "x [mm]", "(a) trajectory and positions")
    power_panel(axes[1], t, drives)
    axes[1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def load_hold_figure(path: str | pathlib.Path, title: str, log: np.ndarray, ctrl: np.ndarray, window) -> None:
    """Paper figs. 14 and 11: (a), (b) chamber and line pressures, (c) the
    power during the hold, (d) the load-hold valve openings."""
    t = log["t_s"]
    fig, axes = figure()
    line_pressure_panel(axes[0, 0], t, log["pA_Pa"], log["p_line_a_Pa"], "A", "(a) A side pressures")
    line_pressure_panel(axes[0, 1], t, log["pB_Pa"], log["p_line_b_Pa"], "B", "(b) B side pressures")
    hold_power_panel(axes[1, 0], t, log["electrical_power_W"], log["pump_power_W"], log["copper_loss_W"], window)
    hold_valve_panel(axes[1, 1], t, log["hold_a_opening"], log["hold_b_opening"])
    finish(fig, axes, title, path)


def finish(fig, axes, title, path) -> None:
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
