"""Valve-controlled drive (VCD) baseline (paper fig. 10): the C++ VCD model
(harness/plant/include/svsdp_vcd.h) through the plant's cffi module, its
position controller, and closed-loop runs of the SvSDP scenarios on the same
jerk-limited trajectory as the SvSDP controller, for comparing input power.

The supply is ideal (constant pressure, exactly the flow drawn, no pump or
relief loss), so `power_in_W` is a lower bound on a real VCD's input: the
comparison with the SvSDP favours the VCD."""
from __future__ import annotations

import math
import pathlib
import time

import numpy as np

from .. import config
from ..control import lib as libmod
from ..control.controller import STATES
from .closed_loop import Program
from .cstruct import dtype_of
from .plant import Plant, PlantError, ffi, lib
from .scenario import Scenario

# configs/vcd.yaml keys read by the Python controller (the others are the C table's)
CONTROLLER_KEYS = {"controller.crossover_ratio": "1", "controller.load_filter_ratio": "1",
                   "controller.dp_min": "Pa"}
OUTPUT_DTYPE = dtype_of(ffi, "svsdp_vcd_outputs_t")


def param_table() -> list[dict]:
    """The VCD's C parameter table: name, unit, min, max, offset."""
    rows = []
    for i in range(lib.svsdp_vcd_param_count()):
        info = lib.svsdp_vcd_param_info(i)
        rows.append({"name": ffi.string(info.key).decode(), "unit": ffi.string(info.unit).decode(),
                     "min": info.min, "max": info.max, "offset": info.offset})
    return rows


def default_path() -> pathlib.Path:
    from ..paths import config_dir
    return config_dir() / "vcd.yaml"


def load_values(path: str | pathlib.Path | None = None, overrides: dict | None = None) -> dict[str, float]:
    """configs/vcd.yaml: every key known, its unit and status checked;
    overrides {dotted.key: value} replace values first."""
    path = pathlib.Path(path) if path else default_path()
    return config.load_checked(path, {row["name"]: row["unit"] for row in param_table()} | CONTROLLER_KEYS,
                               overrides)


class Vcd:
    """One VCD: constant model (cylinder from the plant parameters) plus one state."""

    def __init__(self, plant_params: dict, vcd_values: dict, source: str = "vcd parameters"):
        self.cylinder = Plant(plant_params)   # svsdp_plant_create validates the cylinder data
        self._raw = ffi.new("svsdp_vcd_params_t *")
        base = ffi.cast("char *", self._raw)
        for row in param_table():
            ffi.cast("double *", base + row["offset"])[0] = vcd_values[row["name"]]
        self.model = ffi.new("svsdp_vcd_model_t *")
        err = ffi.new("char[256]")
        rc = lib.svsdp_vcd_create(self.model, self.cylinder.model, self._raw, err, 256)
        if rc != lib.SVSDP_PLANT_OK:
            raise ValueError(f"{source}: {ffi.string(err).decode()}")
        self.state = ffi.new("svsdp_vcd_state_t *")
        self._held = ffi.new("svsdp_vcd_inputs_t *")
        self.dt_s = float(vcd_values["integration.step"])
        tank = plant_params["fluid.tank_pressure"]
        self.reset(0.0, tank, tank)

    def reset(self, x_m: float, pA_Pa: float, pB_Pa: float) -> None:
        rc = lib.svsdp_vcd_reset(self.model, self.state, x_m, pA_Pa, pB_Pa)
        if rc != lib.SVSDP_PLANT_OK:
            raise PlantError(rc, f"vcd reset(x={x_m} m, pA={pA_Pa} Pa, pB={pB_Pa} Pa)")

    def step(self, valve_cmd: float, load_force_N: float, dt_s: float | None = None) -> int:
        """One step; the C return code (state unchanged on error)."""
        self._held.valve_cmd, self._held.load_force_N = valve_cmd, load_force_N
        return lib.svsdp_vcd_step(self.model, self.state, self._held, self.dt_s if dt_s is None else dt_s)

    def advance(self, valve_cmd: float, load_force_N: float, n_steps: int) -> float:
        """n_steps configured steps with held inputs; returns the supply energy
        (J) drawn over them (end-of-step power times the step). Raises PlantError."""
        energy = 0.0
        for _ in range(n_steps):
            rc = self.step(valve_cmd, load_force_N)
            if rc != lib.SVSDP_PLANT_OK:
                raise PlantError(rc, f"vcd step at t = {self.state.t_s:.6f} s")
            energy += self.state.out.supply_power_W * self.dt_s
        return energy

    @property
    def outputs(self) -> dict[str, float]:
        return {name: getattr(self.state.out, name) for name in OUTPUT_DTYPE.names}

    def lowest_hydraulic_frequency_radps(self, p_Pa: float, n: int = 71) -> float:
        """min over the stroke of sqrt(beta/m (Ap^2/VA(x) + Ar^2/VB(x))), both
        chambers at p_Pa: the mode the position loop must stay below."""
        cyl = self.model.cyl
        c = cyl.p
        x = np.linspace(0.0, c.stroke_m, n)
        va = c.dead_volume_a_m3 + x * cyl.area_a_m2
        vb = c.dead_volume_b_m3 + (c.stroke_m - x) * cyl.area_b_m2
        beta = lib.svsdp_plant_bulk_modulus(self.cylinder.model, p_Pa)
        return float(np.min(np.sqrt(beta / c.moving_mass_kg * (cyl.area_a_m2 ** 2 / va + cyl.area_b_m2 ** 2 / vb))))


class PositionController:
    """P position control with velocity feed-forward and a load-pressure flow
    linearisation, one call per control period:

        v_cmd = v_ref + Kx (x_ref - x)
        u = Ap v_cmd / (K sqrt(ps - pA*))   v_cmd >= 0 (P->A meters in)
        u = Ar v_cmd / (K sqrt(ps - pB*))   v_cmd <  0 (P->B meters in)

    clamped to [-1, 1] (flagged). pA*, pB* are the steady-state chamber
    pressures that carry the measured load force F_h = pA Ap - pB Ar at this
    opening: with both edges of the same opening, ps - pA = Ap^2 D and
    pB - pT = Ar^2 D for extension, so D = (ps Ap - pT Ar - F_h)/(Ap^3 + Ar^3)
    and u = v_cmd / (K sqrt(D)); retraction D = (F_h + ps Ar - pT Ap)/(Ap^3 +
    Ar^3). In steady state this is exactly the meter-in formula above; it
    differs while the pressures redistribute. Taking the chamber pressure
    itself sizes the opening for the wrong edge when the load overruns (a
    retraction under 20 kN is metered by A->T): on fig9-tracking at 20 kN
    that doubled the error at the start of the retraction (0.84 mm against
    0.46 mm at the same gain). F_h is low-pass filtered (first order, corner
    load_filter_ratio * w_h,min): fed back at once, the linearisation
    cancels part of the damping that the edges' flow-pressure slope gives
    the hydraulic mode, and a 16 Hz limit cycle starts at a gain ratio of
    0.13 instead of 0.21 (fig9-tracking, 20 kN). D is floored at dp_min / Ap^2 (at least
    dp_min over the A-side edge) so that the gain stays bounded when the load
    nears what the supply can move.

    Gain rule: Kx = crossover_ratio * min(w_valve, w_h,min), w_valve the
    spool's natural frequency, w_h,min the lowest hydraulic natural frequency
    over the stroke with both chambers at half the supply pressure (104 rad/s
    here, the lower of the two). A critically centred valve adds little
    damping to that mode (zeta_h about 0.1: viscous friction 0.05 plus the
    edges' flow-pressure coefficients), and a P loop on it oscillates once
    Kx passes about 2 zeta_h w_h; on fig9-tracking at 20 kN a limit cycle
    starts at a ratio of 0.21, so the ratio 0.1 of configs/vcd.yaml keeps a
    gain margin of two."""

    def __init__(self, vcd: Vcd, vcd_values: dict, period_s: float):
        m = vcd.model
        self.ps_Pa, self.pT_Pa = m.p.supply_pressure_Pa, m.cyl.p.tank_pressure_Pa
        self.K = m.p.valve_flow_coefficient
        self.Ap, self.Ar = m.cyl.area_a_m2, m.cyl.area_b_m2
        self.w_valve_radps = m.p.valve_natural_frequency_radps
        self.w_h_min_radps = vcd.lowest_hydraulic_frequency_radps(0.5 * self.ps_Pa)
        w_lowest = min(self.w_valve_radps, self.w_h_min_radps)
        self.kx_ps = vcd_values["controller.crossover_ratio"] * w_lowest
        # exact discretisation of the first-order filter at the control period
        self.filter_gain = 1.0 - math.exp(-vcd_values["controller.load_filter_ratio"] * self.w_h_min_radps * period_s)
        self.d_min = vcd_values["controller.dp_min"] / self.Ap ** 2
        self.f_h_N = math.nan

    def command(self, x_ref_m: float, v_ref_mps: float, x_m: float, pA_Pa: float, pB_Pa: float):
        """(u, clamped) for one control period."""
        f_h = pA_Pa * self.Ap - pB_Pa * self.Ar
        self.f_h_N = f_h if math.isnan(self.f_h_N) else self.f_h_N + self.filter_gain * (f_h - self.f_h_N)
        v_cmd = v_ref_mps + self.kx_ps * (x_ref_m - x_m)
        if v_cmd >= 0.0:
            d = self.ps_Pa * self.Ap - self.pT_Pa * self.Ar - self.f_h_N
        else:
            d = self.f_h_N + self.ps_Pa * self.Ar - self.pT_Pa * self.Ap
        u = v_cmd / (self.K * math.sqrt(max(d / (self.Ap ** 3 + self.Ar ** 3), self.d_min)))
        clamped = min(max(u, -1.0), 1.0)
        return clamped, clamped != u


class Reference:
    """The SvSDP controller's jerk-limited trajectory (lib trajectory.h, double
    build) with its limits from configs/controller.yaml, and the request
    handling a VCD needs: enable rests at the present position (no
    pressurizing: the supply is there), move only from READY, hold stops the
    move (or holds at standstill: the centred spool holds the load), resume
    restarts it to its target. States use controller.STATES."""

    def __init__(self, trajectory_values: dict, stroke_m: float):
        self.ffi, self.lib = libmod.load("double")
        p = self.ffi.new("svsdp_trajectory_params_t *")
        p.v_max_mps = trajectory_values["trajectory.v_max"]
        p.a_max_mps2 = trajectory_values["trajectory.a_max"]
        p.j_max_mps3 = trajectory_values["trajectory.j_max"]
        p.x_min_m = trajectory_values["trajectory.end_margin"]    # as svsdp_design sets them
        p.x_max_m = stroke_m - trajectory_values["trajectory.end_margin"]
        self.params = p
        self.traj = self.ffi.new("svsdp_trajectory_state_t *")
        self.tin = self.ffi.new("svsdp_trajectory_inputs_t *")
        self.tout = self.ffi.new("svsdp_trajectory_outputs_t *")
        self.state = STATES.index("DISABLED")
        self.x_m, self.v_mps, self.moving = 0.0, 0.0, False
        self.resume_target_m = math.nan

    def _rest(self, x_m: float) -> None:
        x = min(max(x_m, self.params.x_min_m), self.params.x_max_m)
        if self.lib.svsdp_trajectory_init(self.params, self.traj, x) != self.lib.SVSDP_OK:
            raise ValueError("trajectory limits refused (configs/controller.yaml trajectory.*)")
        self.x_m, self.v_mps, self.moving = x, 0.0, False

    def request(self, name: str, target_m: float, x_m: float) -> bool:
        """Apply a request; False when it is refused in this state."""
        st = STATES[self.state]
        ok = self.lib.SVSDP_OK
        if name == "enable" and st == "DISABLED":
            self._rest(x_m)
            self.state = STATES.index("READY")
        elif name == "disable":
            self.state = STATES.index("DISABLED")
        elif name == "move" and st == "READY" and \
                self.lib.svsdp_trajectory_start(self.params, self.traj, target_m) == ok:
            self.resume_target_m = target_m
            self.state = STATES.index("TRACKING")
        elif name == "hold" and st in ("TRACKING", "READY"):   # as the SvSDP supervisor
            self.lib.svsdp_trajectory_stop(self.params, self.traj)
            self.state = STATES.index("HOLD")
        elif name == "resume" and st == "HOLD" and not self.traj.moving and \
                self.lib.svsdp_trajectory_start(self.params, self.traj, self.resume_target_m) == ok:
            self.state = STATES.index("TRACKING")
        else:
            return False
        return True

    def step(self, dt_s: float) -> tuple[float, float]:
        """The reference (x_m, v_mps) for this cycle's measurement time; the
        trajectory then advances to the next cycle (as svsdp_controller_step)."""
        x, v, was_moving = self.x_m, self.v_mps, self.moving
        if self.state != STATES.index("DISABLED"):
            self.tin.dt_s = dt_s
            self.lib.svsdp_trajectory_step(self.params, self.traj, self.tin, self.tout)
            self.x_m, self.v_mps, self.moving = self.tout.x_m, self.tout.v_mps, bool(self.tout.moving)
            if self.state == STATES.index("TRACKING") and not was_moving and not self.moving:
                self.state = STATES.index("READY")   # the move has finished
        return x, v


def run_vcd(scenario: Scenario, plant_params: dict, vcd_values: dict, trajectory_values: dict) -> dict:
    """Simulate a closed-loop scenario with the VCD: the controller at the
    scenario's control period, the VCD stepped at its integration step in
    between. trajectory_values: configs/controller.yaml values
    (controller.load_config), of which trajectory.* are read.

    Returns numpy arrays, one sample per control period at its start (the
    measurement the controller used): t_s, x_ref_m, v_ref_mps, x_m, xdot_mps,
    pA_Pa, pB_Pa, u, q_supply_m3ps, load_force_N, power_in_W (ps q_supply),
    power_out_W (xdot load force), throttling_loss_W, state (index into
    controller.STATES); and energy_in_J (supply energy over every
    integration step), wall_time_s, sequence_done, requests and refusals
    ({t_s, request, ...}), u_clamped_cycles, cavitation_events, kx_ps (the
    position gain used)."""
    vcd = Vcd(plant_params, vcd_values)
    period = scenario.control_period_s
    ctrl = PositionController(vcd, vcd_values, period)
    ref = Reference(trajectory_values, plant_params["cylinder.stroke"])
    substeps = int(round(period / vcd.dt_s))
    if substeps < 1 or abs(substeps * vcd.dt_s - period) > 1e-12:
        raise ValueError(f"control period {period} s is not a multiple of the VCD step {vcd.dt_s} s")
    n = int(round(scenario.duration_s / period))
    vcd.reset(scenario.x0_m, scenario.pA0_Pa, scenario.pB0_Pa)
    # the load held over each period, sampled at its middle (as run_closed_loop)
    load = scenario.input_at("load_force", (np.arange(n) + 0.5) * period)
    names = ["t_s", "x_ref_m", "v_ref_mps", "x_m", "xdot_mps", "pA_Pa", "pB_Pa", "u", "q_supply_m3ps",
             "load_force_N", "power_in_W", "power_out_W", "throttling_loss_W"]
    log = {name: np.zeros(n) for name in names}
    log["state"] = np.zeros(n, dtype=np.int32)
    sequencer = Program(scenario)
    requests, refusals = [], []
    energy_in, u_clamped = 0.0, 0
    start = time.perf_counter()
    for k in range(n):
        t_s = k * period
        meas = vcd.state.out
        request = sequencer.next_request(t_s, ref.state)
        if request:
            requests.append({"t_s": t_s, "request": request[0], "target_m": request[1]})
            if not ref.request(request[0], request[1], meas.x_m):
                refusals.append({"t_s": t_s, "request": request[0]})
        x_ref, v_ref = ref.step(period)
        if ref.state == STATES.index("DISABLED"):
            u, x_ref, v_ref = 0.0, meas.x_m, 0.0   # spool centred: the valve holds the load
        else:
            u, clamped = ctrl.command(x_ref, v_ref, meas.x_m, meas.pA_Pa, meas.pB_Pa)
            u_clamped += clamped
        row = (t_s, x_ref, v_ref, meas.x_m, meas.xdot_mps, meas.pA_Pa, meas.pB_Pa, u, meas.q_supply_m3ps,
               load[k], meas.supply_power_W, meas.xdot_mps * load[k], meas.throttling_loss_W)
        for name, value in zip(names, row):
            log[name][k] = value
        log["state"][k] = ref.state
        energy_in += vcd.advance(u, float(load[k]), substeps)
    wall = time.perf_counter() - start
    return log | {"energy_in_J": energy_in, "wall_time_s": wall,
                  "sequence_done": sequencer.done, "requests": requests,
                  "refusals": refusals, "u_clamped_cycles": u_clamped, "cavitation_events": int(vcd.state.cavitation_events), "kx_ps": ctrl.kx_ps}


def summary(scenario: Scenario, result: dict) -> dict:
    """The closed-loop summary keys of the SvSDP runs that a VCD has, with
    the energy keys (svsdp.energy.metrics) from the supply power."""
    from ..energy import metrics as energy

    t, x = result["t_s"], result["x_m"]
    wall = result["wall_time_s"]
    sim_time = float(t[-1]) if len(t) else 0.0
    enabled = result["state"] != STATES.index("DISABLED")
    error = result["x_ref_m"] - x
    numeric = [name for name in ("x_m", "pA_Pa", "pB_Pa", "u", "power_in_W") if name in result]
    info = {
        "scenario": scenario.name,
        "drive": "vcd",
        "sim_time_s": sim_time,
        "wall_time_s": wall,
        "realtime_factor": sim_time / wall if wall > 0 else float("inf"),
        "min_pA_Pa": float(np.min(result["pA_Pa"])), "min_pB_Pa": float(np.min(result["pB_Pa"])),
        "max_pA_Pa": float(np.max(result["pA_Pa"])), "max_pB_Pa": float(np.max(result["pB_Pa"])),
        "final_x_m": float(x[-1]),
        "nan_detected": any(not np.all(np.isfinite(result[n])) for n in numeric),
        "max_abs_tracking_error_m": float(np.max(np.abs(error[enabled]))) if enabled.any() else math.nan,
        "rms_tracking_error_m": float(np.sqrt(np.mean(error[enabled] ** 2))) if enabled.any() else math.nan,
        "final_state": STATES[int(result["state"][-1])],
        "refusals": result["refusals"],
        "sequence_done": result["sequence_done"],
        "valve_clamped_cycles": result["u_clamped_cycles"],
    }
    info.update(energy.summary(t, result["power_in_W"], result["power_out_W"], x,
                               energy.hold_window(result["requests"]),
                               {"throttling_loss_W": result["throttling_loss_W"]}))
    return info
