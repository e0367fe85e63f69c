"""`python -m svsdp.cli`: the `svsdp` command."""
import sys

from . import main

sys.exit(main())
