"""Progress bars (tqdm) for the work that runs longer than a second.

    with progress(total=len(points), desc="margins", quiet=args.quiet) as bar:
        for point in points:
            ...
            bar.update(1)

The bar goes to stderr, so that what a command prints on stdout (and what a
script parses) stays as it was; it shows only once the work has taken
DELAY_S, so short runs print nothing, and it is cleared when done.
`quiet=True` (a command's `--quiet`) turns it off: tqdm's `disable`, whose
update() returns at once.
"""
from __future__ import annotations

import contextlib
import sys
from typing import Iterator

DELAY_S = 0.5


@contextlib.contextmanager
def progress(total: float, desc: str, quiet: bool = False, unit: str = "it") -> Iterator["tqdm"]:  # noqa: F821
    """A tqdm bar of `total` units; the object has update(n)."""
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit=unit, disable=quiet, delay=DELAY_S, leave=False, file=sys.stderr,
               dynamic_ncols=True)
    try:
        yield bar
    finally:
        bar.close()
