"""The C99 control library through its cffi bindings (double and float builds)."""
from __future__ import annotations

import importlib

REALS = ("double", "float")


def load(real: str = "double"):
    """(ffi, lib) of the library built with svsdp_real = real."""
    if real not in REALS:
        raise ValueError(f"real must be one of {REALS}, got {real!r}")
    module = importlib.import_module(f"svsdp._lib_{real}")
    return module.ffi, module.lib
