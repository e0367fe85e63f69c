"""The control library's ABI, read from its public headers (lib/include/svsdp).

Usage:
  python bindings/abi.py layout --out DIR --host-cc CC [--host-flags=FLAGS]
                                --arm-cc ARM_CC --arm-flags=FLAGS [--include DIR]
      Compares the layout of every public struct between the Cortex-M4F and
      the x86-64 host build: sizeof and alignment of each struct, offset and
      size of each field. Exit 1 with the differences (and any enum, pointer
      or bit-field in a public struct, see svsdp/types.h) listed.
  python bindings/abi.py fields OUT_HEADER [--include DIR]
      Writes a C header with the field table of every public struct (name,
      offset, size, element count, kind) for the C unit tests.
  python bindings/abi.py cxx --out DIR --cxx CXX --archive LIB.a [--include DIR]
      Compiles a C++ program that includes every header and takes the
      address of every function the library archive exports, links it
      against the archive and runs it: the headers declare them all, with C
      linkage (extern "C").

The structs and their fields come from the headers through cffi's parser
(bindings/build_lib.py feeds it the headers in include order), so a new
struct or field is checked without editing a list. The numbers come from the
compilers themselves: a generated C file puts sizeof/_Alignof/offsetof of
every struct and field into a uint32_t array in a section of its own
(.svsdp_abi); the file is compiled to an object for each target and the
array is read back from the object's ELF section (nothing is run on the
target). The array starts with a magic number and its length, which are
checked (and tell the byte order)."""
from __future__ import annotations

import argparse
import dataclasses
import pathlib
import shlex
import struct
import subprocess
import sys

import cffi

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from build_lib import INCLUDE, cdef_for, headers_in_include_order  # noqa: E402

MAGIC = 0x53564142  # "SVAB"
SECTION = ".svsdp_abi"

# field kinds of the generated C tables (svsdp_fields.h)
REAL, INTEGER, ENUM, POINTER, STRUCT, OTHER = "REAL", "INT", "ENUM", "POINTER", "STRUCT", "OTHER"


@dataclasses.dataclass
class Field:
    name: str
    kind: str          # of the element for arrays
    ctype: str         # as cffi spells it
    count: int         # elements: 1 for a scalar
    bitfield: bool


@dataclasses.dataclass
class Struct:
    name: str          # as written in C: a typedef name or "struct tag"
    fields: list[Field]


def _kind(t) -> str:
    if t.kind == "primitive":
        if t.cname in ("float", "double", "long double"):
            return REAL
        return INTEGER if t.cname != "char" else OTHER
    if t.kind == "enum":
        return ENUM
    if t.kind in ("pointer", "function"):
        return POINTER
    if t.kind in ("struct", "union"):
        return STRUCT
    return OTHER


def public_structs(include: pathlib.Path = INCLUDE) -> list[Struct]:
    """Every struct the public headers declare, with its fields in order."""
    ffi = cffi.FFI()
    ffi.cdef(cdef_for("float", include))
    typedefs, tags, unions = ffi.list_types()
    names = [n for n in typedefs if ffi.typeof(n).kind == "struct"]
    names += [f"struct {n}" for n in tags] + [f"union {n}" for n in unions]
    out = []
    for name in sorted(names):
        fields = []
        for fname, f in ffi.typeof(name).fields:
            t, count = f.type, 1
            while t.kind == "array":
                count *= t.length
                t = t.item
            fields.append(Field(fname, _kind(t), f.type.cname, count, f.bitsize >= 0))
        out.append(Struct(name, fields))
    return out


def _includes(include: pathlib.Path) -> str:
    return "\n".join(f'#include "svsdp/{h.name}"' for h in headers_in_include_order(include))


def rules(structs: list[Struct]) -> list[str]:
    """The fields svsdp/types.h keeps out of public structs."""
    problems = []
    for s in structs:
        for f in s.fields:
            where = f"{s.name}.{f.name}"
            if f.kind == ENUM:
                problems.append(f"{where}: enum-typed field ({f.ctype}); its size is the compiler's "
                                "(1 byte with arm-none-eabi-gcc, 4 on x86): hold the value in an int32_t")
            elif f.kind == POINTER:
                problems.append(f"{where}: pointer field ({f.ctype}); 4 bytes on the Cortex-M4F, 8 on "
                                "x86-64: keep pointers out of public structs")
            if f.bitfield:
                problems.append(f"{where}: bit-field; their layout is the compiler's: use a whole integer")
    return problems


# ---- layout: generated C, compiled per target, read back from the object ----

def _entries(structs: list[Struct]) -> list[tuple[str, str, str]]:
    """(what, struct, field) of each number in the array, in order."""
    rows = []
    for s in structs:
        rows += [("sizeof", s.name, ""), ("alignof", s.name, "")]
        for f in s.fields:
            if not f.bitfield:   # offsetof/sizeof of a bit-field is not C
                rows += [("offset", s.name, f.name), ("size", s.name, f.name)]
    return rows


def layout_source(structs: list[Struct], include: pathlib.Path) -> str:
    rows = _entries(structs)
    values = []
    for what, sname, fname in rows:
        if what == "sizeof":
            values.append(f"    (uint32_t)sizeof({sname}),")
        elif what == "alignof":
            values.append(f"    (uint32_t)_Alignof({sname}),")
        elif what == "offset":
            values.append(f"    (uint32_t)offsetof({sname}, {fname}),")
        else:
            values.append(f"    (uint32_t)sizeof((({sname} *)0)->{fname}),")
    return "\n".join([
        "/* Generated by bindings/abi.py: the layout of every public struct. */",
        "#include <stddef.h>",
        "#include <stdint.h>",
        _includes(include),
        "",
        f'__attribute__((section("{SECTION}"))) const uint32_t svsdp_abi_layout[] = {{',
        f"    0x{MAGIC:08X}u, {len(rows)}u,",
        *values,
        "};",
        "",
    ])


def elf_section(path: pathlib.Path, name: str) -> tuple[bytes, str]:
    """The contents of section `name` of an ELF object and its byte order ('<' or '>')."""
    data = path.read_bytes()
    if data[:4] != b"\x7fELF":
        raise ValueError(f"{path}: not an ELF file")
    wide, order = data[4] == 2, "<" if data[5] == 1 else ">"
    if wide:
        shoff, = struct.unpack_from(order + "Q", data, 0x28)
        shentsize, shnum, shstrndx = struct.unpack_from(order + "HHH", data, 0x3A)
    else:
        shoff, = struct.unpack_from(order + "I", data, 0x20)
        shentsize, shnum, shstrndx = struct.unpack_from(order + "HHH", data, 0x2E)

    def header(i):  # (name offset, file offset, size)
        base = shoff + i * shentsize
        if wide:
            nm, = struct.unpack_from(order + "I", data, base)
            off, size = struct.unpack_from(order + "QQ", data, base + 0x18)
        else:
            nm, = struct.unpack_from(order + "I", data, base)
            off, size = struct.unpack_from(order + "II", data, base + 0x10)
        return nm, off, size

    _, stroff, _ = header(shstrndx)
    for i in range(shnum):
        nm, off, size = header(i)
        end = data.index(b"\0", stroff + nm)
        if data[stroff + nm:end].decode() == name:
            return data[off:off + size], order
    raise ValueError(f"{path}: no section {name}")


def read_layout(obj: pathlib.Path, count: int) -> list[int]:
    raw, order = elf_section(obj, SECTION)
    words = struct.unpack(f"{order}{len(raw) // 4}I", raw[:len(raw) // 4 * 4])
    if len(words) < 2 or words[0] != MAGIC or words[1] != count or len(words) != count + 2:
        raise ValueError(f"{obj}: {SECTION} is not the expected table of {count} numbers")
    return list(words[2:])


def compile_layout(cc: list[str], source: pathlib.Path, obj: pathlib.Path, include: pathlib.Path) -> None:
    cmd = cc + ["-std=c11", "-Wall", "-Wextra", "-Werror", f"-I{include}", "-c", str(source), "-o", str(obj)]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        raise SystemExit(f"abi: {shlex.join(cmd)} failed:\n{result.stderr}")


def compare(structs: list[Struct], host: list[int], arm: list[int]) -> list[str]:
    """The differences, one line per struct or field."""
    rows = _entries(structs)
    value = {"host": {}, "arm": {}}
    for (what, sname, fname), h, a in zip(rows, host, arm):
        value["host"][what, sname, fname] = h
        value["arm"][what, sname, fname] = a
    lines = []
    for s in structs:
        key = lambda what, f="": (what, s.name, f)  # noqa: E731
        if any(value["host"][key(w)] != value["arm"][key(w)] for w in ("sizeof", "alignof")):
            lines.append(f"{s.name}: sizeof {value['host'][key('sizeof')]} on x86-64, "
                         f"{value['arm'][key('sizeof')]} on the Cortex-M4F; alignment "
                         f"{value['host'][key('alignof')]}, {value['arm'][key('alignof')]}")
        for f in s.fields:
            if f.bitfield:
                continue
            h = (value["host"][key("offset", f.name)], value["host"][key("size", f.name)])
            a = (value["arm"][key("offset", f.name)], value["arm"][key("size", f.name)])
            if h != a:
                lines.append(f"{s.name}.{f.name}: offset {h[0]} size {h[1]} on x86-64, "
                             f"offset {a[0]} size {a[1]} on the Cortex-M4F")
    return lines


def layout(args) -> int:
    include = pathlib.Path(args.include).resolve()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    structs = public_structs(include)
    source = out / "layout.c"
    source.write_text(layout_source(structs, include))
    count = len(_entries(structs))
    objs = {}
    for target, cc in (("host", [args.host_cc] + shlex.split(args.host_flags)),
                       ("arm", [args.arm_cc] + shlex.split(args.arm_flags))):
        objs[target] = out / f"layout-{target}.o"
        compile_layout(cc, source, objs[target], include)
    host, arm = read_layout(objs["host"], count), read_layout(objs["arm"], count)
    problems = rules(structs) + compare(structs, host, arm)
    nfields = sum(len(s.fields) for s in structs)
    if problems:
        print(f"abi: layout of the public structs differs between x86-64 ({args.host_cc}) and the "
              f"Cortex-M4F ({args.arm_cc}), or breaks the rules of svsdp/types.h:")
        for line in problems:
            print("  " + line)
        return 1
    print(f"abi: {len(structs)} public structs, {nfields} fields: the same layout on x86-64 and the "
          f"Cortex-M4F (float build)")
    return 0


# ---- field tables for the C tests ----

def fields(args) -> int:
    include = pathlib.Path(args.include).resolve()
    structs = public_structs(include)
    lines = [
        "/* Generated by bindings/abi.py from the headers of lib/include/svsdp: do not edit.",
        " * SVSDP_FIELDS_<struct> is an initializer of svsdp_field_t[], one entry per",
        " * field of that public struct, ended by an entry with name NULL. */",
        "#ifndef SVSDP_FIELDS_H",
        "#define SVSDP_FIELDS_H",
        "",
        "#include <stddef.h>",
        "",
        _includes(include),
        "",
        "enum { SVSDP_FIELD_REAL, SVSDP_FIELD_INT, SVSDP_FIELD_OTHER };",
        "",
        "typedef struct {",
        "    const char *name;",
        "    size_t offset, size; /* of the whole field */",
        "    size_t count;        /* elements (1 for a scalar); each is size / count bytes */",
        "    int kind;            /* SVSDP_FIELD_*: of the elements */",
        "} svsdp_field_t;",
        "",
    ]
    for s in structs:
        if " " in s.name:
            continue  # a tagged struct: no identifier of its own for the macro
        lines.append(f"#define SVSDP_FIELDS_{s.name} {{ \\")
        for f in s.fields:
            if f.bitfield:
                continue
            kind = {REAL: "SVSDP_FIELD_REAL", INTEGER: "SVSDP_FIELD_INT"}.get(f.kind, "SVSDP_FIELD_OTHER")
            lines.append(f'    {{"{f.name}", offsetof({s.name}, {f.name}), sizeof((({s.name} *)0)->{f.name}), '
                         f"{f.count}, {kind}}}, \\")
        lines.append("    {NULL, 0, 0, 0, 0}}")
        lines.append("")
    lines += ["#endif", ""]
    path = pathlib.Path(args.output)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines))
    return 0


# ---- C linkage: every exported function from C++ ----

def cxx(args) -> int:
    include = pathlib.Path(args.include).resolve()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    nm = subprocess.run(["nm", "-g", "--defined-only", args.archive], capture_output=True, text=True, check=True)
    functions = sorted({line.split()[2] for line in nm.stdout.splitlines()
                        if len(line.split()) == 3 and line.split()[1] == "T"})
    if not functions:
        raise SystemExit(f"abi: {args.archive} exports no functions")
    source = out / "cxx_linkage.cpp"
    source.write_text("\n".join([
        "// Generated by bindings/abi.py: every function the library exports, from C++.",
        _includes(include),
        "#include <cstdio>",
        "",
        "typedef void (*any_function)();",
        "static const any_function functions[] = {",
        *[f"    reinterpret_cast<any_function>(&{name})," for name in functions],
        "};",
        "",
        "int main() {",
        "    for (const any_function f : functions) {",
        "        if (f == nullptr) return 1;",
        "    }",
        f'    std::printf("abi: %zu library functions linked from C++\\n", sizeof functions / sizeof functions[0]);',
        "    return 0;",
        "}",
        "",
    ]))
    exe = out / "cxx_linkage"
    cmd = [args.cxx, "-std=c++17", "-Wall", "-Wextra", "-Werror", "-pedantic", f"-I{include}", str(source),
           args.archive, "-lm", "-o", str(exe)]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        print(f"abi: the library's functions do not link from C++ (extern \"C\" missing?):\n"
              f"{shlex.join(cmd)}\n{result.stderr}")
        return 1
    return subprocess.run([str(exe)]).returncode


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("layout")
    p.add_argument("--out", required=True)
    p.add_argument("--host-cc", required=True)
    p.add_argument("--host-flags", default="-DSVSDP_REAL_FLOAT")
    p.add_argument("--arm-cc", required=True)
    p.add_argument("--arm-flags", required=True)
    p.add_argument("--include", default=str(INCLUDE))
    p.set_defaults(run=layout)
    p = sub.add_parser("fields")
    p.add_argument("output")
    p.add_argument("--include", default=str(INCLUDE))
    p.set_defaults(run=fields)
    p = sub.add_parser("cxx")
    p.add_argument("--out", required=True)
    p.add_argument("--cxx", required=True)
    p.add_argument("--archive", required=True)
    p.add_argument("--include", default=str(INCLUDE))
    p.set_defaults(run=cxx)
    args = parser.parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
