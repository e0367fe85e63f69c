"""`svsdp analyze`: the linear analysis (linearize, poles, rga, margins) and
the energy comparison with the valve-controlled drive (power)."""
from __future__ import annotations

import json
import pathlib

from .. import paths
from ..config import ConfigError


def _plant(args):
    from ..sim.plant import Plant
    return Plant.from_yaml(args.plant or paths.config_dir() / "plant.yaml")


def cmd_linearize(args) -> int:
    from ..analysis.linearize import linearize_report

    report = linearize_report(_plant(args), args.x, args.p0, args.direction)
    text = json.dumps(report, indent=2) + "\n"
    if args.json:
        pathlib.Path(args.json).write_text(text)
    print(f"x = {args.x} m, p0 = {args.p0 / 1e5:g} bar: hydraulic natural frequency "
          f"{report['hydraulic_natural_frequency_Hz']:.2f} Hz, beta {report['beta_Pa'] / 1e6:.0f} MPa")
    return 0


def cmd_power(args) -> int:
    from ..config import parse_overrides
    from ..energy.power import compare, table

    rows, runs = compare(args.scenario, parse_overrides(args.set), args.concept or ["none", "pocv", "pvlh"],
                         plant_yaml=args.plant, controller_yaml=args.controller, progress=not args.quiet)
    print(table(rows))
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
        print(f"  comparison: {args.json}")
    if args.plot:
        from ..energy.power import figure
        figure(args.plot, runs)
        print(f"  plot: {args.plot}")
    return 0


def _plant_and_controller(args):
    from ..control import controller as controller_mod
    from ..config import parse_overrides
    from ..sim.plant import Plant, load_params

    overrides = parse_overrides(args.set)
    unknown = set(overrides) - {"plant", "controller"}
    if unknown:
        raise ConfigError("--set", sorted(unknown)[0], "the document must be plant or controller")
    params = load_params(pathlib.Path(args.plant or paths.config_dir() / "plant.yaml"), overrides.get("plant"))
    values = controller_mod.load_config(pathlib.Path(args.controller or paths.config_dir() / "controller.yaml"),
                                        overrides.get("controller"))
    return Plant(params), controller_mod.Controller(params, values)


def _write_json(path, report) -> None:
    if path:
        pathlib.Path(path).write_text(json.dumps(report, indent=2) + "\n")


def cmd_poles(args) -> int:
    from ..analysis.linear import pole_sweep

    sweep = pole_sweep(_plant(args), args.p0, args.n, args.direction)
    _write_json(args.json, sweep)
    if args.plot:
        from ..analysis.linear_plots import poles_figure
        poles_figure(args.plot, sweep)
    f = [row["hydraulic_natural_frequency_Hz"] for row in sweep["positions"]]
    print(f"p0 = {args.p0 / 1e5:g} bar, {args.n} positions: hydraulic natural frequency {min(f):.2f} .. "
          f"{max(f):.2f} Hz, slowest at x = {sweep['slowest_x_m']:.3f} m")
    return 0


def cmd_rga(args) -> int:
    import numpy as np

    from ..analysis.linear import rga_sweep

    plant, ctrl = _plant_and_controller(args)
    report = rga_sweep(plant, ctrl, args.x, args.p0, np.logspace(0, 3, args.n), args.direction)
    _write_json(args.json, report)
    if args.plot:
        from ..analysis.linear_plots import rga_figure
        rga_figure(args.plot, report)
    w = np.array(report["w_radps"])
    band = (w >= 1.0) & (w <= 100.0)
    for name in ("original", "compensated"):
        numbers = np.array(report[name]["rga_number"])
        print(f"{name:11s} RGA number {numbers.min():.3g} .. {numbers.max():.3g} over 1-1000 rad/s, "
              f"max {numbers[band].max():.3g} over 1-100 rad/s")
    return 0


def cmd_margins(args) -> int:
    import numpy as np

    from ..analysis.loops import LOOPS, margin_table

    plant, ctrl = _plant_and_controller(args)
    pressures = args.p0 or [4.0e5, 30.0e5, 100.0e5]
    table = margin_table(plant, ctrl, np.linspace(args.x_range[0], args.x_range[1], args.n), pressures,
                         args.delay, args.direction, progress=not args.quiet, loops=LOOPS,
                         contact_stiffness_Npm=args.contact_stiffness)
    _write_json(args.json, table)
    if args.plot:
        from ..analysis.linear_plots import margins_figure
        margins_figure(args.plot, table)
    print(f"force loop on a contact of {table['contact_stiffness_Npm']:.3g} N/m, "
          f"damping {table['contact_damping_Nspm']:.3g} N*s/m")
    for loop in LOOPS:
        for p0 in pressures:
            rows = [r for r in table["loops"] if r["loop"] == loop and r["p0_Pa"] == p0]
            pm = min(rows, key=lambda r: r["pm_deg"])
            gm = min(rows, key=lambda r: r["gm_dB"])
            stable = "stable" if all(r["closed_loop_stable"] for r in rows) else "UNSTABLE somewhere"
            print(f"{loop:6s} {p0 / 1e5:5g} bar: min PM {pm['pm_deg']:5.1f} deg (x = {pm['x_m']:.2f} m), "
                  f"min GM {gm['gm_dB']:5.1f} dB (x = {gm['x_m']:.2f} m), {stable}")
    return 0


def register(subparsers) -> None:
    """Add `analyze` and its tools to the `svsdp` subparsers (cli.build_parser)."""
    analyze = subparsers.add_parser("analyze", help="linear analysis")
    tools = analyze.add_subparsers(dest="tool", required=True)
    lin = tools.add_parser("linearize", help="A, B, C, D at an operating point")
    lin.add_argument("--x", type=float, required=True, metavar="X_m", help="piston position [m]")
    lin.add_argument("--p0", type=float, required=True, metavar="P_Pa", help="chamber pressures [Pa, gauge]")
    lin.add_argument("--direction", type=int, choices=(1, -1), default=1,
                     help="+1: P2 connected (w >= 0), -1: P2 idling")
    lin.add_argument("--json", metavar="FILE")
    lin.set_defaults(func=cmd_linearize)

    def common(p, controller=True):
        p.add_argument("--direction", type=int, choices=(1, -1), default=1,
                       help="+1: P2 connected (w >= 0), -1: P2 idling")
        p.add_argument("--json", metavar="FILE")
        p.add_argument("--plot", metavar="FILE.png")
        if controller:
            p.add_argument("--controller", help="controller YAML (default configs/controller.yaml)")
            p.add_argument("--set", action="append", metavar="DOC.KEY=VALUE",
                           help="override a config value, DOC = plant or controller; repeatable")

    poles = tools.add_parser("poles", help="plant poles and hydraulic natural frequency over the stroke")
    poles.add_argument("--p0", type=float, default=30.0e5, metavar="P_Pa", help="chamber pressures [Pa]")
    poles.add_argument("--n", type=int, default=50, help="number of positions (default 50)")
    common(poles, controller=False)
    poles.set_defaults(func=cmd_poles)

    rga = tools.add_parser("rga", help="RGA number of the original and the compensated system (fig. 5)")
    rga.add_argument("--x", type=float, default=0.35, metavar="X_m", help="piston position [m] (default 0.35)")
    rga.add_argument("--p0", type=float, default=30.0e5, metavar="P_Pa", help="chamber pressures [Pa]")
    rga.add_argument("--n", type=int, default=301, help="frequencies over 1-1000 rad/s (default 301)")
    common(rga)
    rga.set_defaults(func=cmd_rga)

    mar = tools.add_parser("margins", help="gain and phase margins of the motion, level and force loops")
    mar.add_argument("--p0", type=float, action="append", metavar="P_Pa",
                     help="linearisation pressure [Pa], repeatable (default 4, 30 and 100 bar)")
    mar.add_argument("--x-range", type=float, nargs=2, default=(0.05, 0.65), metavar=("MIN_m", "MAX_m"))
    mar.add_argument("--n", type=int, default=13, help="number of positions (default 13)")
    mar.add_argument("--delay", type=float, default=1.0e-3, metavar="S",
                     help="controller delay as a 2nd-order Pade approximant [s] (default 1 ms; 0: none)")
    mar.add_argument("--contact-stiffness", type=float, default=None, metavar="N_per_m",
                     help="the workpiece the force loop presses (default: controller.yaml force.contact_stiffness)")
    common(mar)
    mar.set_defaults(func=cmd_margins)

    power = tools.add_parser("power", help="SvSDP against the valve-controlled drive on a scenario (fig. 10)")
    power.add_argument("scenario", nargs="?", default="fig10-power", help="scenario (default fig10-power)")
    power.add_argument("--concept", action="append", choices=("none", "pocv", "pvlh"),
                       help="SvSDP load-hold concept(s) to compare, repeatable (default: all three)")
    power.add_argument("--json", metavar="FILE")
    power.add_argument("--plot", metavar="FILE.png")
    power.add_argument("--controller", help="controller YAML (default configs/controller.yaml)")
    power.add_argument("--set", action="append", metavar="DOC.KEY=VALUE",
                       help="override a config value, DOC = plant, controller, scenario or vcd; repeatable")
    power.set_defaults(func=cmd_power)
