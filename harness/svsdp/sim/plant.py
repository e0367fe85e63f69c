"""The C++ plant simulator through its cffi binding."""
from __future__ import annotations

import math
import pathlib

import numpy as np

from . import documents
from .cstruct import dtype_of
# the plant lives in the double build's native module, with the library
# and the hosted layer (configuration, design, rollout)
from .documents import ffi, lib

ERRORS = {
    lib.SVSDP_PLANT_E_NULL: "null pointer",
    lib.SVSDP_PLANT_E_PARAM: "parameter out of range",
    lib.SVSDP_PLANT_E_INPUT: "input NaN/inf or out of range",
    lib.SVSDP_PLANT_E_STEP: "step size out of range",
    lib.SVSDP_PLANT_E_DIVERGED: "integration diverged",
}

STATE_NAMES = ["x_m", "xdot_mps", "pA_Pa", "pB_Pa", "pm2_Pa", "valve_a_pos", "valve_a_rate_ps",
               "valve_b_pos", "valve_b_rate_ps", "wm_radps", "wm_dot_radps2", "p_line_a_Pa", "p_line_b_Pa",
               "hold_a_state", "hold_b_state"]   # PVLH spool (1) or POCV pilot pressure (Pa)
# configs/plant.yaml load_hold.concept, in the order of SVSDP_PLANT_HOLD_*
HOLD_CONCEPTS = tuple(ffi.string(lib.svsdp_config_hold_concept_name(c)).decode()
                      for c in range(lib.SVSDP_PLANT_HOLD_PVLH + 1))
CONCEPT_KEY = "load_hold.concept"


class PlantError(RuntimeError):
    def __init__(self, code: int, what: str):
        self.code = code
        super().__init__(f"{what}: {ERRORS.get(code, 'error')} (code {code})")


def param_table() -> list[dict]:
    """The plant document's table (hosted/: SVSDP_DOC_PLANT): name, unit,
    min, max, offset, count."""
    return [dict(row, name=row["key"]) for row in documents.table(lib.SVSDP_DOC_PLANT)]


def params_to_dict(raw) -> dict[str, float | list[float] | str]:
    """svsdp_plant_params_t as {plant.yaml key: value} (lists for tables)."""
    values = documents.to_dict(param_table(), raw)
    values[CONCEPT_KEY] = HOLD_CONCEPTS[raw.load_hold_concept]
    return values


def params_struct(params: dict, source: str = "parameters"):
    """{plant.yaml key: value} as a new svsdp_plant_params_t."""
    raw = ffi.new("svsdp_plant_params_t *")
    documents.fill(param_table(), raw, params)
    concept = params.get(CONCEPT_KEY, "none")
    if concept not in HOLD_CONCEPTS:
        raise ValueError(f"{source}: plant parameter '{CONCEPT_KEY}' = {concept!r} is not one of "
                         f"{', '.join(HOLD_CONCEPTS)}")
    raw.load_hold_concept = HOLD_CONCEPTS.index(concept)
    return raw


def load_params(path: str | pathlib.Path, overrides: dict | None = None) -> dict[str, float | list[float]]:
    """A plant YAML with its `include:` fragments, through the one loader the
    runtime uses too (svsdp_config_load_plant: units, ranges, status and the
    plant's own checks); overrides {dotted.key: value} replace values first."""
    return params_to_dict(documents.load(lib.svsdp_config_load_plant, path, overrides, "svsdp_plant_params_t *"))


OUTPUT_DTYPE = dtype_of(ffi, "svsdp_plant_outputs_t")
INPUT_DTYPE = dtype_of(ffi, "svsdp_plant_inputs_t")


class Plant:
    """One plant: constant model plus one mutable state (MuJoCo style)."""

    def __init__(self, params: dict[str, float | list[float]], source: str = "parameters"):
        self.params = dict(params)
        self._raw = params_struct(self.params, source)
        self.model = ffi.new("svsdp_plant_model_t *")
        err = ffi.new("char[256]")
        rc = lib.svsdp_plant_create(self.model, self._raw, err, 256)
        if rc != lib.SVSDP_PLANT_OK:
            raise ValueError(f"{source}: {ffi.string(err).decode()}")
        self.state = ffi.new("svsdp_plant_state_t *")
        self._held = ffi.new("svsdp_plant_inputs_t *")
        self.dt_s = float(self.params["integration.step"])
        self.reset(0.0, self.params["fluid.tank_pressure"], self.params["fluid.tank_pressure"])

    @classmethod
    def from_yaml(cls, path: str | pathlib.Path, overrides: dict | None = None) -> "Plant":
        return cls(load_params(path, overrides), source=str(path))

    @property
    def area_a_m2(self) -> float:
        return self.model.area_a_m2

    @property
    def area_b_m2(self) -> float:
        return self.model.area_b_m2

    def reset(self, x_m: float, pA_Pa: float, pB_Pa: float) -> None:
        rc = lib.svsdp_plant_reset(self.model, self.state, x_m, pA_Pa, pB_Pa)
        if rc != lib.SVSDP_PLANT_OK:
            raise PlantError(rc, f"reset(x={x_m} m, pA={pA_Pa} Pa, pB={pB_Pa} Pa)")

    @property
    def load_hold_concept(self) -> str:
        return HOLD_CONCEPTS[self._raw.load_hold_concept]

    def step(self, wm_ref_radps: float, valve_a_cmd: float, valve_b_cmd: float,
             load_force_N: float = 0.0, dt_s: float | None = None, hold_valve_a_cmd: float = 1.0,
             hold_valve_b_cmd: float = 1.0) -> int:
        """One step; returns the C return code (the state is unchanged on error).
        The hold valve commands matter only with load_hold.concept pvlh."""
        inputs = ffi.new("svsdp_plant_inputs_t *", (wm_ref_radps, valve_a_cmd, valve_b_cmd, load_force_N,
                                                    hold_valve_a_cmd, hold_valve_b_cmd))
        return lib.svsdp_plant_step(self.model, self.state, inputs, self.dt_s if dt_s is None else dt_s)

    def advance(self, wm_ref_radps: float, valve_a_cmd: float, valve_b_cmd: float, load_force_N: float,
                n_steps: int, hold_valve_a_cmd: float = 1.0, hold_valve_b_cmd: float = 1.0) -> None:
        """n_steps steps of the configured size with constant inputs (one
        control period); raises PlantError on a failed step."""
        inputs = self._held
        inputs.wm_ref_radps, inputs.valve_a_cmd, inputs.valve_b_cmd = wm_ref_radps, valve_a_cmd, valve_b_cmd
        inputs.load_force_N = load_force_N
        inputs.hold_valve_a_cmd, inputs.hold_valve_b_cmd = hold_valve_a_cmd, hold_valve_b_cmd
        rc = lib.svsdp_plant_advance(self.model, self.state, inputs, n_steps, self.dt_s)
        if rc != lib.SVSDP_PLANT_OK:
            raise PlantError(rc, f"step at t = {self.state.t_s:.6f} s")

    def rollout(self, inputs: np.ndarray, log_every: int = 1, dt_s: float | None = None) -> np.ndarray:
        """Run len(inputs) steps (a structured array of INPUT_DTYPE); return the
        outputs after every log_every-th step as a structured array."""
        inputs = np.ascontiguousarray(inputs, dtype=INPUT_DTYPE)
        n = len(inputs)
        log = np.zeros(n // log_every, dtype=OUTPUT_DTYPE)
        done = ffi.new("long *")
        rc = lib.svsdp_plant_rollout(
            self.model, self.state, ffi.cast("svsdp_plant_inputs_t *", ffi.from_buffer(inputs)), n,
            self.dt_s if dt_s is None else dt_s,
            ffi.cast("svsdp_plant_outputs_t *", ffi.from_buffer(log)), log_every, done)
        if rc != lib.SVSDP_PLANT_OK:
            raise PlantError(rc, f"rollout stopped at step {done[0]} (t = {self.state.t_s:.6f} s)")
        return log

    @property
    def outputs(self) -> dict[str, float]:
        out = self.state.out
        return {name: getattr(out, name) for name in OUTPUT_DTYPE.names}

    @property
    def state_vector(self) -> np.ndarray:
        return np.array([self.state.s[i] for i in range(lib.SVSDP_PLANT_NSTATE)])

    def bulk_modulus(self, p_Pa: float) -> float:
        return lib.svsdp_plant_bulk_modulus(self.model, p_Pa)

    def linearize(self, x_m: float, p0_Pa: float, direction: int = 1) -> dict:
        """The paper's reduced linear model at (x, p0); see docs/plant-model.md."""
        lin = ffi.new("svsdp_plant_linear_t *")
        rc = lib.svsdp_plant_linearize(self.model, x_m, p0_Pa, direction, lin)
        if rc != lib.SVSDP_PLANT_OK:
            raise PlantError(rc, f"linearize(x={x_m} m, p0={p0_Pa} Pa, direction={direction})")

        def mat(field, rows, cols):
            return np.array([[getattr(lin, field)[i][j] for j in range(cols)] for i in range(rows)])

        nx, nu, ny = lib.SVSDP_PLANT_LIN_NX, lib.SVSDP_PLANT_LIN_NU, lib.SVSDP_PLANT_LIN_NY
        return {"A": mat("A", nx, nx), "B": mat("B", nx, nu), "C": mat("C", ny, nx),
                "D": mat("D", ny, nu), "beta_Pa": lin.beta_Pa, "volume_a_m3": lin.volume_a_m3,
                "volume_b_m3": lin.volume_b_m3, "natural_frequency_Hz": lin.natural_frequency_Hz,
                "states": ["x_m", "xdot_mps", "pA_Pa", "pB_Pa", "wm_radps", "wm_dot_radps2",
                           "q_av_m3ps", "q_av_dot_m3ps2", "q_bv_m3ps", "q_bv_dot_m3ps2"],
                "inputs": ["wm_ref_radps", "q_av_ref_m3ps", "q_bv_ref_m3ps"],
                "outputs": ["x_m", "pA_Pa", "pB_Pa"]}


def hydraulic_natural_frequency_Hz(A: np.ndarray) -> float:
    """Natural frequency of the hydraulic-mechanical mode of a linear model:
    the oscillatory eigenvalue pair of the (v, pA, pB) block."""
    eig = np.linalg.eigvals(A[1:4, 1:4])
    pair = [e for e in eig if abs(e.imag) > 1e-9]
    if not pair:
        return math.nan
    return float(abs(pair[0]) / (2 * math.pi))
