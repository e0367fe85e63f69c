"""`svsdp sweep`: a Monte Carlo robustness sweep of a closed-loop scenario
on Dask (svsdp.sweep, docs/sweep.md)."""
from __future__ import annotations


def cmd_sweep(args) -> int:
    from ..sweep import report
    from ..sweep.run import run_sweep

    sweep = run_sweep(args.scenario, args.samples, args.seed, spread_yaml=args.spread, out=args.out,
                      scheduler=args.scheduler, workers=args.workers, plant_yaml=args.plant,
                      design_plant_yaml=args.design_plant, controller_yaml=args.controller, fmt=args.format,
                      worst=args.worst, progress=not args.quiet, chunk_size=args.chunk)
    report.print_summary(sweep.summary)
    return 0


def _positive(text: str) -> int:
    import argparse

    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text}")
    return value


def register(subparsers) -> None:
    """Add `sweep` to the `svsdp` subparsers (cli.build_parser)."""
    p = subparsers.add_parser("sweep", help="Monte Carlo sweep of a closed-loop scenario over a plant spread (Dask)")
    p.add_argument("scenario", help="closed-loop scenario name (configs/scenarios/NAME.yaml) or a YAML path")
    p.add_argument("--samples", type=_positive, required=True, help="number of samples")
    p.add_argument("--seed", type=int, required=True, help="seed of numpy.random.default_rng (all draws up front)")
    p.add_argument("--spread", metavar="FILE.yaml", help="spread file (default configs/spreads/machines.yaml)")
    p.add_argument("--out", metavar="DIR", help="output folder (default build/sweep/<scenario>-<seed>)")
    p.add_argument("--format", choices=("parquet", "csv"), default="parquet", help="the samples table's format")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask cluster: the scheduler's address (tcp://HOST:PORT) or its scheduler "
                        "file; default a LocalCluster on this machine")
    p.add_argument("--workers", type=_positive, help="LocalCluster worker processes (default: the CPU count)")
    p.add_argument("--chunk", type=_positive, default=10, help="samples per Dask task (default 10)")
    p.add_argument("--design-plant", metavar="FILE.yaml",
                   help="plant YAML the controller is designed on (default the nominal one, --plant)")
    p.add_argument("--controller", help="controller YAML (default configs/controller.yaml)")
    p.add_argument("--worst", type=int, default=5, help="the worst samples listed with their commands (default 5)")
    p.set_defaults(func=cmd_sweep)
