#!/usr/bin/env python3
"""Code and stack size of each block of the library on the Cortex-M4F
(`make lib-arm`: arm-none-eabi-gcc with ARM_FLAGS, -fstack-usage,
-fcallgraph-info=su). Per lib/src/<block>.c: text/data/bss of its object
(arm-none-eabi-size), the largest stack frame of its functions (.su) and
the deepest call chain from its public functions: the frames summed along
the call graph the compiler wrote (.ci), across the blocks. Calls into
newlib (libm's fmaxf, sqrtf, powf, ...) have no frame in these files and
are not counted; they are listed. Usage: target_sizes.py BUILD/arm
[--markdown]."""
from __future__ import annotations

import argparse
import functools
import pathlib
import re
import subprocess
import sys

NODE = re.compile(r'node: \{ title: "([^"]*)" label: "([^"]*)"( shape : ellipse)? \}')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]*)" targetname: "([^"]*)"')
FRAME = re.compile(r"(\d+) bytes \(([^)]*)\)")


def read_graph(arm: pathlib.Path):
    """frames[title] = (bytes, qualifier, block) of every function the
    objects define; calls[title] = set of callee titles."""
    frames: dict[str, tuple[int, str, str]] = {}
    calls: dict[str, set[str]] = {}
    for ci in sorted(arm.glob("*.ci")):
        text = ci.read_text()
        for title, label, external in NODE.findall(text):
            m = FRAME.search(label.replace("\\n", "\n"))
            if not external and m:
                frames[title] = (int(m.group(1)), m.group(2), ci.stem)
        for src, dst in EDGE.findall(text):
            calls.setdefault(src, set()).add(dst)
    return frames, calls


def deepest(frames, calls):
    """depth(f) = (bytes, chain) of the deepest chain from f."""
    @functools.lru_cache(maxsize=None)
    def depth(f: str, stack: tuple = ()) -> tuple[int, tuple[str, ...]]:
        if f in stack:
            raise SystemExit(f"recursion through {f}: no static stack bound")
        own = frames[f][0] if f in frames else 0
        best = (0, ())
        for c in calls.get(f, ()):
            if c in frames:
                best = max(best, depth(c, stack + (f,)), key=lambda d: d[0])
        return own + best[0], (f,) + best[1]
    return depth


def sizes(arm: pathlib.Path) -> dict[str, tuple[int, int, int]]:
    out = subprocess.run(["arm-none-eabi-size", *map(str, sorted(arm.glob("*.o")))], capture_output=True,
                         text=True, check=True).stdout.splitlines()[1:]
    result = {}
    for line in out:
        text, data, bss, _dec, _hex, name = line.split()
        result[pathlib.Path(name).stem] = (int(text), int(data), int(bss))
    return result


def short(title: str) -> str:
    return title.rsplit(":", 1)[-1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("arm", type=pathlib.Path, help="the directory of lib-arm's objects, .su and .ci files")
    args = ap.parse_args()
    frames, calls = read_graph(args.arm)
    if not frames:
        print(f"target_sizes: no .ci files in {args.arm} (build with -fcallgraph-info=su)", file=sys.stderr)
        return 1
    depth = deepest(frames, calls)
    size = sizes(args.arm)
    external = sorted({c for cs in calls.values() for c in cs if c not in frames})
    dynamic = sorted(f for f, (_, q, _) in frames.items() if q != "static")

    rows = []
    for block in sorted(size):
        funcs = [f for f, (_, _, b) in frames.items() if b == block]
        worst = max(funcs, key=lambda f: frames[f][0])
        public = [f for f in funcs if f.startswith("svsdp_")] or funcs
        chain_top = max(public, key=lambda f: depth(f)[0])
        total, chain = depth(chain_top)
        rows.append((block, *size[block], short(worst), frames[worst][0], short(chain_top), total, chain))

    print("Cortex-M4F (arm-none-eabi-gcc, ARM_FLAGS: -Os, float): per block, code and stack in bytes")
    print("| block | text | data | bss | largest frame | bytes | deepest chain from | stack bytes |")
    print("|---|---:|---:|---:|---|---:|---|---:|")
    for block, text, data, bss, worst, wb, top, total, _ in rows:
        print(f"| {block} | {text} | {data} | {bss} | {worst} | {wb} | {top} | {total} |")
    print(f"| total | {sum(r[1] for r in rows)} | {sum(r[2] for r in rows)} | {sum(r[3] for r in rows)} | | | | |")
    for f in ("svsdp_controller_step", "svsdp_design"):
        if f in frames:
            total, chain = depth(f)
            print(f"{f}: {total} bytes of stack, deepest chain "
                  + " -> ".join(f"{short(c)} ({frames[c][0]})" for c in chain))
    print("not counted (newlib, no .su): " + ", ".join(external))
    if dynamic:
        print("frames not static (alloca/VLA): " + ", ".join(dynamic))
    return 0


if __name__ == "__main__":
    sys.exit(main())
