"""cffi (API mode, out of line) build of the plant simulator binding.

Usage: python bindings/build_plant.py PLANT_STATIC_LIB OUTPUT_DIR
Builds the extension module `svsdp._plant_cffi` into OUTPUT_DIR, linked
statically against the plant library that the Makefile builds."""
import pathlib
import sys

import cffi

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from cdef import header_to_cdef  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
INCLUDE = ROOT / "harness" / "plant" / "include"


def build(static_lib: str, out_dir: str) -> None:
    ffi = cffi.FFI()
    for header in ("svsdp_plant.h", "svsdp_vcd.h"):   # the plant first: svsdp_vcd.h uses its types
        ffi.cdef(header_to_cdef((INCLUDE / header).read_text()))
    ffi.set_source(
        "svsdp._plant_cffi",
        '#include "svsdp_plant.h"\n#include "svsdp_vcd.h"',
        include_dirs=[str(INCLUDE)],
        extra_objects=[str(pathlib.Path(static_lib).resolve())],
        libraries=["stdc++", "m"],
    )
    ffi.compile(tmpdir=out_dir, verbose=False)


if __name__ == "__main__":
    build(sys.argv[1], sys.argv[2])
