"""Closed-loop runs: the C99 controller on the C++ plant, and their summary.

Two paths, one cycle: the C rollout (svsdp_rollout_run, hosted/), which
steps a whole scenario in C, and the per-cycle path, which steps the same
controller, plant and sequencer from Python one control period at a time
(read, update, write) for tests that need a hand in each cycle."""
from __future__ import annotations

import math
import time

import numpy as np

from ..energy import metrics as energy
from . import force_metrics
from ..control.controller import DRIVE_ENABLED, DRIVE_LIMIT, HOLD_PHASES, REQUESTS, STATES, Controller, fault_names
from .cstruct import dtype_of, to_record
from .plant import OUTPUT_DTYPE, Plant, PlantError, ffi as plant_ffi, lib as plant_lib
from .scenario import Scenario

REQUEST_NAMES = {code: name for name, code in REQUESTS.items()}


class Program:
    """The hosted layer's sequencer (svsdp_program_next) over a scenario's
    program: the runtime's and the C rollout's, stepped from Python."""

    def __init__(self, scenario: Scenario):
        self._scenario = scenario.program
        self._program = plant_ffi.new("svsdp_program_t *")
        self._target = plant_ffi.new("double *")
        self.force_N = math.nan   # the setpoint of the force request next_request returned last
        plant_lib.svsdp_program_init(self._program)
        plant_lib.svsdp_program_start(self._program, 0)

    def next_request(self, t_s: float, state: int):
        """The request for this cycle, as (name, target_m), or None; the
        setpoint of a force request is then in force_N."""
        code = plant_lib.svsdp_program_next(self._program, self._scenario, t_s, state, self._target)
        self.force_N = plant_lib.svsdp_program_force_N(self._program, self._scenario) if code else math.nan
        return (REQUEST_NAMES[code], self._target[0]) if code else None

    @property
    def done(self) -> bool:
        return not plant_lib.svsdp_program_running(self._program, self._scenario)


def _substeps(scenario: Scenario, plant: Plant) -> int:
    period = scenario.control_period_s
    substeps = int(round(period / plant.dt_s))
    if substeps < 1 or abs(substeps * plant.dt_s - period) > 1e-12:
        raise ValueError(f"control period {period} s is not a multiple of the plant step {plant.dt_s} s")
    return substeps


def run_closed_loop(scenario: Scenario, plant: Plant, controller: Controller, progress: bool = False,
                    per_cycle: bool = False) -> dict:
    """Simulate a closed-loop scenario; logs every control period. progress:
    a progress bar on stderr (svsdp.progress) when the run takes over a
    second. The C rollout runs it unless per_cycle (or a float controller,
    which the rollout does not link): the per-cycle path gives the same
    result within 1e-9 m (tests/test_closed_loop.py)."""
    if per_cycle or controller.real != "double":
        return run_closed_loop_per_cycle(scenario, plant, controller, progress)
    return run_rollout(scenario, plant, controller, progress)


def _events(scenario: Scenario, request: np.ndarray, target: np.ndarray, refusal: np.ndarray):
    requests, refusals = [], []
    for k in np.flatnonzero(request):
        t_s = k * scenario.control_period_s
        name = REQUEST_NAMES[int(request[k])]
        requests.append({"t_s": t_s, "request": name, "target_m": float(target[k])})
        if refusal[k] != 0:
            refusals.append({"t_s": t_s, "request": name, "refusal": int(refusal[k])})
    return requests, refusals


def run_rollout(scenario: Scenario, plant: Plant, controller: Controller, progress: bool = False) -> dict:
    """The closed loop stepped in C over the whole scenario (svsdp_rollout_run)
    in slices of 1 % for the progress bar; the plant and controller objects
    hold the final state afterwards."""
    from ..progress import progress as progress_bar

    ffi, lib = plant_ffi, plant_lib
    period = scenario.control_period_s
    n = int(round(scenario.duration_s / period))
    model = ffi.new("svsdp_rollout_model_t *")
    model.plant, model.controller, model.scenario = plant.model, controller.params, scenario.program
    model.plant_step_s, model.substeps = plant.dt_s, _substeps(scenario, plant)
    state = ffi.new("svsdp_rollout_state_t *")
    rc = lib.svsdp_rollout_init(model, state)
    if rc != lib.SVSDP_PLANT_OK:
        raise PlantError(rc, "rollout init")
    ctrl_dtype = dtype_of(controller.ffi, "svsdp_controller_outputs_t")
    plant_log = np.zeros(n, dtype=OUTPUT_DTYPE)
    ctrl_log = np.zeros(n, dtype=ctrl_dtype)
    request = np.zeros(n, dtype=np.int32)
    target = np.zeros(n)
    load = np.ascontiguousarray(scenario.input_at("load_force", (np.arange(n) + 0.5) * period), dtype=float)
    pointers = {"plant": ffi.cast("svsdp_plant_outputs_t *", ffi.from_buffer(plant_log)),
                "controller": ffi.cast("svsdp_controller_outputs_t *", ffi.from_buffer(ctrl_log)),
                "request": ffi.cast("int32_t *", ffi.from_buffer(request)),
                "target_m": ffi.cast("double *", ffi.from_buffer(target))}
    load_c = ffi.cast("double *", ffi.from_buffer(load))
    log = ffi.new("svsdp_rollout_log_t *")
    done = ffi.new("long *")
    chunk = max(1, n // 100)
    start = time.perf_counter()
    with progress_bar(n, f"simulate {scenario.name}", quiet=not progress, unit="cycle") as bar:
        for k in range(0, n, chunk):
            m = min(chunk, n - k)
            for name, pointer in pointers.items():
                setattr(log, name, pointer + k)
            rc = lib.svsdp_rollout_run(model, state, load_c + k, m, log, done)
            if rc != lib.SVSDP_PLANT_OK:
                raise PlantError(rc, f"rollout stopped in cycle {k + done[0]} (t = {state.plant.t_s:.6f} s)")
            bar.update(m)
    wall = time.perf_counter() - start
    ffi.memmove(plant.state, ffi.addressof(state.plant), ffi.sizeof("svsdp_plant_state_t"))
    ffi.memmove(controller.state, ffi.addressof(state.controller), ffi.sizeof("svsdp_controller_state_t"))
    ffi.memmove(controller.outputs, ffi.addressof(state.out), ffi.sizeof("svsdp_controller_outputs_t"))
    requests, refusals = _events(scenario, request, target, ctrl_log["refusal"])
    return {"log": plant_log, "controller": ctrl_log, "wall_time_s": wall, "dt_s": plant.dt_s,
            "cavitation_events": int(state.plant.cavitation_events), "refusals": refusals, "requests": requests,
            "sequence_done": not lib.svsdp_program_running(ffi.addressof(state.program), scenario.program),
            "areas_m2": (plant.area_a_m2, plant.area_b_m2)}


def run_closed_loop_per_cycle(scenario: Scenario, plant: Plant, controller: Controller,
                              progress: bool = False) -> dict:
    """The closed loop stepped from Python, one control period at a time."""
    from ..progress import progress as progress_bar

    period = scenario.control_period_s
    substeps = _substeps(scenario, plant)
    n = int(round(scenario.duration_s / period))
    plant.reset(scenario.x0_m, scenario.pA0_Pa, scenario.pB0_Pa)
    controller.reset(scenario.x0_m)
    ctrl_dtype = dtype_of(controller.ffi, "svsdp_controller_outputs_t")
    plant_log = np.zeros(n, dtype=OUTPUT_DTYPE)
    ctrl_log = np.zeros(n, dtype=ctrl_dtype)
    load = scenario.input_at("load_force", (np.arange(n) + 0.5) * period)
    sequencer = Program(scenario)
    refusals, requests = [], []
    state = 0
    chunk = max(1, n // 100)   # the bar moves in 1 % steps: no cost per cycle
    start = time.perf_counter()
    with progress_bar(n, f"simulate {scenario.name}", quiet=not progress, unit="cycle") as bar:
        for k in range(n):
            if k % chunk == 0 and k:
                bar.update(chunk)
            t_s = k * period
            meas = plant.state.out
            request = sequencer.next_request(t_s, state)
            name, target = request if request else ("none", math.nan)
            # the simulated drive: its power stage follows the enable at once,
            # and it reports its torque or acceleration limit (DriveFeedback.Status)
            drive_status = ((DRIVE_ENABLED if controller.outputs.drive_enable else 0)
                            | (DRIVE_LIMIT if meas.drive_limited else 0))
            out = controller.step(meas.x_m, meas.pA_Pa, meas.pB_Pa, meas.wm_radps, period, name, target,
                                  drive_status=drive_status, force_N=sequencer.force_N)
            if request:
                requests.append({"t_s": t_s, "request": name, "target_m": target})
            if request and out.refusal != 0:
                refusals.append({"t_s": t_s, "request": name, "refusal": int(out.refusal)})
            state = out.state
            # one row per cycle: the measurement and what the controller made of it
            plant_log[k] = to_record(plant_ffi, meas, OUTPUT_DTYPE)
            ctrl_log[k] = to_record(controller.ffi, out, ctrl_dtype)
            plant.advance(out.wm_ref_radps if out.drive_enable else 0.0, out.valve_a_cmd, out.valve_b_cmd,
                          float(load[k]), substeps, out.hold_valve_a_cmd, out.hold_valve_b_cmd)
    wall = time.perf_counter() - start
    return {"log": plant_log, "controller": ctrl_log, "wall_time_s": wall, "dt_s": plant.dt_s,
            "cavitation_events": int(plant.state.cavitation_events), "refusals": refusals,
            "requests": requests, "sequence_done": sequencer.done, "areas_m2": (plant.area_a_m2, plant.area_b_m2)}


MOVING_STATES = (STATES.index("TRACKING"), STATES.index("HOLD"))


def force_setpoints_N(scenario: Scenario) -> list[float]:
    """The setpoints of the program's force requests, in order."""
    program = scenario.program
    return [program.steps[i].force_N for i in range(program.length)
            if program.steps[i].kind == plant_lib.SVSDP_STEP_REQUEST
            and program.steps[i].request == REQUESTS["force"]]


def summary(scenario: Scenario, result: dict) -> dict:
    """Closed-loop figures; errors over the enabled states, pressures while a
    move runs (the trajectory's velocity reference is not zero)."""
    from .open_loop import summary as open_loop_summary

    info = open_loop_summary(scenario, result)
    log, ctrl = result["log"], result["controller"]
    enabled = np.isin(ctrl["state"], [STATES.index(s) for s in ("READY", "TRACKING", "HOLD")])
    error = ctrl["x_ref_m"] - log["x_m"]
    # a move runs (not the PRESSURIZING strokes, which start from tank pressure)
    moving = (ctrl["v_ref_mps"] != 0.0) & np.isin(ctrl["state"], MOVING_STATES)
    valve_refs = np.concatenate([ctrl["q_av_ref_m3ps"][enabled], ctrl["q_bv_ref_m3ps"][enabled]])
    info.update({
        "max_abs_tracking_error_m": float(np.max(np.abs(error[enabled]))) if enabled.any() else math.nan,
        "rms_tracking_error_m": float(np.sqrt(np.mean(error[enabled] ** 2))) if enabled.any() else math.nan,
        "min_valve_flow_ref_m3ps": float(np.min(valve_refs)) if valve_refs.size else math.nan,
        "min_chamber_pressure_while_moving_Pa":
            float(np.min(np.minimum(log["pA_Pa"], log["pB_Pa"])[moving])) if moving.any() else math.nan,
        "final_state": STATES[int(ctrl["state"][-1])],
        "faults": fault_names(int(ctrl["faults"][-1])),
        "refusals": result["refusals"],
        "sequence_done": result["sequence_done"],
    })
    window = energy.hold_window(result.get("requests", []))
    info.update(energy.summary(log["t_s"], log["electrical_power_W"], log["hydraulic_output_power_W"], log["x_m"],
                               window, {"copper_loss_W": log["copper_loss_W"], "pump_power_W": log["pump_power_W"]}))
    if window is not None:
        inside = (log["t_s"] >= window[0]) & (log["t_s"] < window[1])
        # the pressures while the load-hold valves hold (HELD); the whole
        # window when the pumps hold the load (concept none)
        held = inside & (ctrl["hold_phase"] == HOLD_PHASES.index("HELD"))
        part = held if held.any() else inside
        info["hold_pA_range_Pa"] = float(np.ptp(log["pA_Pa"][part]))
        info["hold_pB_range_Pa"] = float(np.ptp(log["pB_Pa"][part]))
        info["held_s"] = float(np.count_nonzero(held) * scenario.control_period_s)
        outside = enabled & ~inside
        info["max_abs_tracking_error_outside_hold_m"] = \
            float(np.max(np.abs(error[outside]))) if outside.any() else math.nan
    if "areas_m2" in result:
        forcing = force_metrics.summary(result.get("requests", []), force_setpoints_N(scenario), log, ctrl,
                                        scenario.control_period_s, *result["areas_m2"])
        if forcing is not None:
            info["force_control"] = forcing
    numeric = [name for name in ctrl.dtype.names if ctrl.dtype[name].kind == "f"]
    info["nan_detected"] = bool(info["nan_detected"] or any(not np.all(np.isfinite(ctrl[n])) for n in numeric))
    return info


def run_level_only(scenario: Scenario, plant: Plant, controller: Controller) -> dict:
    """Paper fig. 7: the pressure level loop alone, with the load flow QL
    stepped by the scenario instead of the motion controller. Composes the
    library's blocks (W2, level control, QH bounds, SCM + W1, valve
    inversion) the way svsdp_controller_step does."""
    ffi, lib = controller.ffi, controller.lib
    params = controller.params
    period = scenario.control_period_s
    substeps = int(round(period / plant.dt_s))
    n = int(round(scenario.duration_s / period))
    plant.reset(scenario.x0_m, scenario.pA0_Pa, scenario.pB0_Pa)
    level = ffi.new("svsdp_level_state_t *")
    scm = ffi.new("svsdp_scm_state_t *")
    if lib.svsdp_level_init(ffi.addressof(params.level), level) != lib.SVSDP_OK:
        raise ValueError("level controller parameters refused")
    lib.svsdp_scm_init(scm)
    g = ffi.new("svsdp_w2_t *")
    w1 = ffi.new("svsdp_w1_t *")
    lin = ffi.new("svsdp_level_inputs_t *")
    lout = ffi.new("svsdp_level_outputs_t *")
    bounds = ffi.new("svsdp_real[2]")
    flags = ffi.new("unsigned *")
    ctrl_dtype = dtype_of(ffi, "svsdp_controller_outputs_t")
    plant_log = np.zeros(n, dtype=OUTPUT_DTYPE)
    ctrl_log = np.zeros(n, dtype=ctrl_dtype)
    t_mid = (np.arange(n) + 0.5) * period
    ql_table = scenario.input_at("load_flow", np.arange(n) * period)
    load = scenario.input_at("load_force", t_mid)
    start = time.perf_counter()
    for k in range(n):
        meas = plant.state.out
        lib.svsdp_decoupler_w2(ffi.addressof(params.decoupler), meas.x_m, meas.pA_Pa, meas.pB_Pa, g)
        ql = float(ql_table[k])
        lib.svsdp_controller_qh_bounds(params, scm, g, ql, meas.pA_Pa, meas.pB_Pa, bounds, bounds + 1)
        lin.qh_min_m3ps, lin.qh_max_m3ps, lin.dt_s = bounds[0], bounds[1], period
        lib.svsdp_level_step(ffi.addressof(params.level), level, g, lin, lout)
        lib.svsdp_decoupler_w1(ffi.addressof(params.decoupler), scm, g, ql, lout.qh_m3ps, w1)
        flags[0] = 0
        valve_a = lib.svsdp_valve_command(ffi.addressof(params.valve), w1.q_av_m3ps, meas.pA_Pa, flags)
        valve_b = lib.svsdp_valve_command(ffi.addressof(params.valve), w1.q_bv_m3ps, meas.pB_Pa, flags)
        plant_log[k] = to_record(plant_ffi, meas, OUTPUT_DTYPE)
        row = ctrl_log[k]
        row["wm_ref_radps"], row["valve_a_cmd"], row["valve_b_cmd"] = w1.wm_radps, valve_a, valve_b
        row["x_ref_m"], row["pL_Pa"], row["pH_Pa"], row["pH_ref_Pa"] = meas.x_m, g.pL_Pa, g.pH_Pa, lout.pH_ref_Pa
        row["ql_m3ps"], row["qh_m3ps"], row["qh_max_m3ps"] = ql, lout.qh_m3ps, bounds[1]
        row["q_av_ref_m3ps"], row["q_bv_ref_m3ps"], row["h"] = w1.q_av_m3ps, w1.q_bv_m3ps, g.h
        row["state"], row["flags"] = STATES.index("TRACKING"), lout.flags | flags[0]
        ctrl_log[k] = row
        plant.advance(w1.wm_radps, valve_a, valve_b, float(load[k]), substeps)
    wall = time.perf_counter() - start
    return {"log": plant_log, "controller": ctrl_log, "wall_time_s": wall, "dt_s": plant.dt_s,
            "cavitation_events": int(plant.state.cavitation_events), "refusals": [], "sequence_done": True}


def level_summary(scenario: Scenario, result: dict, pset_Pa: float) -> dict:
    """fig. 7 figures: the lower chamber pressure once pset was first reached."""
    from .open_loop import summary as open_loop_summary

    info = open_loop_summary(scenario, result)
    log, ctrl = result["log"], result["controller"]
    lower = np.minimum(log["pA_Pa"], log["pB_Pa"])
    reached = np.flatnonzero(lower >= pset_Pa)
    after = lower[reached[0]:] if reached.size else lower[:0]
    valve_refs = np.concatenate([ctrl["q_av_ref_m3ps"], ctrl["q_bv_ref_m3ps"]])
    info.update({
        "pset_Pa": pset_Pa,
        "pset_first_reached_s": float(log["t_s"][reached[0]]) if reached.size else None,
        "min_lower_chamber_after_pset_Pa": float(after.min()) if after.size else None,
        "min_valve_flow_ref_m3ps": float(valve_refs.min()),
    })
    return info
