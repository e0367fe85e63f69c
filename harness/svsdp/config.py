"""YAML configuration with units: loading, checking, errors that point.

A quantity in a config file is a mapping with at least `value` and `unit`;
the unit must be the one the schema expects (SI, as written in the plant's
parameter table). Any problem raises ConfigError naming the file, the dotted
key and the reason."""
from __future__ import annotations

import math
import pathlib
from typing import Any, Iterator

import yaml

QUANTITY_KEYS = {"value", "unit", "status", "ref", "note"}
STATUSES = {"source", "derived", "inferred", "assumed", "design"}


class ConfigError(ValueError):
    """A configuration problem: file, dotted key, reason."""

    def __init__(self, file: str | pathlib.Path, key: str, reason: str):
        self.file, self.key, self.reason = str(file), key, reason
        super().__init__(f"{file}: {key}: {reason}")


def load_yaml(path: str | pathlib.Path) -> dict:
    path = pathlib.Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ConfigError(path, "(file)", "file not found") from None
    except yaml.YAMLError as exc:
        raise ConfigError(path, "(file)", f"not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(path, "(file)", "top level must be a mapping")
    return data


def iter_quantities(tree: dict, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """Yield (dotted key, node) for every leaf quantity of a nested mapping.

    A node is a quantity when it has a `value` key; anything else that is not
    a mapping is yielded as is so the caller can reject it."""
    for key, node in tree.items():
        dotted = f"{prefix}{key}"
        if isinstance(node, dict) and "value" not in node and "unit" not in node:
            yield from iter_quantities(node, dotted + ".")
        else:
            yield dotted, node


def quantity(file, key: str, node: Any, unit: str, *, length: int | None = None,
             require_status: bool = False) -> float | list[float]:
    """Check one quantity node against the expected unit; return its value."""
    if not isinstance(node, dict):
        raise ConfigError(file, key, f"expected a mapping with value and unit '{unit}', got {node!r}")
    unknown = set(node) - QUANTITY_KEYS
    if unknown:
        raise ConfigError(file, key, f"unknown field(s) {sorted(unknown)}; allowed {sorted(QUANTITY_KEYS)}")
    if "unit" not in node:
        raise ConfigError(file, key, f"missing unit (expected '{unit}')")
    if str(node["unit"]) != unit:
        raise ConfigError(file, key, f"unit '{node['unit']}' given, expected '{unit}'")
    if "value" not in node:
        raise ConfigError(file, key, f"missing value (unit '{unit}')")
    if require_status:
        status = node.get("status")
        if status not in STATUSES:
            raise ConfigError(file, key, f"status {status!r} given, expected one of {sorted(STATUSES)}")
    value = node["value"]
    if length is None:
        return _number(file, key, value, unit)
    if not isinstance(value, list) or len(value) != length:
        raise ConfigError(file, key, f"expected a list of {length} numbers in '{unit}', got {value!r}")
    return [_number(file, f"{key}[{i}]", v, unit) for i, v in enumerate(value)]


def _number(file, key: str, value: Any, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ConfigError(file, key, f"value {value!r} is not a number ({unit})")
    try:
        number = float(value)
    except ValueError:
        raise ConfigError(file, key, f"value {value!r} is not a number ({unit})") from None
    if not math.isfinite(number):
        raise ConfigError(file, key, f"value {value!r} is not finite ({unit})")
    return number


def parse_overrides(items: list[str] | None) -> dict[str, dict[str, Any]]:
    """`--set DOC.dotted.key=value` items -> {DOC: {dotted.key: value}}.
    DOC is the document: plant, controller or scenario. Values are YAML
    scalars or lists (`0.8`, `[0, 1]`)."""
    out: dict[str, dict[str, Any]] = {}
    for item in items or []:
        if "=" not in item or "." not in item.split("=", 1)[0]:
            raise ConfigError("--set", item, "expected DOC.dotted.key=value, e.g. controller.estimates.friction_scale=0.8")
        key, text = item.split("=", 1)
        doc, dotted = key.split(".", 1)
        out.setdefault(doc, {})[dotted] = yaml.safe_load(text)
    return out


def parse_perturb(items: list[str] | None) -> dict[str, Any]:
    """`--perturb dotted.plant.key=value` items -> {dotted.key: value}: the
    plant simulated apart from the one the controller is designed on
    (svsdp.sim.run.run_scenario). Values as for --set."""
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, text = item.partition("=")
        if not sep or not key or key.startswith("plant."):
            raise ConfigError("--perturb", item, "expected KEY=VALUE, KEY a configs/plant.yaml key without "
                                                 "'plant.' (e.g. fluid.bulk_modulus_oil=6.1e8)")
        out[key] = yaml.safe_load(text)
    return out


def load_checked(path: str | pathlib.Path, expected: dict[str, str], overrides: dict | None = None) -> dict[str, float]:
    """A config file of quantities only: overrides {dotted.key: value} applied
    first, then every key known to `expected` {key: unit}, its unit and
    status checked, none missing."""
    doc = apply_overrides(load_yaml(path), overrides or {}, path)
    values = {}
    for key, node in iter_quantities(doc):
        if key not in expected:
            raise ConfigError(path, key, f"unknown key; known: {', '.join(sorted(expected))}")
        values[key] = quantity(path, key, node, expected[key], require_status=True)
    missing = sorted(set(expected) - set(values))
    if missing:
        raise ConfigError(path, missing[0], f"missing (unit '{expected[missing[0]]}')")
    return values


def apply_overrides(tree: dict, overrides: dict[str, Any], file) -> dict:
    """Set the `value` of each dotted key in a (copied) config tree. A key
    that is not a quantity of the tree is an error."""
    import copy

    tree = copy.deepcopy(tree)
    for dotted, value in overrides.items():
        node = tree
        parts = dotted.split(".")
        for part in parts:
            if not isinstance(node, dict) or part not in node:
                raise ConfigError(file, dotted, "--set: no such key in this file")
            node = node[part]
        if isinstance(node, dict) and "value" in node:
            node["value"] = value
        else:
            parent = tree
            for part in parts[:-1]:
                parent = parent[part]
            if isinstance(node, dict):
                raise ConfigError(file, dotted, "--set: not a single value")
            parent[parts[-1]] = value
    return tree
