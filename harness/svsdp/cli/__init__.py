"""The `svsdp` command line."""
from __future__ import annotations

import argparse
import sys

from ..config import ConfigError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="svsdp", description=__doc__)
    parser.add_argument("--plant", help="plant parameter YAML (default configs/plant.yaml)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars (for scripts)")
    sub = parser.add_subparsers(dest="command", required=True)

    # one module per command group, each registering its own subcommands
    from . import analyze, identify_drive, identify_plant, record, simulate, sweep
    simulate.register(sub)            # simulate
    analyze.register(sub)             # analyze linearize, poles, rga, margins, power
    identify_drive.register(sub)      # excite, identify drive (creates `identify`)
    identify_plant.register(sub)      # identify plant (adds to `identify`)
    record.register(sub)              # record, report
    sweep.register(sub)               # sweep
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, ValueError) as exc:
        print(f"svsdp: error: {exc}", file=sys.stderr)
        return 2
