"""Where the project's configuration lives."""
import os
import pathlib

REPO_ROOT = pathlib.Path(__file__).resolve().parents[2]


def config_dir() -> pathlib.Path:
    """configs/ of this checkout, or $SVSDP_CONFIG_DIR when set."""
    return pathlib.Path(os.environ.get("SVSDP_CONFIG_DIR", REPO_ROOT / "configs"))


def scenario_path(name_or_path: str) -> pathlib.Path:
    """A scenario file: a path as given, or configs/scenarios/NAME.yaml."""
    path = pathlib.Path(name_or_path)
    if path.suffix in (".yaml", ".yml") and path.exists():
        return path
    return config_dir() / "scenarios" / f"{name_or_path}.yaml"


def loopback_dds_config() -> pathlib.Path:
    """The clients' Cyclone DDS configuration for a runtime with dds.scope
    loopback (the runtime's built-in one says the same; a test checks)."""
    return config_dir() / "cyclonedds.xml"


def dds_client_config(dds_section: dict, runtime_yaml: str | os.PathLike) -> pathlib.Path:
    """The configuration a client of the runtime configured by `dds_section`
    (runtime.yaml's dds:) uses: the loopback one for scope loopback, else
    the file dds.config names (relative to runtime_yaml's folder)."""
    if dds_section.get("scope", "loopback") == "loopback":
        return loopback_dds_config()
    path = pathlib.Path(dds_section["config"])
    return path if path.is_absolute() else (pathlib.Path(runtime_yaml).parent / path).resolve()
