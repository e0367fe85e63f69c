"""The bare-metal test runner (`make test-target`, lib/tests/target/) fails
when it should: a test program with a failing assertion, and one that
faults on the target, make the runner report the failure and exit non-zero;
a passing one passes. Built with the Makefile's own flags (make target-elf)
and run on QEMU's mps2-an386; skipped when QEMU or the toolchain is absent."""
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
RUN = ROOT / "lib" / "tests" / "target" / "run"

# extern functions: the programs leave some of them unused
PROGRAM = r"""
#include "check.h"

void passes(void **unused) {
    (void)unused;
    assert_int_equal(2 + 2, 4);
    assert_close(0.1f + 0.2f, 0.3, 1e-6);
}

void fails(void **unused) {
    (void)unused;
    assert_int_equal(SVSDP_E_PARAM, 7);
    print_message("not reached\n");
}

void fails_msg(void **unused) {
    (void)unused;
    fail_msg("field %s[%zu] not written, %d%%", "x_m", (size_t)3, 50);
}

void fails_close(void **unused) {
    (void)unused;
    assert_close(1.0f, 1.5f, 0.1);
}

void faults(void **unused) {
    (void)unused;
    /* no memory behind this address on the board: a bus fault */
    volatile unsigned *const nowhere = (volatile unsigned *)0x30000000u;
    *nowhere = 1u;
}

int main(void) {
    const struct CMUnitTest tests[] = {
        TESTS
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
"""


@pytest.fixture(scope="module")
def build(tmp_path_factory):
    for tool in ("qemu-system-arm", "arm-none-eabi-gcc"):
        if shutil.which(tool) is None:
            pytest.skip(f"{tool} is not installed (make deps-apt installs it)")
    out = tmp_path_factory.mktemp("target")

    def build_program(name: str, tests: list[str]) -> pathlib.Path:
        src = out / f"{name}.c"
        src.write_text(PROGRAM.replace("TESTS", ", ".join(f"cmocka_unit_test({t})" for t in tests)))
        elf = out / f"{name}.elf"
        subprocess.run(["make", "-s", "--no-print-directory", "-C", str(ROOT), "target-elf",
                        f"TARGET_SRC={src}", f"TARGET_ELF={elf}"], check=True, capture_output=True, text=True)
        return elf

    return build_program


def run(*elfs: pathlib.Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(RUN), *map(str, elfs)], capture_output=True, text=True, timeout=120,
                          env={"PATH": "/usr/bin:/bin", "TARGET_TIMEOUT_S": "30"})


def test_a_failing_assertion_fails_the_run(build):
    elf = build("failing", ["passes", "fails", "fails_msg", "fails_close"])
    r = run(elf)
    assert r.returncode == 1, r.stdout
    # the program's exit status is its number of failed tests
    assert f"{elf} (exit 3)" in r.stdout
    assert "[       OK ] passes" in r.stdout
    assert "[  FAILED  ] fails\n" in r.stdout and "[  FAILED  ] fails_close" in r.stdout
    assert "-3 (0xfffffffffffffffd) != 7 (0x7)" in r.stdout  # the values, as cmocka prints them
    assert "1.0f = 1, 1.5f = 1.5" in r.stdout
    assert "ERROR: field x_m[3] not written, 50%" in r.stdout  # C99 %zu, which this newlib lacks
    assert "not reached" not in r.stdout  # a failed assertion ends the test
    assert "FAILED:" in r.stdout


def test_a_fault_on_the_target_fails_the_run(build):
    elf = build("faulting", ["passes", "faults"])
    r = run(elf)
    assert r.returncode == 1, r.stdout
    assert "exception 3 (IPSR) on the target" in r.stdout  # HardFault (the bus fault escalates)
    assert f"{elf} (exit 131)" in r.stdout


def test_a_passing_program_passes_and_one_failure_among_many_fails(build):
    good = build("passing", ["passes"])
    r = run(good)
    assert r.returncode == 0, r.stdout
    assert "[  PASSED  ] 1 test(s)." in r.stdout and "all 1 program(s) passed" in r.stdout
    r = run(good, build("failing_only", ["fails"]), good)
    assert r.returncode == 1
    assert "1 of 3 program(s) FAILED" in r.stdout
