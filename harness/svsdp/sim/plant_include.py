"""`include:` for plant YAML files: fragments whose quantities override the base.

A plant YAML may start with

    include: [identified-2025-06.yaml]        # or one file name as a string

Each fragment (a path relative to the including file) has the base's layout,
section -> key -> {value, unit, status, ref, note}, and may itself include
further fragments. Its quantities replace the base's nodes whole (value,
unit, status, ref and note), in the order listed, later ones winning; a
fragment key that is not a quantity of the base is an error (a misspelt key
would otherwise be silently ignored), and so is an include cycle. The merged
document is what svsdp.sim.plant.load_params checks against the parameter table.

merged_document(path) is a drop-in for config.load_yaml(path) in
svsdp.sim.plant.load_params (a file without `include:` reads the same).
"""
from __future__ import annotations

import copy
import pathlib

import yaml

from .. import config

INCLUDE_KEY = "include"


def merged_document(path: str | pathlib.Path, _stack: tuple = ()) -> dict:
    """The YAML document at `path` with its includes merged in (the
    `include` key removed)."""
    path = pathlib.Path(path)
    resolved = path.resolve()
    if resolved in _stack:
        chain = " -> ".join(str(p) for p in (*_stack, resolved))
        raise config.ConfigError(path, INCLUDE_KEY, f"include cycle: {chain}")
    doc = config.load_yaml(path)
    includes = doc.pop(INCLUDE_KEY, None)
    if includes is None:
        return doc
    if isinstance(includes, str):
        includes = [includes]
    if not isinstance(includes, list) or not all(isinstance(item, str) and item for item in includes):
        raise config.ConfigError(path, INCLUDE_KEY, f"expected a file name or a list of file names, got {includes!r}")
    for item in includes:
        fragment_path = path.parent / item
        fragment = merged_document(fragment_path, (*_stack, resolved))
        doc = merge(doc, fragment, fragment_path)
    return doc


def merge(base: dict, fragment: dict, fragment_file) -> dict:
    """A copy of `base` with every quantity of `fragment` replacing the
    base's node of the same dotted key."""
    out = copy.deepcopy(base)
    for dotted, node in config.iter_quantities(fragment):
        if not isinstance(node, dict) or "value" not in node:
            raise config.ConfigError(fragment_file, dotted, f"expected a quantity {{value, unit, ...}}, got {node!r}")
        parent = out
        parts = dotted.split(".")
        for part in parts[:-1]:
            child = parent.get(part) if isinstance(parent, dict) else None
            if not isinstance(child, dict):
                raise config.ConfigError(fragment_file, dotted, "not a quantity of the including file")
            parent = child
        target = parent.get(parts[-1])
        if not (isinstance(target, dict) and "value" in target):
            raise config.ConfigError(fragment_file, dotted, "not a quantity of the including file")
        parent[parts[-1]] = copy.deepcopy(node)
    return out


def load_params(path: str | pathlib.Path, overrides: dict | None = None) -> dict:
    """svsdp.sim.plant.load_params for a plant YAML with includes, until
    plant.load_params reads through merged_document itself: the merged
    document goes through plant.load_params (the parameter-table check) from a
    temporary file, and its errors name the including file."""
    import tempfile

    from . import plant

    doc = merged_document(path)
    with tempfile.TemporaryDirectory() as tmp:
        merged = pathlib.Path(tmp) / pathlib.Path(path).name
        merged.write_text(yaml.safe_dump(doc, sort_keys=False))
        try:
            return plant.load_params(merged, overrides)
        except config.ConfigError as exc:
            raise config.ConfigError(path, exc.key, exc.reason + " (after merging the includes)") from None


def write_merged(base: str | pathlib.Path, fragments: list, out: str | pathlib.Path) -> dict:
    """Merge fragment files into a base plant YAML and write the result as
    one standalone file (comments are not kept); returns the document."""
    doc = merged_document(base)
    for fragment in fragments:
        doc = merge(doc, merged_document(fragment), fragment)
    pathlib.Path(out).write_text(f"# {pathlib.Path(base).name} merged with "
                                 f"{', '.join(pathlib.Path(f).name for f in fragments)}\n"
                                 + yaml.safe_dump(doc, sort_keys=False))
    return doc
