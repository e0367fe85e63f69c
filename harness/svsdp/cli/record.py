"""The `svsdp record` and `svsdp report` subcommands (io/record.py, analysis/report.py)."""
from __future__ import annotations


def register(subparsers) -> None:
    """Add `record` and `report` to the `svsdp` subparsers (cli.build_parser)."""
    from ..analysis import report
    from ..io import record

    rec = subparsers.add_parser("record", help="record the runtime's DDS topics (and raw CAN frames) into MCAP")
    record.add_arguments(rec)
    rec.set_defaults(func=record.cmd_record)

    rep = subparsers.add_parser("report", help="figures in the paper's style and summary.json from an MCAP log")
    report.add_arguments(rep)
    rep.set_defaults(func=report.cmd_report)
