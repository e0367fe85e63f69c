"""The library's ABI check (bindings/abi.py, `make lib-abi`) fails when it
should: on a copy of the public headers with an enum field put back, a
pointer field added, and the extern "C" guards of a header removed."""
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
ABI = ROOT / "bindings" / "abi.py"


def make_variable(name: str) -> str:
    """A variable of the project's Makefile (the flags the real check uses)."""
    return subprocess.run(["make", "-s", "--no-print-directory", "-C", str(ROOT), "--eval=print-%: ; @echo $($*)",
                           f"print-{name}"], capture_output=True, text=True, check=True).stdout.strip()


@pytest.fixture(scope="module")
def toolchain():
    tools = {name: make_variable(name) for name in ("CC", "CXX", "ARM_CC", "ARM_FLAGS")}
    for name in ("CC", "CXX", "ARM_CC"):
        if shutil.which(tools[name]) is None:
            pytest.skip(f"{tools[name]} ({name} of the Makefile) is not installed (make deps-apt installs it)")
    return tools


def headers_copy(tmp_path) -> pathlib.Path:
    include = tmp_path / "include"
    shutil.copytree(ROOT / "lib" / "include", include)
    return include


def edit(path: pathlib.Path, old: str, new: str) -> None:
    text = path.read_text()
    assert text.count(old) == 1, f"{path.name}: {old!r} not found once"
    path.write_text(text.replace(old, new))


def layout(toolchain, include, out):
    return subprocess.run([sys.executable, str(ABI), "layout", "--out", str(out), "--include", str(include),
                           "--host-cc", toolchain["CC"], "--host-flags=-DSVSDP_REAL_FLOAT",
                           "--arm-cc", toolchain["ARM_CC"], f"--arm-flags={toolchain['ARM_FLAGS']}"],
                          capture_output=True, text=True)


def test_the_headers_pass(toolchain, tmp_path):
    result = layout(toolchain, ROOT / "lib" / "include", tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "the same layout" in result.stdout


def test_an_enum_field_is_reported_with_both_layouts(toolchain, tmp_path):
    include = headers_copy(tmp_path)
    controller = include / "svsdp" / "controller.h"
    edit(controller, "    int32_t hold_phase;                      /* svsdp_hold_phase_t */\n"
                     "    int32_t state;                           /* svsdp_state_t */",
         "    svsdp_hold_phase_t hold_phase;\n    svsdp_state_t state;")
    result = layout(toolchain, include, tmp_path / "out")
    assert result.returncode == 1, result.stdout + result.stderr
    lines = result.stdout.splitlines()
    # the enum is 1 byte with arm-none-eabi-gcc (-fshort-enums), 4 on x86-64
    hold = next(line for line in lines if "svsdp_controller_outputs_t.hold_phase: offset" in line)
    assert "size 4 on x86-64" in hold and "size 1 on the Cortex-M4F" in hold
    state = next(line for line in lines if "svsdp_controller_outputs_t.state: offset" in line)
    host_offset, arm_offset = int(state.split("offset ")[1].split()[0]), int(state.split("offset ")[2].split()[0])
    assert arm_offset == host_offset - 3
    assert any("svsdp_controller_outputs_t: sizeof" in line for line in lines)
    assert any("svsdp_controller_outputs_t.state: enum-typed field (svsdp_state_t)" in line for line in lines)


def test_a_pointer_field_is_reported(toolchain, tmp_path):
    include = headers_copy(tmp_path)
    edit(include / "svsdp" / "pi.h", "    svsdp_real out;       /* last output, held on invalid input */",
         "    svsdp_real out;       /* last output, held on invalid input */\n    const svsdp_real *source;")
    result = layout(toolchain, include, tmp_path / "out")
    assert result.returncode == 1
    assert "svsdp_pi_state_t.source: pointer field" in result.stdout
    assert "svsdp_pi_state_t.source: offset 8 size 8 on x86-64, offset 8 size 4 on the Cortex-M4F" in result.stdout


def test_a_header_without_extern_c_does_not_link_from_cxx(toolchain, tmp_path):
    archive = ROOT / "build" / "lib" / "libsvsdp_double.a"
    if not archive.exists():
        pytest.skip("build/lib/libsvsdp_double.a not built (make lib)")
    include = headers_copy(tmp_path)
    edit(include / "svsdp" / "pi.h", '#ifdef __cplusplus\nextern "C" {\n#endif\n', "")
    edit(include / "svsdp" / "pi.h", "#ifdef __cplusplus\n}\n#endif\n", "")
    result = subprocess.run([sys.executable, str(ABI), "cxx", "--out", str(tmp_path / "out"), "--include", str(include),
                             "--cxx", toolchain["CXX"], "--archive", str(archive)], capture_output=True, text=True)
    assert result.returncode == 1
    assert "do not link from C++" in result.stdout and "svsdp_pi_step" in result.stdout
