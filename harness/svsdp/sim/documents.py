"""The configuration documents through the hosted layer's one loader
(hosted/include/svsdp_hosted/config.h, program.h): the plant, controller
and scenario files as the runtime reads them, --set overrides included, and
its errors as ConfigError."""
from __future__ import annotations

import pathlib

from .. import config
from ..control.lib import load as _load_native

ffi, lib = _load_native("double")


def _override_items(overrides: dict | None) -> tuple[list, object, int]:
    """--set overrides {dotted.key: value} as svsdp_config_override_t[]
    (values as text), with the cdata that keeps the strings alive."""
    texts = []
    for key, value in (overrides or {}).items():
        if isinstance(value, (list, tuple)):
            text = "[" + ", ".join(repr(float(v)) for v in value) + "]"
        elif isinstance(value, bool):
            text = str(value).lower()
        elif isinstance(value, (int, float)):
            text = repr(float(value))
        else:
            text = str(value)
        texts.append((ffi.new("char[]", str(key).encode()), ffi.new("char[]", text.encode())))
    items = ffi.new("svsdp_config_override_t[]", max(1, len(texts)))
    for i, (key, text) in enumerate(texts):
        items[i].key, items[i].value = key, text
    return texts, items, len(texts)


def raise_config_error(err) -> None:
    """A failed hosted call's svsdp_config_error_t as ConfigError."""
    raise config.ConfigError(ffi.string(err.file).decode(), ffi.string(err.key).decode() or "(file)",
                             ffi.string(err.reason).decode())


def new_error():
    return ffi.new("svsdp_config_error_t *")


def load(loader, path: str | pathlib.Path, overrides: dict | None, ctype: str):
    """loader(path, overrides, n, out, err) into a new `ctype` (e.g.
    "svsdp_plant_params_t *"); ConfigError naming file, key and reason."""
    _keep, items, n = _override_items(overrides)
    out = ffi.new(ctype)
    err = new_error()
    if loader(str(path).encode(), items, n, out, err) != 0:
        raise_config_error(err)
    return out


def table(doc: int) -> list[dict]:
    """Document doc's key table (svsdp_config_table): key, unit, min, max,
    flags, store, offset, count."""
    count = ffi.new("size_t *")
    rows = lib.svsdp_config_table(doc, count)
    return [{"key": ffi.string(r.key).decode(), "unit": ffi.string(r.unit).decode(), "min": r.min, "max": r.max,
             "flags": r.flags, "store": r.store, "offset": r.offset, "count": r.count}
            for r in (rows[i] for i in range(count[0]))]


_STORED = {lib.SVSDP_STORE_DOUBLE: "double *", lib.SVSDP_STORE_REAL: "svsdp_real *", lib.SVSDP_STORE_INT: "int *"}


def _field(cdata, row):
    return ffi.cast(_STORED[row["store"]], ffi.cast("char *", cdata) + row["offset"])


def to_dict(rows: list[dict], cdata) -> dict:
    """A loaded struct as {dotted key: value} by its document's table
    (lists for table quantities)."""
    values = {}
    for row in rows:
        data = _field(cdata, row)
        values[row["key"]] = [data[k] for k in range(row["count"])] if row["count"] > 1 else float(data[0])
    return values


def fill(rows: list[dict], cdata, values: dict) -> None:
    """The reverse of to_dict: values {dotted key: value} into the struct."""
    for row in rows:
        value, data = values[row["key"]], _field(cdata, row)
        for k, v in enumerate(value if row["count"] > 1 else [value]):
            data[k] = v
