"""The spread of a sweep (configs/spreads/*.yaml): which plant and scenario
values vary, with which distribution over which range, checked against the
key tables before anything runs; and the draws of N samples from a seed.

    plant:                       # keys of configs/plant.yaml (svsdp_config_table)
      fluid.bulk_modulus_oil: {distribution: uniform, low: 5.25e8, high: 9.75e8, unit: Pa, ref: ..., note: ...}
      mechanics.stribeck_friction: {distribution: tied, to: mechanics.coulomb_friction, offset: 50.0, unit: N, ref: ...}
    scenario:                    # scenario inputs (SCENARIO_KEYS)
      load_force: {distribution: uniform, low: -2.0e4, high: 2.0e4, unit: N, ref: ...}

distribution: uniform (low, high), log-uniform (low > 0, high: its log is
uniform), normal (mean, std, truncated to low, high: both required), tied
(the value of the entry `to` of the same section plus `offset`, same unit:
a derived value such as the Stribeck peak above the Coulomb friction).
`unit` must be the key table's; the range [low, high] (tied: the range of
`to` shifted by the offset) must lie inside the key's valid range. Every
problem is a ConfigError naming the file, the key, the value and its unit.
"""
from __future__ import annotations

import dataclasses
import math
import pathlib

import numpy as np

from .. import config

DISTRIBUTIONS = ("uniform", "log-uniform", "normal", "tied")
SECTIONS = ("plant", "scenario")
FIELDS = {"distribution", "low", "high", "mean", "std", "to", "offset", "unit", "ref", "note"}
NEEDS = {"uniform": ("low", "high"), "log-uniform": ("low", "high"), "normal": ("mean", "std", "low", "high"),
         "tied": ("to",)}
TOP_KEYS = {"description", "plant", "scenario"}

# the scenario section's keys: unit, what a value does (svsdp.sweep.sample)
SCENARIO_KEYS = {
    "load_force": ("N", "a static load for the whole run: scenario.inputs.load_force.points = [[0.0, F]]"),
    "trajectory.v_max": ("m/s", "the trajectory's speed limit: controller.trajectory.v_max (a design target: "
                                "each value is its own design)"),
}


@dataclasses.dataclass(frozen=True)
class Range:
    """A key's valid values: [low, high], low itself excluded when low_open."""
    unit: str
    low: float
    high: float
    low_open: bool = False

    def contains(self, value: float) -> bool:
        return (value > self.low if self.low_open else value >= self.low) and value <= self.high

    def __str__(self) -> str:
        return f"{'(' if self.low_open else '['}{self.low:.10g}, {self.high:.10g}] {self.unit}"


@dataclasses.dataclass(frozen=True)
class Entry:
    """One varied value: section (plant or scenario), key within it."""
    section: str
    key: str
    unit: str
    distribution: str
    low: float = math.nan
    high: float = math.nan
    mean: float = math.nan
    std: float = math.nan
    to: str = ""
    offset: float = 0.0
    ref: str = ""
    note: str = ""

    @property
    def name(self) -> str:
        """section.key, e.g. plant.fluid.bulk_modulus_oil."""
        return f"{self.section}.{self.key}"

    @property
    def column(self) -> str:
        """The samples table's column: name and unit, e.g. 'plant.fluid.bulk_modulus_oil [Pa]'."""
        return f"{self.name} [{self.unit}]"


@dataclasses.dataclass(frozen=True)
class Spread:
    path: pathlib.Path
    entries: tuple[Entry, ...]
    description: str = ""

    def entry(self, name: str) -> Entry:
        return next(e for e in self.entries if e.name == name)

    @property
    def drawn(self) -> tuple[Entry, ...]:
        """The entries drawn from the generator (not tied), in file order."""
        return tuple(e for e in self.entries if e.distribution != "tied")

    def draw(self, n: int, seed: int) -> dict[str, np.ndarray]:
        """n samples: {entry name: n values}. One matrix of uniforms
        numpy.random.default_rng(seed).random((n, len(drawn))), row i for
        sample i, each column through its distribution's inverse CDF: sample
        i is the same in a sweep of any n > i."""
        from scipy import stats

        u = np.random.default_rng(seed).random((n, len(self.drawn)))
        values = {}
        for j, e in enumerate(self.drawn):
            if e.distribution == "uniform":
                x = e.low + (e.high - e.low) * u[:, j]
            elif e.distribution == "log-uniform":
                x = np.exp(math.log(e.low) + (math.log(e.high) - math.log(e.low)) * u[:, j])
            else:   # normal, truncated to [low, high]
                a, b = (e.low - e.mean) / e.std, (e.high - e.mean) / e.std
                x = stats.truncnorm.ppf(u[:, j], a, b, loc=e.mean, scale=e.std)
            values[e.name] = np.clip(x, e.low, e.high)   # exp(log(high)) may be high + 1 ulp
        for e in self.entries:
            if e.distribution == "tied":
                values[e.name] = values[f"{e.section}.{e.to}"] + e.offset
        return {e.name: values[e.name] for e in self.entries}


def plant_ranges() -> dict[str, Range]:
    """configs/plant.yaml's scalar keys and their valid ranges (the hosted
    layer's table, svsdp_config_table)."""
    from ..sim import documents
    return {row["key"]: Range(row["unit"], row["min"], row["max"], bool(row["flags"] & documents.lib.SVSDP_KEY_MIN_OPEN))
            for row in documents.table(documents.lib.SVSDP_DOC_PLANT) if row["count"] == 1}


def scenario_ranges(plant_params: dict) -> dict[str, Range]:
    """The scenario section's keys and their valid ranges: a load the
    cylinder can hold at the relief setting on the piston side (|F| <=
    p_relief A_A), and controller.yaml's range of trajectory.v_max."""
    from ..sim import documents
    area_a_m2 = math.pi / 4 * plant_params["cylinder.piston_diameter"] ** 2
    f_max_N = plant_params["relief_valves.setting"] * area_a_m2
    rows = {row["key"]: row for row in documents.table(documents.lib.SVSDP_DOC_CONTROLLER)}
    v = rows["trajectory.v_max"]
    assert v["unit"] == SCENARIO_KEYS["trajectory.v_max"][0]
    return {"load_force": Range("N", -f_max_N, f_max_N),
            "trajectory.v_max": Range(v["unit"], v["min"], v["max"], bool(v["flags"] & documents.lib.SVSDP_KEY_MIN_OPEN))}


def load(path: str | pathlib.Path, plant_params: dict) -> Spread:
    """A spread file, every entry checked (plant_params: the nominal plant,
    for the scenario section's load range); ConfigError naming the file,
    the key, the value and its unit."""
    path = pathlib.Path(path)
    doc = config.load_yaml(path)
    unknown = set(doc) - TOP_KEYS
    if unknown:
        raise config.ConfigError(path, sorted(unknown)[0], f"unknown section; expected {', '.join(sorted(TOP_KEYS))}")
    tables = {"plant": plant_ranges(), "scenario": scenario_ranges(plant_params)}
    entries = []
    for section in SECTIONS:
        nodes = doc.get(section) or {}
        if not isinstance(nodes, dict):
            raise config.ConfigError(path, section, "expected a mapping {key: {distribution, low, high, unit, ref}}")
        for key, node in nodes.items():
            entries.append(_entry(path, section, str(key), node, tables[section]))
    if not entries:
        raise config.ConfigError(path, "(file)", "no entries: nothing to vary (sections plant:, scenario:)")
    spread = Spread(path, tuple(entries), str(doc.get("description", "")))
    for e in spread.entries:
        if e.distribution == "tied":
            _check_tie(path, spread, e, tables[e.section][e.key])
    return spread


def _entry(path, section: str, key: str, node, ranges: dict[str, Range]) -> Entry:
    name = f"{section}.{key}"
    if key not in ranges:
        known = ("a scalar key of configs/plant.yaml (e.g. fluid.bulk_modulus_oil)" if section == "plant"
                 else ", ".join(sorted(SCENARIO_KEYS)))
        raise config.ConfigError(path, name, f"unknown {section} key {key!r}; expected {known}")
    valid = ranges[key]
    if not isinstance(node, dict):
        raise config.ConfigError(path, name, f"expected a mapping with distribution, low, high, unit '{valid.unit}', "
                                             f"ref; got {node!r}")
    extra = set(node) - FIELDS
    if extra:
        raise config.ConfigError(path, name, f"unknown field(s) {sorted(extra)}; allowed {sorted(FIELDS)}")
    if "unit" not in node:
        raise config.ConfigError(path, name, f"missing unit (expected '{valid.unit}')")
    if str(node["unit"]) != valid.unit:
        raise config.ConfigError(path, name, f"unit '{node['unit']}' given, expected '{valid.unit}' (the key table's)")
    if not str(node.get("ref", "")).strip():
        raise config.ConfigError(path, name, "missing ref: where this spread comes from")
    dist = node.get("distribution")
    if dist not in DISTRIBUTIONS:
        raise config.ConfigError(path, name, f"distribution {dist!r} unknown; expected one of {', '.join(DISTRIBUTIONS)}")
    for field in NEEDS[dist]:
        if field not in node:
            raise config.ConfigError(path, name, f"distribution {dist} needs {', '.join(NEEDS[dist])}: "
                                                 f"{field} missing ({valid.unit})")
    if dist == "tied":
        offset = config._number(path, f"{name}.offset", node.get("offset", 0.0), valid.unit)
        return Entry(section, key, valid.unit, dist, to=str(node["to"]), offset=offset,
                     ref=str(node["ref"]), note=str(node.get("note", "")))
    unit = valid.unit
    num = {f: config._number(path, f"{name}.{f}", node[f], unit) for f in ("low", "high", "mean", "std") if f in node}
    low, high = num["low"], num["high"]
    if low > high:
        raise config.ConfigError(path, name, f"low {low:.10g} {unit} > high {high:.10g} {unit}")
    for field, value in (("low", low), ("high", high)):
        if not valid.contains(value):
            raise config.ConfigError(path, name, f"{field} {value:.10g} {unit} outside the key's valid range {valid}")
    if dist == "log-uniform" and not low > 0.0:
        raise config.ConfigError(path, name, f"log-uniform needs low > 0, got {low:.10g} {unit}")
    if dist == "normal":
        if not num["std"] > 0.0:
            raise config.ConfigError(path, name, f"std {num['std']:.10g} {unit} must be > 0")
        if not low <= num["mean"] <= high:
            raise config.ConfigError(path, name, f"mean {num['mean']:.10g} {unit} outside [low, high] = "
                                                 f"[{low:.10g}, {high:.10g}] {unit}")
    return Entry(section, key, unit, dist, low=low, high=high, mean=num.get("mean", math.nan),
                 std=num.get("std", math.nan), ref=str(node["ref"]), note=str(node.get("note", "")))


def _check_tie(path, spread: Spread, e: Entry, valid: Range) -> None:
    source = next((s for s in spread.entries if s.section == e.section and s.key == e.to), None)
    if source is None or source.distribution == "tied":
        raise config.ConfigError(path, e.name, f"to: {e.to!r} is not a drawn {e.section} entry of this file")
    if source.unit != e.unit:
        raise config.ConfigError(path, e.name, f"unit '{e.unit}' differs from the unit '{source.unit}' of {source.name}")
    for field, value in (("low", source.low + e.offset), ("high", source.high + e.offset)):
        if not valid.contains(value):
            raise config.ConfigError(path, e.name, f"{field} {value:.10g} {e.unit} ({source.name} {field} + offset "
                                                   f"{e.offset:.10g} {e.unit}) outside the key's valid range {valid}")
