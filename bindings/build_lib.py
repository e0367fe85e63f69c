"""cffi (API mode, out of line) build of the control library binding.

Usage: python bindings/build_lib.py {double|float} LIB_STATIC_ARCHIVE OUTPUT_DIR
Builds `svsdp._lib_double` or `svsdp._lib_float` from every public header of
lib/include/svsdp (in #include order), linked against that build's archive."""
import pathlib
import re
import sys

import cffi

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from cdef import header_to_cdef  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
INCLUDE = ROOT / "lib" / "include"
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


def cdef_for(real: str, include: pathlib.Path = INCLUDE) -> str:
    parts = [f"typedef {real} svsdp_real;"]
    for header in headers_in_include_order(include):
        parts.append(_REAL_TYPEDEF.sub("", header_to_cdef(header.read_text())))
    return "\n".join(parts)


def build(real: str, archive: str, out_dir: str) -> None:
    ffi = cffi.FFI()
    ffi.cdef(cdef_for(real))
    includes = "\n".join(f'#include "svsdp/{h.name}"' for h in headers_in_include_order())
    ffi.set_source(
        f"svsdp._lib_{real}",
        ("#define SVSDP_REAL_FLOAT\n" if real == "float" else "") + includes,
        include_dirs=[str(INCLUDE)],
        extra_objects=[str(pathlib.Path(archive).resolve())],
        libraries=["m"],
    )
    ffi.compile(tmpdir=out_dir, verbose=False)


if __name__ == "__main__":
    build(sys.argv[1], sys.argv[2], sys.argv[3])
