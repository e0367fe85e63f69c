"""The PLCopen blocks (lib/include/svsdp/plcopen.h) as a PLC program calls
them, through cffi, on the simulated plant (not an ideal axis): the axis
powers (pressurizes) from fig. 9's initial state, moves, is aborted by a
newer move, is stopped and locked by MC_Stop, and is switched off, with no
fault. Positions are the plant's, checked against the commanded targets;
the C unit tests (lib/tests/test_plcopen.c) walk the timing rules."""
import pytest

from svsdp.control import controller as cm
from svsdp.sim.plant import Plant

from conftest import CONFIGS

PERIOD_S = 1e-3
X0_M, PA0_PA, PB0_PA = 0.05, 17.3e5, 25.0e5   # configs/scenarios/fig9-tracking.yaml initial
ARRIVAL_M = 5e-3                               # the plant within this of the target when Done


class Program:
    """A PLC program: the blocks, one axis step, the plant for one period."""

    def __init__(self, plant_params):
        self.ctrl = cm.Controller(plant_params, cm.load_config(CONFIGS / "controller.yaml"))
        self.ffi, self.lib = self.ctrl.ffi, self.ctrl.lib
        self.plant = Plant(plant_params)
        self.plant.reset(X0_M, PA0_PA, PB0_PA)
        self.substeps = int(round(PERIOD_S / self.plant.dt_s))
        self.axis = self.ffi.new("svsdp_mc_axis_t *")
        assert self.lib.svsdp_mc_axis_init(self.ctrl.params, self.axis, X0_M) == self.lib.SVSDP_OK
        new = self.ffi.new
        self.power = new("svsdp_mc_power_t *")
        self.move_a = new("svsdp_mc_move_absolute_t *")
        self.move_b = new("svsdp_mc_move_absolute_t *")
        self.stop = new("svsdp_mc_stop_t *")
        self.status = new("svsdp_mc_read_status_t *", {"enable": 1})
        self.errors = new("svsdp_mc_read_axis_error_t *", {"enable": 1})
        self.inputs = new("svsdp_controller_inputs_t *")
        self.out = new("svsdp_controller_outputs_t *")
        self.v_max = self.ctrl.params.trajectory.v_max_mps
        self.cycles = 0

    def state(self) -> str:
        return self.ffi.string(self.lib.svsdp_mc_state_name(self.lib.svsdp_mc_axis_state(self.axis))).decode()

    def cycle(self):
        lib, meas, i = self.lib, self.plant.state.out, self.inputs
        i.x_m, i.pA_Pa, i.pB_Pa, i.wm_radps, i.dt_s = meas.x_m, meas.pA_Pa, meas.pB_Pa, meas.wm_radps, PERIOD_S
        i.drive_status = ((cm.DRIVE_ENABLED if self.out.drive_enable else 0)
                          | (cm.DRIVE_LIMIT if meas.drive_limited else 0))
        lib.svsdp_mc_power(self.axis, self.power)
        lib.svsdp_mc_move_absolute(self.axis, self.move_a)
        lib.svsdp_mc_move_absolute(self.axis, self.move_b)
        lib.svsdp_mc_stop(self.axis, self.stop)
        lib.svsdp_mc_read_status(self.axis, self.status)
        lib.svsdp_mc_read_axis_error(self.axis, self.errors)
        lib.svsdp_mc_axis_step(self.ctrl.params, self.axis, i, self.out)
        o = self.out
        self.plant.advance(o.wm_ref_radps if o.drive_enable else 0.0, o.valve_a_cmd, o.valve_b_cmd, 0.0,
                           self.substeps, o.hold_valve_a_cmd, o.hold_valve_b_cmd)
        self.cycles += 1
        assert self.errors.axis_error_id == 0, cm.fault_names(self.errors.axis_error_id)

    def run_until(self, cond, seconds: float):
        for _ in range(int(seconds / PERIOD_S)):
            if cond():
                return
            self.cycle()
        pytest.fail(f"not reached within {seconds} s (axis {self.state()}, controller "
                    f"{cm.STATES[self.out.state]})")

    def x(self) -> float:
        return self.plant.state.out.x_m


@pytest.fixture
def program(plant_params):
    return Program(plant_params)


def power_up(p: Program):
    p.power.enable = 1
    p.cycle()
    assert p.power.busy and not p.power.status and p.status.disabled   # pressurizing
    p.run_until(lambda: p.power.status, 15.0)
    p.cycle()
    assert p.status.standstill and p.state() == "Standstill"


def test_power_move_and_power_off_on_the_plant(program):
    p = program
    power_up(p)
    p.move_a.position_m, p.move_a.velocity_mps, p.move_a.execute = 0.60, 0.8 * p.v_max, 1
    p.run_until(lambda: p.move_a.done, 10.0)
    assert abs(p.x() - 0.60) < ARRIVAL_M
    assert p.status.standstill
    p.move_a.execute = 0
    p.cycle()
    p.power.enable = 0
    p.cycle()
    assert p.status.disabled
    p.cycle()
    assert p.out.drive_enable == 0 and not p.power.status


def test_aborting_move_on_the_plant(program):
    p = program
    power_up(p)
    p.move_a.position_m, p.move_a.velocity_mps, p.move_a.execute = 0.60, p.v_max, 1
    for _ in range(1500):
        p.cycle()
    assert p.move_a.active and 0.1 < p.x() < 0.55
    p.move_b.position_m, p.move_b.velocity_mps, p.move_b.execute = 0.30, p.v_max, 1
    p.cycle()
    p.cycle()
    assert p.move_a.command_aborted and p.move_b.active

    def done_in_motion():
        if not p.move_b.done:
            assert p.status.discrete_motion     # through rest, never Standstill
        return p.move_b.done
    p.run_until(done_in_motion, 15.0)
    assert abs(p.x() - 0.30) < ARRIVAL_M


def test_stop_locks_on_the_plant(program):
    p = program
    power_up(p)
    p.move_a.position_m, p.move_a.velocity_mps, p.move_a.execute = 0.60, p.v_max, 1
    for _ in range(1500):
        p.cycle()
    p.stop.execute = 1
    p.cycle()
    assert p.status.stopping
    p.run_until(lambda: p.stop.done, 5.0)
    assert p.move_a.command_aborted
    x_stopped = p.x()
    p.move_b.position_m, p.move_b.velocity_mps, p.move_b.execute = 0.20, p.v_max, 1
    for _ in range(500):                         # locked while Execute is TRUE
        p.cycle()
        assert p.status.stopping and p.stop.done and p.stop.busy
    assert p.move_b.error and p.move_b.error_id == p.lib.SVSDP_MC_ERR_STOPPING
    assert abs(p.x() - x_stopped) < 1e-3        # held at rest
    p.move_b.execute = 0
    p.stop.execute = 0
    p.cycle()
    p.cycle()
    assert p.status.standstill
    p.move_b.execute = 1
    p.run_until(lambda: p.move_b.done, 10.0)
    assert abs(p.x() - 0.20) < ARRIVAL_M
