"""The C99 controller (svsdp_controller) designed from the plant parameters."""
from __future__ import annotations

import math
import pathlib

from .. import config
from . import lib as libmod

# configs/controller.yaml key -> (unit, field of svsdp_design_targets_t)
TARGETS = {
    "design.pset": ("Pa", "pset_Pa"),
    "design.motion_damping": ("1", "motion_damping"),
    "design.motion_crossover_ratio": ("1", "motion_crossover_ratio"),
    "design.motion_corner_ratio": ("1", "motion_corner_ratio"),
    "design.level_crossover_ratio": ("1", "level_crossover_ratio"),
    "design.level_corner_ratio": ("1", "level_corner_ratio"),
    "design.level_filter_ratio": ("1", "level_filter_ratio"),
    "design.level_filter_damping": ("1", "level_filter_damping"),
    "design.friction_velocity": ("m/s", "friction_velocity_mps"),
    "design.direction_hysteresis": ("rad/s", "direction_hysteresis_radps"),
    "design.valve_dp_min": ("Pa", "valve_dp_min_Pa"),
    "design.valve_capacity_margin": ("1", "valve_capacity_margin"),
    "trajectory.v_max": ("m/s", "v_max_mps"),
    "trajectory.a_max": ("m/s^2", "a_max_mps2"),
    "trajectory.j_max": ("m/s^3", "j_max_mps3"),
    "trajectory.end_margin": ("m", "end_margin_m"),
    "supervisor.following_error_max": ("m", "following_error_max_m"),
    "supervisor.pressure_max": ("Pa", "pressure_max_Pa"),
    "supervisor.pressure_rate_max": ("Pa/s", "pressure_rate_max_Paps"),
    "supervisor.position_rate_max": ("m/s", "position_rate_max_mps"),
    "supervisor.pressurize_timeout": ("s", "pressurize_timeout_s"),
    "supervisor.pressurize_dither": ("m", "pressurize_dither_m"),
    "supervisor.pressurize_period": ("s", "pressurize_period_s"),
    "supervisor.safe_valve_a_cmd": ("1", "safe_valve_a_cmd"),
    "supervisor.safe_valve_b_cmd": ("1", "safe_valve_b_cmd"),
    "supervisor.drive_enable_timeout": ("s", "drive_enable_timeout_s"),
    "supervisor.speed_deviation": ("rad/s", "speed_deviation_radps"),
    "supervisor.speed_deviation_time": ("s", "speed_deviation_time_s"),
    "supervisor.crosscheck_speed_min": ("rad/s", "crosscheck_speed_min_radps"),
    "supervisor.crosscheck_displacement": ("m", "crosscheck_displacement_m"),
    "supervisor.crosscheck_ratio_min": ("1", "crosscheck_ratio_min"),
    "supervisor.crosscheck_ratio_max": ("1", "crosscheck_ratio_max"),
    "supervisor.position_stuck_time": ("s", "position_stuck_time_s"),
    "supervisor.pressure_stuck_time": ("s", "pressure_stuck_time_s"),
    "limits.pressure_limit": ("Pa", "pressure_limit_Pa"),
    "limits.pressure_limit_time_constant": ("s", "pressure_limit_time_constant_s"),
    "limits.quick_stop_deceleration": ("m/s^2", "quick_stop_a_mps2"),
    "limits.quick_stop_jerk": ("m/s^3", "quick_stop_j_mps3"),
}
ESTIMATES = {"estimates.friction_scale": "1", "estimates.mass_scale": "1"}

# svsdp_design_model_t field -> plant.yaml key
MODEL = {
    "piston_diameter_m": "cylinder.piston_diameter", "rod_diameter_m": "cylinder.rod_diameter",
    "stroke_m": "cylinder.stroke", "dead_volume_a_m3": "cylinder.dead_volume_a",
    "dead_volume_b_m3": "cylinder.dead_volume_b", "moving_mass_kg": "mechanics.moving_mass",
    "viscous_friction_Nspm": "mechanics.viscous_friction", "coulomb_friction_N": "mechanics.coulomb_friction",
    "bulk_modulus_oil_Pa": "fluid.bulk_modulus_oil", "air_fraction": "fluid.air_fraction",
    "polytropic_index": "fluid.polytropic_index", "atmospheric_pressure_Pa": "fluid.atmospheric_pressure",
    "tank_pressure_Pa": "fluid.tank_pressure", "p1_displacement_m3prad": "pumps.p1_displacement",
    "p2_displacement_m3prad": "pumps.p2_displacement", "p3_displacement_m3prad": "pumps.p3_displacement",
    "p1_leakage_m3psPa": "pumps.p1_leakage", "p2_leakage_m3psPa": "pumps.p2_leakage",
    "valve_flow_coefficient": "valve.flow_coefficient", "valve_natural_frequency_radps": "valve.natural_frequency",
    "valve_damping": "valve.damping", "drive_natural_frequency_radps": "drive.natural_frequency",
    "drive_damping": "drive.damping", "drive_speed_limit_radps": "drive.speed_limit",
    "hold_valve_time_constant_s": "load_hold.valve_time_constant",
}
HOLD_CONCEPTS = ("none", "pocv", "pvlh")     # svsdp_hold_concept_t order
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
# controller.yaml fault_reaction.<fault> -> stop category 0, 1 or 2
FAULT_REACTIONS = {f"fault_reaction.{name.lower()}": name for name in FAULTS}


def fault_names(bits: int) -> list[str]:
    return [name for i, name in enumerate(FAULTS) if bits & (1 << i)]


def reaction_masks(values: dict, file="controller.yaml") -> tuple[int, int]:
    """(stop1_faults, stop2_faults) from the fault_reaction values; a
    category other than 0, 1, 2, or other than 0 for a fault that leaves
    nothing to decelerate with, is a ConfigError."""
    stop1 = stop2 = 0
    for key, name in FAULT_REACTIONS.items():
        category, bit = values[key], 1 << FAULTS.index(name)
        if category not in (0, 1, 2):
            raise config.ConfigError(file, key, f"value {category!r}: expected a stop category 0, 1 or 2")
        if category and bit & STOP0_ONLY:
            raise config.ConfigError(file, key, f"value {category:g}: expected 0 (STOP 0): without a valid "
                                     "measurement or drive there is nothing to decelerate with")
        stop1 |= bit if category == 1 else 0
        stop2 |= bit if category == 2 else 0
    return stop1, stop2


def load_config(path: str | pathlib.Path, overrides: dict | None = None) -> dict[str, float]:
    """configs/controller.yaml, every key and unit checked."""
    expected = {key: unit for key, (unit, _field) in TARGETS.items()} | ESTIMATES
    values = config.load_checked(path, expected | {key: "1" for key in FAULT_REACTIONS}, overrides)
    reaction_masks(values, path)
    return values


class Controller:
    """svsdp_controller with gains from svsdp_design; one instance, one state."""

    def __init__(self, plant_params: dict, controller_values: dict, real: str = "double"):
        self.ffi, self.lib = libmod.load(real)
        ffi, lib = self.ffi, self.lib
        self.real = real
        model = ffi.new("svsdp_design_model_t *")
        for field, key in MODEL.items():
            setattr(model, field, plant_params[key])
        for i, v in enumerate(plant_params["valve.opening_at_command"]):
            model.valve_opening_at_command[i] = v
        model.load_hold_concept = HOLD_CONCEPTS.index(plant_params.get("load_hold.concept", "none"))
        model.coulomb_friction_N *= controller_values["estimates.friction_scale"]
        model.viscous_friction_Nspm *= controller_values["estimates.friction_scale"]
        model.moving_mass_kg *= controller_values["estimates.mass_scale"]
        targets = ffi.new("svsdp_design_targets_t *")
        for key, (_unit, field) in TARGETS.items():
            setattr(targets, field, controller_values[key])
        targets.stop1_faults, targets.stop2_faults = reaction_masks(controller_values)
        relief = plant_params.get("relief_valves.setting", math.inf)
        if not controller_values["limits.pressure_limit"] < min(relief, controller_values["supervisor.pressure_max"]):
            raise config.ConfigError("controller.yaml", "limits.pressure_limit",
                                     f"value {controller_values['limits.pressure_limit']:g} Pa: expected below "
                                     f"relief_valves.setting {relief:g} Pa of the plant and supervisor.pressure_max "
                                     f"{controller_values['supervisor.pressure_max']:g} Pa (the motion must yield "
                                     "before a relief valve opens)")
        self.model, self.targets = model, targets
        self.params = ffi.new("svsdp_controller_params_t *")
        self.report_c = ffi.new("svsdp_design_report_t *")
        rc = lib.svsdp_design(model, targets, self.params, self.report_c)
        if rc != lib.SVSDP_OK:
            raise ValueError(f"controller design refused the parameters (code {rc})")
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
             external_faults: int = 0, stale: int = 0, drive_status: int | None = None, held: int = 0):
        """One cycle. drive_status None: a drive whose power stage follows
        its enable command at once and never faults (the simulated one).
        stale, held: SVSDP_STALE_* bits (supervisor.h)."""
        i = self.inputs
        i.x_m, i.pA_Pa, i.pB_Pa, i.wm_radps, i.dt_s = x_m, pA_Pa, pB_Pa, wm_radps, dt_s
        i.request = REQUESTS[request]
        i.target_m = target_m
        i.external_faults = external_faults
        i.stale = stale
        i.held = held
        i.drive_status = (DRIVE_ENABLED if self.outputs.drive_enable else 0) if drive_status is None else drive_status
        self.lib.svsdp_controller_step(self.params, self.state, i, self.outputs)
        return self.outputs
