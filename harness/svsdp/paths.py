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
