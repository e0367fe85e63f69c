"""`svsdp identify plant`: the command line of svsdp.ident.plant.

Wiring (cli.build_parser), by the convention shared with `identify drive`:

    identify = sub.add_parser("identify", help="identify model parameters from a recorded run")
    targets = identify.add_subparsers(dest="target", required=True)
    identify_plant.add_plant_parser(targets)

or `identify_plant.register(sub)`, which reuses an `identify` parser
already registered on `sub` (or makes one): call it AFTER identify_drive.register
(sub), which adds `identify` unconditionally (argparse refuses a second
`identify`). `--plant` and `--quiet` default to argparse.SUPPRESS, so the
top-level `svsdp --plant FILE` (and a top-level --quiet) apply when the
subcommand does not give them. The command's function is set as
`func`, as for the other subcommands; IdentificationError and ConfigError
are ValueErrors, which cli.main reports as `svsdp: error: ...` (exit 2).
"""
from __future__ import annotations

import argparse
import json
import pathlib


def add_plant_parser(identify_subparsers) -> argparse.ArgumentParser:
    """Add the `plant` target to the subparsers object of `identify`."""
    from ..ident.plant import DEFAULT_SIGNALS, SIGNALS

    p = identify_subparsers.add_parser(
        "plant", help="fit pump leakages, air fraction and friction to a recorded open-loop run",
        description="Fit the pump leakage coefficients, the air fraction and the viscous and Coulomb friction "
                    "of the plant simulator to an MCAP record (/svsdp/plant and /svsdp/inputs, as `svsdp "
                    "simulate SCENARIO --mcap FILE` writes it) by non-linear least squares; report estimates "
                    "with 95 % confidence intervals and write a plant YAML fragment. The informative open-loop "
                    "excitation is configs/scenarios/identify-plant.yaml.")
    p.add_argument("--input", required=True, metavar="FILE.mcap", help="the recorded run")
    p.add_argument("--json", required=True, metavar="FILE", help="the report: estimates, intervals, residuals, ...")
    p.add_argument("--fragment", metavar="FILE.yaml",
                   help="write the identified values as a plant YAML fragment (include: [FILE.yaml])")
    # SUPPRESS: not given here, a top-level `svsdp --plant` (or --quiet) stays
    # in effect instead of being reset by this parser's default
    p.add_argument("--plant", default=argparse.SUPPRESS, metavar="BASE.yaml",
                   help="plant YAML with the initial guesses and the fixed parameters "
                        "(default: svsdp --plant, else configs/plant.yaml)")
    p.add_argument("--leakage", choices=("separate", "common"), default="separate",
                   help="separate: the three pump leakages; common: one scale factor on the base's three "
                        "(for records that do not separate them, e.g. without retraction under pressure)")
    p.add_argument("--free", action="append", default=[], metavar="KEY",
                   help="fit this scalar plant parameter too (e.g. pumps.p1_displacement: a displacement error "
                        "would otherwise bias the leakages); repeatable")
    p.add_argument("--fixed-initial-state", action="store_true",
                   help="replay from the record's initial-state estimate instead of fitting x, pA, pB at the "
                        "start as nuisance parameters")
    p.add_argument("--signals", default=",".join(DEFAULT_SIGNALS),
                   help=f"fitted signals, comma separated, of {', '.join(SIGNALS)} (default %(default)s)")
    p.add_argument("--max-nfev", type=int, default=200, metavar="N",
                   help="simulations per least-squares pass (default %(default)s)")
    p.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS, help="print nothing but errors")
    p.set_defaults(func=cmd_identify_plant)
    return p


def identify_subparsers(subparsers):
    """The subparsers object of the `identify` command on `subparsers`,
    registering `identify` when it is not there yet."""
    parser = subparsers.choices.get("identify")
    if parser is None:
        parser = subparsers.add_parser("identify", help="identify model parameters from a recorded run")
    for action in parser._actions:   # argparse keeps no public handle on it
        if isinstance(action, argparse._SubParsersAction):
            return action
    return parser.add_subparsers(dest="target", metavar="TARGET", required=True)


def register(subparsers) -> argparse.ArgumentParser:
    """Add `identify plant` to the top-level subparsers of the svsdp CLI."""
    return add_plant_parser(identify_subparsers(subparsers))


def cmd_identify_plant(args) -> int:
    from .. import paths
    from ..ident.plant import fragment_text, identify, read_record, summary_lines
    from ..sim.plant import load_params

    base_path = pathlib.Path(getattr(args, "plant", None) or paths.config_dir() / "plant.yaml")
    quiet = bool(getattr(args, "quiet", False))
    signals = [s.strip() for s in args.signals.split(",") if s.strip()]
    base = load_params(base_path)
    record = read_record(args.input, signals)
    report = identify(record, base, leakage=args.leakage, signals=signals, extra=tuple(args.free),
                      fit_initial=not args.fixed_initial_state, max_nfev=args.max_nfev)
    report["base_plant"] = str(base_path)
    if args.fragment:
        pathlib.Path(args.fragment).write_text(fragment_text(report, base_path))
        report["fragment"] = str(args.fragment)
    pathlib.Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    if not quiet:
        print("\n".join(summary_lines(report)))
        for flag, target in (("report", args.json), ("fragment", args.fragment)):
            if target:
                print(f"  {flag}: {target}")
    return 0 if report["success"] else 1
