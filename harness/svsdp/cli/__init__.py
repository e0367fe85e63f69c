"""The `svsdp` command line."""
from __future__ import annotations

import argparse
import json
import pathlib
import sys

from .. import paths
from ..config import ConfigError


def _plant(args):
    from ..sim.plant import Plant
    return Plant.from_yaml(args.plant or paths.config_dir() / "plant.yaml")


def cmd_simulate(args) -> int:
    from ..config import parse_overrides
    from ..sim.run import run_scenario

    if args.drive == "vcd" and args.mcap:
        raise ConfigError("--mcap", args.mcap, "MCAP logs are written for --drive svsdp (the VCD has --summary, --plot)")
    run = run_scenario(args.scenario, parse_overrides(args.set), plant_yaml=args.plant,
                       controller_yaml=args.controller, real=args.real, progress=not args.quiet, drive=args.drive)
    sc, result, info = run.scenario, run.result, run.summary
    if args.summary:
        pathlib.Path(args.summary).write_text(json.dumps(info, indent=2) + "\n")
    hold_plot = None
    if args.drive == "vcd":
        _print_vcd(sc, info, args)
        return 1 if info["nan_detected"] else 0
    if args.mcap:
        from ..io.mcap_log import write_run
        write_run(args.mcap, sc.name, result["log"], inputs=result.get("inputs"), controller=result.get("controller"))
    if args.plot:
        from ..analysis import plots
        title = f"{sc.name}: {sc.description}"
        if sc.mode == "open-loop":
            plots.open_loop_figure(args.plot, title, result["log"], result["inputs"])
        elif sc.mode == "level-only":
            plots.level_figure(args.plot, title, result["log"], result["controller"])
        else:
            plots.tracking_figure(args.plot, title, result["log"], result["controller"])
            if info.get("hold_window_s"):   # the load-hold and power panels as well
                hold_plot = str(pathlib.Path(args.plot).with_name(pathlib.Path(args.plot).stem + "-hold.png"))
                plots.load_hold_figure(hold_plot, title, result["log"], result["controller"], info["hold_window_s"])
    print(f"{sc.name} ({sc.mode}): {info['sim_time_s']:.3f} s simulated in {info['wall_time_s']:.3f} s "
          f"({info['realtime_factor']:.0f}x real time, plant step {info['plant_step_s'] * 1e6:.0f} us)")
    print(f"  pA {info['min_pA_Pa'] / 1e5:.2f} .. {info['max_pA_Pa'] / 1e5:.2f} bar, "
          f"pB {info['min_pB_Pa'] / 1e5:.2f} .. {info['max_pB_Pa'] / 1e5:.2f} bar, "
          f"final x {info['final_x_m'] * 1e3:.1f} mm, NaN: {'yes' if info['nan_detected'] else 'no'}")
    if "max_abs_tracking_error_m" in info:
        print(f"  tracking error max {info['max_abs_tracking_error_m'] * 1e3:.3f} mm, "
              f"rms {info['rms_tracking_error_m'] * 1e3:.3f} mm; lowest chamber pressure while moving "
              f"{info['min_chamber_pressure_while_moving_Pa'] / 1e5:.1f} bar; final state {info['final_state']}"
              + (f", faults {info['faults']}" if info["faults"] else ""))
    if "min_lower_chamber_after_pset_Pa" in info and info["pset_first_reached_s"] is not None:
        print(f"  pset {info['pset_Pa'] / 1e5:.0f} bar first reached at {info['pset_first_reached_s']:.3f} s, "
              f"lower chamber after that >= {info['min_lower_chamber_after_pset_Pa'] / 1e5:.1f} bar")
    if "energy_in_J" in info:
        _print_energy(info)
    for flag, target in (("summary", args.summary), ("MCAP log", args.mcap), ("plot", args.plot),
                         ("load-hold plot", hold_plot)):
        if target:
            print(f"  {flag}: {target}")
    failed = info["nan_detected"] or info.get("final_state") == "FAULT"
    return 1 if failed else 0


def _print_energy(info: dict) -> None:
    print(f"  energy in {info['energy_in_J'] / 1e3:.2f} kJ, out {info['energy_out_J'] / 1e3:.2f} kJ "
          f"(efficiency {info['efficiency'] * 100:.1f} %)" +
          (f"; hold {info['hold_window_s'][0]:.2f}-{info['hold_window_s'][1]:.2f} s: "
           f"{info['hold_power_W']:.1f} W, drift {info['hold_drift_m'] * 1e3:.3f} mm"
           if info.get("hold_window_s") else ""))


def _print_vcd(sc, info: dict, args) -> None:
    print(f"{sc.name} (VCD baseline): {info['sim_time_s']:.3f} s simulated in {info['wall_time_s']:.3f} s")
    print(f"  tracking error max {info['max_abs_tracking_error_m'] * 1e3:.3f} mm, "
          f"rms {info['rms_tracking_error_m'] * 1e3:.3f} mm; final state {info['final_state']}")
    _print_energy(info)
    if args.plot:
        print("  --plot: use `svsdp analyze power` for the VCD against the SvSDP (paper fig. 10)")
    if args.summary:
        print(f"  summary: {args.summary}")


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

    from ..analysis.loops import margin_table

    plant, ctrl = _plant_and_controller(args)
    pressures = args.p0 or [4.0e5, 30.0e5, 100.0e5]
    table = margin_table(plant, ctrl, np.linspace(args.x_range[0], args.x_range[1], args.n), pressures,
                         args.delay, args.direction, progress=not args.quiet)
    _write_json(args.json, table)
    if args.plot:
        from ..analysis.linear_plots import margins_figure
        margins_figure(args.plot, table)
    for loop in ("motion", "level"):
        for p0 in pressures:
            rows = [r for r in table["loops"] if r["loop"] == loop and r["p0_Pa"] == p0]
            pm = min(rows, key=lambda r: r["pm_deg"])
            gm = min(rows, key=lambda r: r["gm_dB"])
            stable = "stable" if all(r["closed_loop_stable"] for r in rows) else "UNSTABLE somewhere"
            print(f"{loop:6s} {p0 / 1e5:5g} bar: min PM {pm['pm_deg']:5.1f} deg (x = {pm['x_m']:.2f} m), "
                  f"min GM {gm['gm_dB']:5.1f} dB (x = {gm['x_m']:.2f} m), {stable}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="svsdp", description=__doc__)
    parser.add_argument("--plant", help="plant parameter YAML (default configs/plant.yaml)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars (for scripts)")
    sub = parser.add_subparsers(dest="command", required=True)

    sim = sub.add_parser("simulate", help="run a scenario of configs/scenarios")
    sim.add_argument("scenario", help="scenario name (configs/scenarios/NAME.yaml) or a YAML path")
    sim.add_argument("--summary", metavar="FILE.json")
    sim.add_argument("--mcap", metavar="FILE.mcap")
    sim.add_argument("--plot", metavar="FILE.png")
    sim.add_argument("--set", action="append", metavar="DOC.KEY=VALUE",
                     help="override a config value, DOC = plant, controller or scenario "
                          "(e.g. controller.estimates.friction_scale=0.8); repeatable")
    sim.add_argument("--controller", help="controller YAML (default configs/controller.yaml)")
    sim.add_argument("--real", choices=("double", "float"), default="double",
                     help="the library build to run (svsdp_real)")
    sim.add_argument("--drive", choices=("svsdp", "vcd"), default="svsdp",
                     help="the SvSDP (default) or the valve-controlled baseline (configs/vcd.yaml)")
    sim.set_defaults(func=cmd_simulate)

    analyze = sub.add_parser("analyze", help="linear analysis")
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

    mar = tools.add_parser("margins", help="gain and phase margins of the motion and level loops")
    mar.add_argument("--p0", type=float, action="append", metavar="P_Pa",
                     help="linearisation pressure [Pa], repeatable (default 4, 30 and 100 bar)")
    mar.add_argument("--x-range", type=float, nargs=2, default=(0.05, 0.65), metavar=("MIN_m", "MAX_m"))
    mar.add_argument("--n", type=int, default=13, help="number of positions (default 13)")
    mar.add_argument("--delay", type=float, default=1.0e-3, metavar="S",
                     help="controller delay as a 2nd-order Pade approximant [s] (default 1 ms; 0: none)")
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
    # engineering tools, each registering its own subcommands
    from . import identify_drive, identify_plant, record
    identify_drive.register(sub)      # excite, identify drive (creates `identify`)
    identify_plant.register(sub)      # identify plant (adds to `identify`)
    record.register(sub)              # record, report
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, ValueError) as exc:
        print(f"svsdp: error: {exc}", file=sys.stderr)
        return 2
