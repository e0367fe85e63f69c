"""pytest plugin: acceptance tests of your own cylinder on the svsdp stack.

Loaded through the `pytest11` entry point of the svsdp package (or with
`pytest -p svsdp.testing.pytest_plugin`). Options (also as ini keys in pytest.ini /
[tool.pytest.ini_options], relative paths against the ini file's folder):

    --svsdp-plant FILE           plant YAML (default configs/plant.yaml)          ini: svsdp_plant
    --svsdp-controller FILE      controller YAML (default configs/controller.yaml) ini: svsdp_controller
    --svsdp-set DOC.KEY=VALUE    override, DOC = plant, controller or scenario;
                                 repeatable, applied to every fixture first      ini: svsdp_set (lines)
    --svsdp-runtime PATH         svsdp-runtime binary (default $SVSDP_RUNTIME,
                                 build/bin/svsdp-runtime, PATH)                  ini: svsdp_runtime
    --svsdp-runtime-config FILE  runtime YAML the runtime fixture starts from
                                 (default configs/runtime.yaml)                  ini: svsdp_runtime_config

Fixtures:

    svsdp_config      session: the resolved options (SvsdpConfig)
    svsdp_plant       a configured svsdp.sim.plant.Plant (fresh per test)
    svsdp_controller  an svsdp.control.controller.Controller designed for it (fresh per test)
    svsdp_run         session: svsdp_run(scenario, set=[...], real="double") -> svsdp.sim.run.Run
    svsdp_runtime     svsdp_runtime(io="sim" | "slcan", ...) -> svsdp.testing.runtime.RuntimeHandle,
                      each stopped at the end of the test

Criteria to assert with: svsdp.testing.criteria.
"""
from __future__ import annotations

import dataclasses
import os
import pathlib

import pytest

from .. import paths
from ..config import ConfigError, parse_overrides


@dataclasses.dataclass(frozen=True)
class SvsdpConfig:
    """The plugin's options, resolved: files as absolute paths, the global
    --svsdp-set items and their parsed overrides."""
    plant_yaml: pathlib.Path
    controller_yaml: pathlib.Path
    set_items: tuple[str, ...]
    runtime: str | None
    runtime_config: pathlib.Path | None

    @property
    def overrides(self) -> dict:
        return parse_overrides(list(self.set_items))

    def overrides_with(self, items=None) -> dict:
        """The global items first, then `items` (a later item wins)."""
        if isinstance(items, str):
            items = [items]
        return parse_overrides([*self.set_items, *(items or [])])


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("svsdp", "svsdp cylinder drive (svsdp.testing.pytest_plugin)")
    group.addoption("--svsdp-plant", metavar="FILE", help="plant YAML of the fixtures (default configs/plant.yaml)")
    group.addoption("--svsdp-controller", metavar="FILE",
                    help="controller YAML of the fixtures (default configs/controller.yaml)")
    group.addoption("--svsdp-set", action="append", default=[], metavar="DOC.KEY=VALUE",
                    help="override a config value for every svsdp fixture, DOC = plant, controller or scenario "
                         "(e.g. controller.estimates.friction_scale=0.8); repeatable")
    group.addoption("--svsdp-runtime", metavar="PATH",
                    help="svsdp-runtime binary (default $SVSDP_RUNTIME, build/bin/svsdp-runtime, PATH)")
    group.addoption("--svsdp-runtime-config", metavar="FILE",
                    help="runtime YAML the svsdp_runtime fixture starts from (default configs/runtime.yaml)")
    parser.addini("svsdp_plant", "plant YAML of the svsdp fixtures")
    parser.addini("svsdp_controller", "controller YAML of the svsdp fixtures")
    parser.addini("svsdp_set", "DOC.KEY=VALUE overrides for every svsdp fixture, one a line", type="linelist",
                  default=[])
    parser.addini("svsdp_runtime", "svsdp-runtime binary")
    parser.addini("svsdp_runtime_config", "runtime YAML of the svsdp_runtime fixture")


def _option(config: pytest.Config, name: str) -> tuple[str | None, pathlib.Path]:
    """The value of --svsdp-NAME (relative to the invocation folder) or of
    the ini key (relative to the ini file's folder)."""
    value = config.getoption(f"--svsdp-{name.replace('_', '-')}")
    if value:
        return value, config.invocation_params.dir
    value = config.getini(f"svsdp_{name}")
    base = config.inipath.parent if config.inipath else config.rootpath
    return (value or None), base


def _file(config: pytest.Config, name: str, default: pathlib.Path | None) -> pathlib.Path | None:
    value, base = _option(config, name)
    if value is None:
        return default
    path = pathlib.Path(os.path.expanduser(value))
    path = path if path.is_absolute() else base / path
    if not path.is_file():
        raise pytest.UsageError(f"--svsdp-{name.replace('_', '-')}: {path} not found")
    return path.resolve()


def _resolve(config: pytest.Config) -> SvsdpConfig:
    items = tuple(config.getini("svsdp_set") or ()) + tuple(config.getoption("--svsdp-set") or ())
    try:
        overrides = parse_overrides(list(items))
    except ConfigError as exc:
        raise pytest.UsageError(f"--svsdp-set: {exc}") from None
    unknown = set(overrides) - {"plant", "controller", "scenario"}
    if unknown:
        raise pytest.UsageError(f"--svsdp-set: document {sorted(unknown)[0]!r}; expected plant, controller or "
                                "scenario")
    runtime, base = _option(config, "runtime")
    if runtime and not pathlib.Path(runtime).is_absolute() and os.sep in runtime:
        runtime = str((base / runtime).resolve())
    return SvsdpConfig(plant_yaml=_file(config, "plant", paths.config_dir() / "plant.yaml"),
                       controller_yaml=_file(config, "controller", paths.config_dir() / "controller.yaml"),
                       set_items=items, runtime=runtime,
                       runtime_config=_file(config, "runtime_config", None))


_KEY = pytest.StashKey[SvsdpConfig]()


def pytest_configure(config: pytest.Config) -> None:
    config.stash[_KEY] = _resolve(config)


def pytest_report_header(config: pytest.Config) -> list[str]:
    cfg = config.stash.get(_KEY, None)
    if cfg is None:
        return []
    lines = [f"svsdp: plant {cfg.plant_yaml}, controller {cfg.controller_yaml}"]
    if cfg.set_items:
        lines.append("svsdp: --svsdp-set " + " ".join(cfg.set_items))
    return lines


# ---- fixtures ------------------------------------------------------------------

@pytest.fixture(scope="session")
def svsdp_config(pytestconfig: pytest.Config) -> SvsdpConfig:
    """The resolved svsdp options (files, --svsdp-set, runtime)."""
    return pytestconfig.stash[_KEY]


@pytest.fixture(scope="session")
def svsdp_plant_params(svsdp_config: SvsdpConfig) -> dict:
    """The plant parameters with the plant --svsdp-set overrides."""
    from ..sim.plant import load_params
    return load_params(svsdp_config.plant_yaml, svsdp_config.overrides.get("plant"))


@pytest.fixture(scope="session")
def svsdp_controller_values(svsdp_config: SvsdpConfig) -> dict:
    """The controller configuration with the controller --svsdp-set overrides."""
    from ..control.controller import load_config
    return load_config(svsdp_config.controller_yaml, svsdp_config.overrides.get("controller"))


@pytest.fixture
def svsdp_plant(svsdp_config: SvsdpConfig, svsdp_plant_params: dict):
    """A configured svsdp.sim.plant.Plant at rest (a fresh one per test)."""
    from ..sim.plant import Plant
    return Plant(dict(svsdp_plant_params), source=str(svsdp_config.plant_yaml))


@pytest.fixture
def svsdp_controller(svsdp_plant_params: dict, svsdp_controller_values: dict):
    """svsdp.control.controller.Controller (double build) designed for the configured
    plant (a fresh one per test)."""
    from ..control.controller import Controller
    return Controller(svsdp_plant_params, svsdp_controller_values)


@pytest.fixture(scope="session")
def svsdp_run(svsdp_config: SvsdpConfig):
    """A factory: svsdp_run(scenario, set=None, real="double", plant=None,
    controller=None) -> svsdp.sim.run.Run.

    scenario: a name of configs/scenarios or a YAML path; set: DOC.KEY=VALUE
    items (a list, or one string) applied after the global --svsdp-set;
    plant / controller: YAML files instead of the configured ones. Each call
    simulates anew (session scoped, so a module fixture may keep a run)."""
    from ..sim.run import run_scenario

    def run(scenario: str, set=None, real: str = "double", plant=None, controller=None):  # noqa: A002
        return run_scenario(str(scenario), svsdp_config.overrides_with(set),
                            plant_yaml=plant or svsdp_config.plant_yaml,
                            controller_yaml=controller or svsdp_config.controller_yaml, real=real)

    return run


@pytest.fixture
def svsdp_runtime(svsdp_config: SvsdpConfig, tmp_path: pathlib.Path):
    """A factory: svsdp_runtime(io="sim", **options) -> svsdp.testing.runtime.RuntimeHandle
    with .client (svsdp.dds_client.RuntimeClient), .process, .stop(),
    .summary() (after stop); also a context manager.

    io: "sim" or "slcan" (the deterministic rig on the other end of a pty:
    .rig, svsdp.io.rig.Rig, with the plant and fault injection). The runtime
    runs with --svsdp-runtime-config, the configured plant and controller
    (plant and controller --svsdp-set overrides applied), DDS on a domain of
    this test's own, until stopped (duration_s=0.0) and without the built-in
    program (autostart=False). Other options: see svsdp.testing.runtime.start_runtime
    (edits, set, initial, args, ready, timeout_s, silent). Whatever is still
    running at the end of the test is killed."""
    from .runtime import start_runtime

    handles = []

    def start(io: str = "sim", *, set=None, **options):  # noqa: A002
        overrides = svsdp_config.overrides_with(set)
        overrides.pop("scenario", None)          # the runtime has no scenario
        directory = tmp_path / f"runtime-{len(handles)}"
        options.setdefault("binary", svsdp_config.runtime)
        options.setdefault("base_config", svsdp_config.runtime_config)
        try:
            handle = start_runtime(directory, io, plant_yaml=svsdp_config.plant_yaml,
                                   controller_yaml=svsdp_config.controller_yaml, overrides=overrides, **options)
        except FileNotFoundError as exc:
            pytest.fail(str(exc), pytrace=False)
        handles.append(handle)
        return handle

    yield start
    for handle in reversed(handles):
        handle.close()
