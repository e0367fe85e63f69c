"""cffi (API mode, out of line) build of the native modules.

Usage: python bindings/build_lib.py {double|float} OUTPUT_DIR ARCHIVE...
Builds `svsdp._lib_float` from every public header of lib/include/svsdp (in
#include order), or `svsdp._lib_double` from those plus the hosted layer's
(configuration, design, program, rollout) and the plant simulator's: the
double build is the one the harness simulates with. Linked against the
archives given (the library, and for double the hosted layer and the plant)."""
import pathlib
import re
import sys

import cffi

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from cdef import header_to_cdef  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
INCLUDE = ROOT / "lib" / "include"
HOSTED_INCLUDE = ROOT / "hosted" / "include"
PLANT_INCLUDE = ROOT / "harness" / "plant" / "include"
# the hosted and plant headers of the double build, each after those it uses
SIM_HEADERS = [HOSTED_INCLUDE / "svsdp_hosted" / name for name in
               ("config_key.h", "plant_params.h", "config.h", "design_model.h", "program.h")] + \
              [PLANT_INCLUDE / "svsdp_plant.h", PLANT_INCLUDE / "svsdp_vcd.h",
               HOSTED_INCLUDE / "svsdp_hosted" / "rollout.h"]
_INCLUDE_RE = re.compile(r'^#include\s+"svsdp/(\w+\.h)"', re.M)
_REAL_TYPEDEF = re.compile(r"^typedef (float|double) svsdp_real;\s*$", re.M)


def headers_in_include_order(include: pathlib.Path = INCLUDE) -> list[pathlib.Path]:
    """All public headers (of include/svsdp), each after the headers it includes."""
    folder = pathlib.Path(include) / "svsdp"
    deps = {h.name: set(_INCLUDE_RE.findall(h.read_text())) for h in folder.glob("*.h")}
    ordered, done = [], set()

    def visit(name, path=()):
        if name in done:
            return
        if name in path:
            raise SystemExit(f"include cycle: {' -> '.join(path + (name,))}")
        for dep in sorted(deps[name]):
            visit(dep, path + (name,))
        done.add(name)
        ordered.append(folder / name)

    for name in sorted(deps):
        visit(name)
    return ordered


def headers_for(real: str, include: pathlib.Path = INCLUDE) -> list[pathlib.Path]:
    """The library's headers, and for the double build the hosted layer's
    and the plant's (the native module the harness simulates with)."""
    return headers_in_include_order(include) + (SIM_HEADERS if real == "double" else [])


def cdef_for(real: str, include: pathlib.Path = INCLUDE) -> str:
    parts = [f"typedef {real} svsdp_real;"]
    for header in headers_for(real, include):
        parts.append(_REAL_TYPEDEF.sub("", header_to_cdef(header.read_text())))
    return "\n".join(parts)


def build(real: str, out_dir: str, archives: list[str]) -> None:
    ffi = cffi.FFI()
    ffi.cdef(cdef_for(real))
    includes = "\n".join(f'#include "{h.parent.name}/{h.name}"' if h.parent.name.startswith("svsdp")
                         else f'#include "{h.name}"' for h in headers_for(real))
    ffi.set_source(
        f"svsdp._lib_{real}",
        ("#define SVSDP_REAL_FLOAT\n" if real == "float" else "") + includes,
        include_dirs=[str(INCLUDE), str(HOSTED_INCLUDE), str(PLANT_INCLUDE)],
        extra_objects=[str(pathlib.Path(a).resolve()) for a in archives],
        libraries=["m"] + (["cyaml", "stdc++"] if real == "double" else []),
    )
    ffi.compile(tmpdir=out_dir, verbose=False)


if __name__ == "__main__":
    build(sys.argv[1], sys.argv[2], sys.argv[3:])
