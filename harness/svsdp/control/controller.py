"""The C99 controller (svsdp_controller) designed from the plant parameters."""
from __future__ import annotations

import math
import pathlib

from . import lib as libmod

HOLD_PHASES = ("OFF", "CLOSING", "HELD", "OPENING")


# the library's own name tables (svsdp/supervisor.h)
_ffi, _lib = libmod.load("double")


def _names(count: int, name_of) -> list[str]:
    return [_ffi.string(name_of(i)).decode() for i in range(count)]


STATES = _names(_lib.SVSDP_STATE_COUNT, _lib.svsdp_state_name)
REQUESTS = {name: i for i, name in enumerate(_names(_lib.SVSDP_REQUEST_COUNT, _lib.svsdp_request_name))}
REFUSALS = _names(_lib.SVSDP_REFUSAL_COUNT, _lib.svsdp_refusal_name)
FAULTS = _names(_lib.SVSDP_FAULT_COUNT, _lib.svsdp_fault_name)
STOP0_ONLY = _lib.SVSDP_FAULTS_STOP0_ONLY
DRIVE_ENABLED = _lib.SVSDP_DRIVE_ENABLED
DRIVE_LIMIT = _lib.SVSDP_DRIVE_LIMIT
# controller.yaml fault_reaction.<fault> -> the fault's name
FAULT_REACTIONS = {f"fault_reaction.{name.lower()}": name for name in FAULTS}


def fault_names(bits: int) -> list[str]:
    return [name for i, name in enumerate(FAULTS) if bits & (1 << i)]


def config_table() -> list[dict]:
    """controller.yaml's key table from the hosted layer: key, unit, min,
    max, flags, store, offset, count."""
    from ..sim import documents
    return documents.table(_lib.SVSDP_DOC_CONTROLLER)


def values_from_config(config) -> dict[str, float]:
    """svsdp_controller_config_t as {controller.yaml key: value}."""
    from ..sim import documents
    return documents.to_dict(config_table(), config)


def config_from_values(values: dict[str, float]):
    """{controller.yaml key: value} as a new svsdp_controller_config_t, its
    fault reactions' masks made and checked by the hosted layer."""
    from ..sim import documents
    config = _ffi.new("svsdp_controller_config_t *")
    documents.fill(config_table(), config, values)
    err = documents.new_error()
    if _lib.svsdp_config_fault_reactions(config, b"controller.yaml", err) != 0:
        documents.raise_config_error(err)
    return config


def load_config(path: str | pathlib.Path, overrides: dict | None = None) -> dict[str, float]:
    """configs/controller.yaml through the hosted loader the runtime uses
    (svsdp_config_load_controller: every key, unit, range and fault
    reaction checked); overrides {dotted.key: value} first."""
    from ..sim import documents
    return values_from_config(documents.load(_lib.svsdp_config_load_controller, path, overrides,
                                             "svsdp_controller_config_t *"))


def _copy_struct(ffi, dst, src) -> None:
    """Copy a flat struct of scalars and arrays field by field (between the
    double and the float build)."""
    for name, field in ffi.typeof(dst).item.fields if ffi.typeof(dst).kind == "pointer" else ffi.typeof(dst).fields:
        if field.type.kind == "array":
            for i in range(field.type.length):
                getattr(dst, name)[i] = getattr(src, name)[i]
        else:
            setattr(dst, name, getattr(src, name))


class Controller:
    """svsdp_controller with gains from svsdp_design; one instance, one state."""

    def __init__(self, plant_params: dict, controller_values: dict, real: str = "double"):
        self.ffi, self.lib = libmod.load(real)
        ffi, lib = self.ffi, self.lib
        self.real = real
        self.model = ffi.new("svsdp_design_model_t *")
        self.params = ffi.new("svsdp_controller_params_t *")
        self.report_c = ffi.new("svsdp_design_report_t *")
        # the design runs in the hosted layer (double build), as the
        # runtime's; a float controller takes the same design, converted
        self.config = config_from_values(controller_values)
        self.targets = self.config.targets
        from ..sim import documents
        from ..sim.plant import params_struct
        err = documents.new_error()
        params = _ffi.new("svsdp_controller_params_t *") if real != "double" else self.params
        model = _ffi.new("svsdp_design_model_t *") if real != "double" else self.model
        report = _ffi.new("svsdp_design_report_t *") if real != "double" else self.report_c
        plant = params_struct(plant_params)
        if _lib.svsdp_design_from_config(plant, b"plant.yaml", self.config, b"controller.yaml", model, params,
                                         report, err) != 0:
            documents.raise_config_error(err)
        if real != "double":  # the float build designs from the same model and targets, converted
            _copy_struct(ffi, self.model, model)
            self.targets = ffi.new("svsdp_design_targets_t *")
            _copy_struct(ffi, self.targets, self.config.targets)
            if lib.svsdp_design(self.model, self.targets, self.params, self.report_c) != lib.SVSDP_OK:
                raise ValueError(f"controller design ({real}) refused the parameters")
        self.state = ffi.new("svsdp_controller_state_t *")
        self.inputs = ffi.new("svsdp_controller_inputs_t *")
        self.outputs = ffi.new("svsdp_controller_outputs_t *")

    @property
    def report(self) -> dict:
        r = self.report_c
        return {name: getattr(r, name) for name in dir(r)}

    def reset(self, x0_m: float) -> None:
        self.outputs.drive_enable = 0
        rc = self.lib.svsdp_controller_init(self.params, self.state, x0_m)
        if rc != self.lib.SVSDP_OK:
            raise ValueError(f"svsdp_controller_init failed (code {rc})")

    def step(self, x_m, pA_Pa, pB_Pa, wm_radps, dt_s, request: str = "none", target_m: float = math.nan,
             external_faults: int = 0, stale: int = 0, drive_status: int | None = None, held: int = 0,
             force_N: float = math.nan, load_limit_N: float | None = None):
        """One cycle. drive_status None: a drive whose power stage follows
        its enable command at once and never faults (the simulated one).
        stale, held: SVSDP_STALE_* bits (supervisor.h). force_N: the
        setpoint of a "force" request (N); load_limit_N: the load limit
        (N), None for none."""
        i = self.inputs
        i.x_m, i.pA_Pa, i.pB_Pa, i.wm_radps, i.dt_s = x_m, pA_Pa, pB_Pa, wm_radps, dt_s
        i.request = REQUESTS[request]
        i.target_m = target_m
        i.force_N = force_N
        i.load_limit_active = 0 if load_limit_N is None else 1
        i.load_limit_N = 0.0 if load_limit_N is None else load_limit_N
        i.external_faults = external_faults
        i.stale = stale
        i.held = held
        i.drive_status = (DRIVE_ENABLED if self.outputs.drive_enable else 0) if drive_status is None else drive_status
        self.lib.svsdp_controller_step(self.params, self.state, i, self.outputs)
        return self.outputs
