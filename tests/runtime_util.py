"""Helpers for the tests that run build/bin/svsdp-runtime as a real process."""
import json
import os
import pathlib
import signal
import subprocess

import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
RUNTIME = ROOT / "build" / "bin" / "svsdp-runtime"
CONFIGS = ROOT / "configs"


def domain_id() -> int:
    """A DDS domain of this test process's own (parallel runs do not meet)."""
    return 1 + os.getpid() % 200


def write_config(tmp_path: pathlib.Path, edits: dict | None = None, name: str = "runtime.yaml") -> pathlib.Path:
    """configs/runtime.yaml with its file references made absolute, DDS on a
    domain of its own, and `edits` {(section, key): value} applied (a value
    replaces the quantity's value, or the plain value)."""
    doc = yaml.safe_load((CONFIGS / "runtime.yaml").read_text())
    for section, key in (("io", "dbc"), ("sim", "plant"), ("controller", "plant"), ("controller", "config"),
                         ("dds", "config")):
        value = doc[section][key]
        if value:
            doc[section][key] = str(CONFIGS / value)
    doc["program"] = str(CONFIGS / doc["program"])
    doc["dds"]["domain_id"]["value"] = domain_id()
    for (section, key), value in (edits or {}).items():
        node = doc[section]
        if isinstance(node.get(key), dict) and "value" in node[key]:
            node[key]["value"] = value
        else:
            node[key] = value
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def run_runtime(args, timeout=120, **kwargs):
    return subprocess.run([str(RUNTIME), *args], capture_output=True, text=True, timeout=timeout, **kwargs)


def start_runtime(args, **kwargs):
    return subprocess.Popen([str(RUNTIME), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            **kwargs)


def stop(proc, sig=signal.SIGTERM, timeout=30):
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


def summary(path: pathlib.Path) -> dict:
    return json.loads(path.read_text())
