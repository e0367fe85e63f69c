"""`svsdp simulate`: a scenario on the plant (svsdp.sim.run), its summary,
MCAP log and plots."""
from __future__ import annotations

import json
import pathlib

from ..config import ConfigError


def cmd_simulate(args) -> int:
    from ..config import parse_overrides, parse_perturb
    from ..sim.run import run_scenario

    if args.drive == "vcd" and args.mcap:
        raise ConfigError("--mcap", args.mcap, "MCAP logs are written for --drive svsdp (the VCD has --summary, --plot)")
    run = run_scenario(args.scenario, parse_overrides(args.set), plant_yaml=args.plant,
                       controller_yaml=args.controller, real=args.real, progress=not args.quiet, drive=args.drive,
                       perturb=parse_perturb(args.perturb), design_plant_yaml=args.design_plant)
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
    if "force_control" in info:
        _print_force(info["force_control"])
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


def _print_force(fc: dict) -> None:
    for s in fc["switches"]:
        print(f"  force {s['setpoint_N'] / 1e3:.1f} kN at {s['t_s']:.3f} s (from {s['force_at_switch_N'] / 1e3:.2f} kN): "
              f"error {s['force_error_at_settle_fraction'] * 100:.2f} % {fc['settle_s']} s after, "
              f"overshoot {s['overshoot_fraction_of_step'] * 100:.2f} % of the step; steps at the switch: "
              f"x {s['max_position_step_m'] * 1e6:.2f} um, wm_ref {s['max_speed_command_step_radps']:.2f} rad/s")
    for s in fc["leaving"]:
        print(f"  {s['request']} at {s['t_s']:.3f} s: steps x {s['max_position_step_m'] * 1e6:.2f} um, "
              f"wm_ref {s['max_speed_command_step_radps']:.2f} rad/s"
              + ("; contact lost" if fc["contact_lost"] else ""))


def _print_vcd(sc, info: dict, args) -> None:
    print(f"{sc.name} (VCD baseline): {info['sim_time_s']:.3f} s simulated in {info['wall_time_s']:.3f} s")
    print(f"  tracking error max {info['max_abs_tracking_error_m'] * 1e3:.3f} mm, "
          f"rms {info['rms_tracking_error_m'] * 1e3:.3f} mm; final state {info['final_state']}")
    _print_energy(info)
    if args.plot:
        print("  --plot: use `svsdp analyze power` for the VCD against the SvSDP (paper fig. 10)")
    if args.summary:
        print(f"  summary: {args.summary}")


def register(subparsers) -> None:
    """Add `simulate` to the `svsdp` subparsers (cli.build_parser)."""
    sim = subparsers.add_parser("simulate", help="run a scenario of configs/scenarios")
    sim.add_argument("scenario", help="scenario name (configs/scenarios/NAME.yaml) or a YAML path")
    sim.add_argument("--summary", metavar="FILE.json")
    sim.add_argument("--mcap", metavar="FILE.mcap")
    sim.add_argument("--plot", metavar="FILE.png")
    sim.add_argument("--set", action="append", metavar="DOC.KEY=VALUE",
                     help="override a config value, DOC = plant, controller or scenario "
                          "(e.g. controller.estimates.friction_scale=0.8); repeatable")
    sim.add_argument("--perturb", action="append", metavar="KEY=VALUE",
                     help="simulate the plant with this configs/plant.yaml value but design the controller "
                          "without it (e.g. fluid.bulk_modulus_oil=6.1e8; --set plant.KEY changes both); "
                          "repeatable")
    sim.add_argument("--design-plant", metavar="FILE.yaml",
                     help="plant YAML the controller is designed on (default: the simulated one, --plant)")
    sim.add_argument("--controller", help="controller YAML (default configs/controller.yaml)")
    sim.add_argument("--real", choices=("double", "float"), default="double",
                     help="the library build to run (svsdp_real)")
    sim.add_argument("--drive", choices=("svsdp", "vcd"), default="svsdp",
                     help="the SvSDP (default) or the valve-controlled baseline (configs/vcd.yaml)")
    sim.set_defaults(func=cmd_simulate)
