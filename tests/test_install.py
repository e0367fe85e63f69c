"""The installed library (`make install`): the files it installs, and small
programs built out of tree against them, outside the repository with no -I
into it: tests/install/consumer.c (C99) and consumer.cpp (C++17) through
pkg-config (svsdp-double, svsdp-float) and through CMake's
find_package(svsdp) (targets svsdp::double, svsdp::float). What they print
is checked against svsdp/version.h's macros, read here by this test, and
against hand-derived values of the one step they take. Also: the umbrella
header svsdp/svsdp.h includes every public header."""
import os
import pathlib
import re
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
HEADERS = ROOT / "lib" / "include" / "svsdp"
CONSUMER = ROOT / "tests" / "install"
REALS = {"double": 8, "float": 4}  # sizeof(svsdp_real) of each build, bytes


def tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        pytest.skip(f"{name} is not installed (make deps-apt installs it)")
    return path


def header_version() -> tuple[int, int, int]:
    """(MAJOR, MINOR, PATCH) as svsdp/version.h defines them."""
    text = (HEADERS / "version.h").read_text()
    parts = []
    for name in ("MAJOR", "MINOR", "PATCH"):
        found = re.findall(rf"^#define SVSDP_VERSION_{name} (\d+)$", text, re.M)
        assert len(found) == 1, f"version.h: SVSDP_VERSION_{name} defined {len(found)} times"
        parts.append(int(found[0]))
    return tuple(parts)


def make_install(*args: str) -> None:
    """`make install` of the already built archives (make rebuilds only a stale one)."""
    result = subprocess.run(["make", "-s", "--no-print-directory", "-C", str(ROOT), "install", *args],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr


@pytest.fixture(scope="module")
def prefix(tmp_path_factory) -> pathlib.Path:
    """An install at PREFIX=<tmp>/prefix, for pkg-config."""
    tool("pkg-config")
    path = tmp_path_factory.mktemp("install") / "prefix"
    assert not path.is_relative_to(ROOT)
    make_install(f"PREFIX={path}")
    return path


@pytest.fixture(scope="module")
def staged(tmp_path_factory) -> pathlib.Path:
    """An install staged with DESTDIR for a PREFIX that does not exist, and
    used from where it was staged: only a relocatable CMake package works."""
    tool("cmake")
    stage = tmp_path_factory.mktemp("stage")
    absent = "/opt/svsdp-install-test-absent"
    assert not pathlib.Path(absent).exists()
    make_install(f"DESTDIR={stage}", f"PREFIX={absent}")
    return stage / absent.lstrip("/")


def out_of_tree(tmp_path: pathlib.Path) -> pathlib.Path:
    """The consumer's sources, copied outside the repository."""
    src = tmp_path / "consumer"
    shutil.copytree(CONSUMER, src)
    assert not src.is_relative_to(ROOT)
    return src


def run_program(exe: pathlib.Path) -> dict[str, str]:
    result = subprocess.run([str(exe)], capture_output=True, text=True, timeout=30)
    assert result.returncode == 0, f"{exe.name}: exit {result.returncode}\n{result.stdout}{result.stderr}"
    values = {}
    for line in result.stdout.split():
        key, _, value = line.partition("=")
        values[key] = value
    values["version_string"] = result.stdout.split("version=")[1].split()[1]
    return values


def check_output(values: dict[str, str], real: str, language: str) -> None:
    major, minor, patch = header_version()
    assert values["linked_matches_headers"] == "1"
    assert int(values["version"]) == major << 16 | minor << 8 | patch
    assert values["version_string"] == f"{major}.{minor}.{patch}"
    assert int(values["real_size"]) == int(values["header_real_size"]) == REALS[real]
    if language == "c":
        # decoupler W2 at x = 0.2 m, pA = 10 bar, pB = 4 bar: alpha = Ar/Ap = 0.5,
        # VA = 1e-4 + 0.2 * 1e-3 = 3e-4 m3, VB = 1e-4 + 0.3 * 0.5e-3 = 2.5e-4 m3,
        # H = VB / (alpha VA) = 5/3, pL = pA - alpha pB = 8e5 Pa, pH = pA + H pB = 1e6 + 4e5 * 5/3 Pa
        assert int(values["check"]) == 0
        assert float(values["alpha"]) == pytest.approx(0.5, rel=1e-5)
        assert float(values["h"]) == pytest.approx(5 / 3, rel=1e-5)
        assert float(values["pL_Pa"]) == pytest.approx(8e5, rel=1e-5)
        assert float(values["pH_Pa"]) == pytest.approx(1e6 + 4e5 * 5 / 3, rel=1e-5)
    else:
        # PI with kp = 2, ti = 0.5 s from 0, error 1 for dt = 0.01 s: out = kp e = 2,
        # next integral = kp / ti * e * dt = 0.04 (output units)
        assert int(values["init"]) == 0
        assert float(values["out"]) == pytest.approx(2.0, rel=1e-6)
        assert float(values["integral"]) == pytest.approx(0.04, rel=1e-5)
        assert int(values["flags"]) == 0


def test_the_umbrella_header_includes_every_public_header():
    umbrella = (HEADERS / "svsdp.h").read_text()
    included = set(re.findall(r'^#include "svsdp/(\w+\.h)"$', umbrella, re.M))
    public = {h.name for h in HEADERS.glob("*.h")} - {"svsdp.h"}
    assert public - included == set(), f"svsdp/svsdp.h misses {sorted(public - included)}"
    assert included - public == set(), f"svsdp/svsdp.h includes unknown {sorted(included - public)}"


def test_the_installed_files(prefix):
    files = {str(p.relative_to(prefix)) for p in prefix.rglob("*") if p.is_file()}
    expected = {f"include/svsdp/{h.name}" for h in HEADERS.glob("*.h")} | {
        "lib/libsvsdp_double.a", "lib/libsvsdp_float.a",
        "lib/pkgconfig/svsdp-double.pc", "lib/pkgconfig/svsdp-float.pc",
        "lib/cmake/svsdp/svsdpConfig.cmake", "lib/cmake/svsdp/svsdpConfigVersion.cmake"}
    assert files == expected
    # the archives hold the library's objects only (no hosted/ or runtime/ object)
    sources = {f"{c.stem}.o" for c in (ROOT / "lib" / "src").glob("*.c")}
    for real in REALS:
        members = subprocess.run(["ar", "t", str(prefix / "lib" / f"libsvsdp_{real}.a")],
                                 capture_output=True, text=True, check=True).stdout.split()
        assert set(members) == sources


def test_destdir_stages_without_naming_itself(staged):
    for real in REALS:
        pc = (staged / "lib" / "pkgconfig" / f"svsdp-{real}.pc").read_text()
        assert re.search(r"^prefix=/opt/svsdp-install-test-absent$", pc, re.M), pc
    config = (staged / "lib" / "cmake" / "svsdp" / "svsdpConfig.cmake").read_text()
    assert str(staged.parents[1]) not in config and "/opt/" not in config


@pytest.mark.parametrize("real", REALS)
def test_pkg_config(prefix, tmp_path, real):
    pkg_config, cc, cxx = tool("pkg-config"), tool("cc"), tool("c++")
    env = os.environ | {"PKG_CONFIG_PATH": str(prefix / "lib" / "pkgconfig")}

    def query(*args):
        return subprocess.run([pkg_config, *args, f"svsdp-{real}"], capture_output=True, text=True,
                              env=env, check=True).stdout.split()
    assert query("--modversion") == [".".join(map(str, header_version()))]
    cflags, libs = query("--cflags"), query("--libs")
    assert ("-DSVSDP_REAL_FLOAT" in cflags) == (real == "float")
    assert libs[-2:] == [f"-lsvsdp_{real}", "-lm"]
    assert not any(str(ROOT) in flag for flag in cflags + libs)
    src = out_of_tree(tmp_path)
    for language, compiler, std, source in (("c", cc, "-std=c99", "consumer.c"),
                                            ("cpp", cxx, "-std=c++17", "consumer.cpp")):
        exe = tmp_path / f"consumer_{language}"
        subprocess.run([compiler, std, "-Wall", "-Wextra", "-Werror", "-pedantic", *cflags, str(src / source),
                        *libs, "-o", str(exe)], check=True, cwd=tmp_path, timeout=60)
        check_output(run_program(exe), real, language)


def test_headers_and_archive_of_different_builds_are_told_apart(prefix, tmp_path):
    """The float headers with the double archive link, and the check says no."""
    pkg_config, cc = tool("pkg-config"), tool("cc")
    env = os.environ | {"PKG_CONFIG_PATH": str(prefix / "lib" / "pkgconfig")}
    cflags = subprocess.run([pkg_config, "--cflags", "svsdp-float"], capture_output=True, text=True, env=env,
                            check=True).stdout.split()
    libs = subprocess.run([pkg_config, "--libs", "svsdp-double"], capture_output=True, text=True, env=env,
                          check=True).stdout.split()
    exe = tmp_path / "mixed"
    subprocess.run([cc, "-std=c99", *cflags, str(out_of_tree(tmp_path) / "consumer.c"), *libs, "-o", str(exe)],
                   check=True, timeout=60)
    result = subprocess.run([str(exe)], capture_output=True, text=True, timeout=30)
    assert result.returncode == 2, result.stdout
    assert "linked_matches_headers=0" in result.stdout
    assert "real_size=8 header_real_size=4" in result.stdout


def test_cmake_find_package(staged, tmp_path):
    cmake = tool("cmake")
    src, build = out_of_tree(tmp_path), tmp_path / "build"
    configure = subprocess.run([cmake, "-S", str(src), "-B", str(build), f"-DCMAKE_PREFIX_PATH={staged}"],
                               capture_output=True, text=True, timeout=120)
    assert configure.returncode == 0, configure.stdout + configure.stderr
    assert f"svsdp_VERSION={'.'.join(map(str, header_version()))}" in configure.stdout
    built = subprocess.run([cmake, "--build", str(build), "-j2"], capture_output=True, text=True, timeout=120)
    assert built.returncode == 0, built.stdout + built.stderr
    for real in REALS:
        for language in ("c", "cpp"):
            check_output(run_program(build / f"consumer_{language}_{real}"), real, language)


def version_probe(staged, tmp_path, request: str, *extra: str) -> subprocess.CompletedProcess:
    src = out_of_tree(tmp_path) / "version-probe"
    return subprocess.run([tool("cmake"), "-S", str(src), "-B", str(tmp_path / "probe"),
                           f"-DCMAKE_PREFIX_PATH={staged}", f"-DSVSDP_REQUEST={request}", *extra],
                          capture_output=True, text=True, timeout=60)


def test_the_version_file_accepts_the_installed_version(staged, tmp_path):
    major, minor, _ = header_version()
    result = version_probe(staged, tmp_path, f"{major}.{minor}")
    assert result.returncode == 0, result.stdout + result.stderr


def refused_requests() -> list[str]:
    """A higher major version; while MAJOR is 0 an older minor one too
    (svsdp/version.h: a 0.y step may break the API)."""
    major, minor, _ = header_version()
    return ["99", f"{major + 1}"] + ([f"{major}.{minor - 1}"] if major == 0 and minor > 0 else [])


@pytest.mark.parametrize("request_", refused_requests())
def test_the_version_file_refuses_an_incompatible_request(staged, tmp_path, request_):
    result = version_probe(staged, tmp_path, request_)
    assert result.returncode != 0
    assert f'compatible with requested version "{request_}"' in " ".join(result.stderr.split())


def test_the_version_file_refuses_another_pointer_size(staged, tmp_path):
    major, minor, _ = header_version()
    result = version_probe(staged, tmp_path, f"{major}.{minor}", "-DCMAKE_SIZEOF_VOID_P=4")
    assert result.returncode != 0
    assert "(64bit)" in result.stderr
