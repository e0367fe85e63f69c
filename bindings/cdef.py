"""Turn a project C header into a cffi cdef.

cffi's parser takes declarations, not a preprocessor: this keeps the
declarations and the integer #defines, and drops include guards, #include,
the C++ `extern "C"` wrapper and non-integer #defines (exposed as functions or
struct fields instead)."""
import re

_INT_DEFINE = re.compile(r"^#define\s+(\w+)\s+(-?\d+)\s*$")


def header_to_cdef(text: str) -> str:
    out = []
    skip_cplusplus = False
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("#ifdef __cplusplus"):
            skip_cplusplus = True
            continue
        if skip_cplusplus:
            if stripped.startswith("#endif"):
                skip_cplusplus = False
            continue
        if stripped.startswith("#"):
            match = _INT_DEFINE.match(stripped)
            if match:
                out.append(f"#define {match.group(1)} {match.group(2)}")
            continue
        out.append(line)
    return "\n".join(out)
