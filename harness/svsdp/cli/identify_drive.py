"""`svsdp excite` and `svsdp identify drive`: excitation files and the
identification of the servo drive's speed loop (paper section 3).

`register(subparsers)` adds both commands to the `svsdp` parser (the object
`parser.add_subparsers()` returned). Each command honours `args.quiet` when the parser has it
(progress bars off); errors in the data or the request raise ValueError
subclasses, which the caller prints and turns into exit status 2."""
from __future__ import annotations

import argparse
import json
import pathlib

# Kept here so that building the parser does not import SciPy (svsdp.ident.drive
# does); the tests check that they equal svsdp.ident.drive's.
METHODS = ("arx", "armax")
DEFAULT_ORDERS = (2, 3, 2)


def _orders(text: str):
    from ..ident.drive import IdentificationError, parse_orders

    try:
        return parse_orders(text)
    except IdentificationError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _fraction(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.05 <= value <= 0.9:
        raise argparse.ArgumentTypeError(f"{value} outside 0.05 .. 0.9")
    return value


def cmd_excite(args) -> int:
    from ..ident import excite

    t, u, header = excite.generate(args.kind, args.duration, args.amplitude, dt_s=args.dt, seed=args.seed,
                                   f_min_hz=args.f_min, f_max_hz=args.f_max, offset=args.offset)
    excite.write_csv(args.out, t, u, header)
    lo, hi = header["band_Hz"]
    if header["kind"] == "prbs":
        content = (f"{header['bits']} bits, clock {header['clock_samples'] * args.dt * 1e3:g} ms, "
                   f"{header['lines']} lines every {header['line_spacing_Hz']:.4g} Hz up to {hi:.4g} Hz "
                   f"({'flat to Nyquist' if header['clock_samples'] == 1 else '-3 dB'}), "
                   f"{header['periods']:.2f} periods")
    elif header["kind"] == "multisine":
        content = (f"{header['lines']} lines every {header['line_spacing_Hz']:.4g} Hz over {lo:.4g} .. {hi:.4g} Hz, "
                   f"crest factor {header['crest_factor']:.2f}, {header['periods']:.2f} periods")
    else:
        content = f"logarithmic sweep {lo:.4g} .. {hi:.4g} Hz"
    print(f"{header['kind']}: {header['duration_s']:g} s at dt {args.dt * 1e3:g} ms ({header['samples']} samples), "
          f"amplitude {args.amplitude:g} around {args.offset:g}; {content} -> {args.out}")
    return 0


def cmd_identify_drive(args) -> int:
    from ..ident import drive as identify

    record = identify.load(args.input)
    report = identify.identify_drive(record, method=args.method, orders=args.orders, delay=args.delay,
                                     validation_fraction=args.validation, quiet=getattr(args, "quiet", False))
    pathlib.Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    if args.plot:
        identify.plot_validation(args.plot, record, report)
    d, r = report["discrete"], report["second_order"]
    o = d["orders"]
    orders = f"{o['na']},{o['nb']},{o['nc']}" if args.method == "armax" else f"{o['na']},{o['nb']}"
    print(f"drive: {args.method.upper()} orders {orders}, delay {d['delay_samples']} samples "
          f"({'given' if args.delay is not None else 'estimated'}), dt {d['dt_s'] * 1e3:g} ms, "
          f"{report['input']['samples']} samples from {report['input']['source']}")
    print(f"  z-domain model: validation fit {report['fit']['validation_nrmse_percent']:.2f} % "
          f"(NRMSE of the simulated output, last {100 * args.validation:g} %)")
    print(f"  second order: gain {r['gain']:.4f}, wn {r['wn_radps']:.2f} rad/s ({r['wn_Hz']:.2f} Hz), "
          f"zeta {r['zeta']:.4f}, delay {r['delay_s'] * 1e3:.3f} ms, validation fit "
          f"{r['fit']['validation_nrmse_percent']:.2f} %")
    for warning in report["warnings"]:
        print(f"  warning: {warning}")
    print(f"  JSON: {args.json}" + (f", plot: {args.plot}" if args.plot else ""))
    return 0


def _identify_targets(subparsers):
    """The subparsers of `identify` (targets drive, plant, ...): reused when
    another tool registered `identify` first, else created."""
    ident = subparsers.choices.get("identify")
    if ident is None:
        ident = subparsers.add_parser("identify", help="identify model parameters from a recorded run")
    else:
        for action in ident._actions:  # argparse keeps no public handle on a parser's subparsers
            if isinstance(action, argparse._SubParsersAction):
                return action
    return ident.add_subparsers(dest="target", metavar="TARGET", required=True)


def register(subparsers) -> None:
    """Add `excite` and `identify drive` to an argparse subparsers object
    (`identify` is created, or reused when already registered)."""
    from ..ident.excite import KINDS

    ex = subparsers.add_parser("excite", help="write an excitation signal (PRBS, multisine, chirp) as CSV",
                               description="Excitation for identifying the drive's speed loop; the CSV "
                                           "(t_s,u) states its frequency content in '#' header lines.")
    ex.add_argument("--kind", choices=KINDS, required=True)
    ex.add_argument("--duration", type=float, required=True, metavar="S", help="length [s]")
    ex.add_argument("--amplitude", type=float, required=True, metavar="A",
                    help="PRBS: +-A; multisine: peak; chirp: sine amplitude (rad/s for a speed reference)")
    ex.add_argument("--out", required=True, metavar="FILE.csv")
    ex.add_argument("--dt", type=float, default=1e-3, metavar="S",
                    help="sample time [s] (default 1 ms, the runtime's cycle)")
    ex.add_argument("--seed", type=int, default=1, help="PRBS start state / multisine phases (default 1)")
    ex.add_argument("--f-min", type=float, metavar="HZ",
                    help="lowest frequency: PRBS line spacing, multisine fundamental, chirp start (default 1 Hz)")
    ex.add_argument("--f-max", type=float, metavar="HZ",
                    help="highest frequency: PRBS -3 dB point (sets the clock), multisine top line, chirp end "
                         "(default 0.4 / dt)")
    ex.add_argument("--offset", type=float, default=0.0, help="constant added to the signal (default 0)")
    ex.set_defaults(func=cmd_excite)

    what = _identify_targets(subparsers)
    drive = what.add_parser("drive", help="the servo drive's closed speed loop: ARX/ARMAX and a second-order model",
                            description="Identify speed reference -> measured speed (paper section 3) from a CSV "
                                        "(t_s,u,y) or an MCAP log (/svsdp/telemetry, or /svsdp/inputs + "
                                        "/svsdp/plant).")
    drive.add_argument("--input", required=True, metavar="FILE.csv|FILE.mcap")
    drive.add_argument("--method", choices=METHODS, default="armax", help="default armax")
    drive.add_argument("--orders", type=_orders, default=DEFAULT_ORDERS, metavar="na,nb,nc",
                       help="polynomial orders (default %s; nc ignored by arx)" % ",".join(map(str, DEFAULT_ORDERS)))
    drive.add_argument("--delay", type=int, metavar="nk",
                       help="input delay in samples (default: estimated, least ARX residual over 0..10 ms, at least 5, at most 50 samples)")
    drive.add_argument("--validation", type=_fraction, default=0.3, metavar="FRACTION",
                       help="held-out last part of the record for the fit (default 0.3)")
    drive.add_argument("--json", required=True, metavar="FILE")
    drive.add_argument("--plot", metavar="FILE.png")
    drive.set_defaults(func=cmd_identify_drive)
