"""A CiA 402 servo drive (the pump motor's drive) as a CANopen slave:
configs/canopen/drive-cia402.eds.

The power state machine (CiA 402 / IEC 61800-7-201) driven by the
controlword 0x6040, sampled once a cycle (on SYNC): transitions 0-16,
quick stop by 0x605A, fault reset on the rising edge of bit 7 (an edge
between two SDO writes of 0x6040 counts too); ``inject_fault(code)`` sends
an EMCY with the code, sets 0x603F and 0x1001 and goes through FAULT
REACTION ACTIVE (a quick-stop ramp) to FAULT; ``drop_out()`` leaves
OPERATION ENABLED without a fault (the power stage lost).

Velocity (0x60FF target, 0x606C actual): 0.001 rpm at the motor shaft,
``VELOCITY_UNIT_RADPS`` = 2 pi / 60000 rad/s a count. Modes 9 (cyclic
synchronous velocity: the target directly) and 3 (profile velocity: the
target through the 0x6083/0x6084 ramp). The speed follows its reference only
in OPERATION ENABLED; QUICK STOP ACTIVE and FAULT REACTION ACTIVE ramp to
zero on 0x6085 (0x6084 for option codes 1, 5); with the power stage off the
motor coasts (``coast_time_constant_s``).

The speed loop is the plant's drive model reduced to what a 10-20 ms cycle
resolves (``DriveDynamics``): the closed speed loop's second-order lag
(configs/plant.yaml drive.natural_frequency, drive.damping) as a first-order
lag of the same low-frequency delay 2 zeta / omega_n (1.3 ms), behind the
acceleration and speed limits (drive.acceleration_limit, drive.speed_limit).
At these cycle times the acceleration limit is what shows. Coupled to the
simulated plant (svsdp.canopen.cosim), this model's output is the plant's
speed reference (``speed_reference_radps``) and the velocity actual is the
plant's own drive model's motor speed (``set_velocity_measurement``), the
load torque the pumps' (``set_load_torque``).
"""
from __future__ import annotations

import dataclasses
import math

from .node import EmulatedNode

VELOCITY_UNIT_RADPS = 2.0 * math.pi / 60000.0   # 0x606C, 0x60FF: 0.001 rpm
RPM_RADPS = 2.0 * math.pi / 60.0                # 0x6083-0x6085: rpm/s

# power states (CiA 402) and their statusword bits 0-3, 5, 6 (with bit 4 voltage enabled)
NOT_READY = "NOT READY TO SWITCH ON"
SWITCH_ON_DISABLED = "SWITCH ON DISABLED"
READY_TO_SWITCH_ON = "READY TO SWITCH ON"
SWITCHED_ON = "SWITCHED ON"
OPERATION_ENABLED = "OPERATION ENABLED"
QUICK_STOP_ACTIVE = "QUICK STOP ACTIVE"
FAULT_REACTION_ACTIVE = "FAULT REACTION ACTIVE"
FAULT = "FAULT"
STATUSWORD = {
    NOT_READY: 0x0000,
    SWITCH_ON_DISABLED: 0x0040,
    READY_TO_SWITCH_ON: 0x0031,
    SWITCHED_ON: 0x0033,
    OPERATION_ENABLED: 0x0037,
    QUICK_STOP_ACTIVE: 0x0017,
    FAULT_REACTION_ACTIVE: 0x001F,
    FAULT: 0x0008,
}
SW_REMOTE = 0x0200
SW_TARGET_REACHED = 0x0400
SW_INTERNAL_LIMIT = 0x0800
SW_MODE_12 = 0x1000      # csv: the drive follows the target; pv: speed is not zero

MODE_PV = 3
MODE_CSV = 9
SUPPORTED_MODES = (MODE_PV, MODE_CSV)
STANDSTILL_RADPS = 0.5    # "zero speed" for the quick stop and fault reaction


def command_of(cw: int) -> str | None:
    """The device control command of a controlword (CiA 402 table of bits 0-3, 7)."""
    if cw & 0x0082 == 0x0000:
        return "disable voltage"
    if cw & 0x0086 == 0x0002:
        return "quick stop"
    if cw & 0x0087 == 0x0006:
        return "shutdown"
    if cw & 0x008F == 0x0007:
        return "switch on"            # also "disable operation"
    if cw & 0x008F == 0x000F:
        return "enable operation"     # also "switch on + enable operation"
    return None


@dataclasses.dataclass
class DriveDynamics:
    """The speed loop: a first-order lag behind acceleration and speed limits."""
    time_constant_s: float = 2 * 0.5 / 753.98     # 2 zeta / omega_n of plant.yaml's drive
    acceleration_limit_radps2: float = 9948.0
    speed_limit_radps: float = 314.2
    inertia_kgm2: float = 2.9e-3

    @classmethod
    def from_plant_yaml(cls, path=None) -> "DriveDynamics":
        """The drive section of a plant document (configs/plant.yaml by default)."""
        from .. import paths
        from ..sim.plant import load_params
        p = load_params(path or paths.config_dir() / "plant.yaml")
        return cls(time_constant_s=2 * p["drive.damping"] / p["drive.natural_frequency"],
                   acceleration_limit_radps2=p["drive.acceleration_limit"],
                   speed_limit_radps=p["drive.speed_limit"], inertia_kgm2=p["drive.inertia"])

    def step(self, w_radps: float, ref_radps: float, dt_s: float, accel_limit: float | None = None) -> float:
        ref = max(-self.speed_limit_radps, min(self.speed_limit_radps, ref_radps))
        dw = (ref - w_radps) * (1.0 - math.exp(-dt_s / self.time_constant_s)) if dt_s > 0 else 0.0
        a_max = (self.acceleration_limit_radps2 if accel_limit is None else accel_limit) * dt_s
        return w_radps + max(-a_max, min(a_max, dw))


class Drive(EmulatedNode):
    """The CiA 402 drive emulator. SI at the API (rad/s, N m); 0.001 rpm and
    per mille of the rated torque on the bus."""

    EDS = "drive-cia402.eds"

    def __init__(self, network, node_id: int, eds=None, dynamics: DriveDynamics | None = None,
                 coast_time_constant_s: float = 0.2, fixed_pdo_maps: bool = False):
        self.dynamics = dynamics or DriveDynamics()
        self.coast_time_constant_s = coast_time_constant_s
        self.state = NOT_READY
        self.state_history: list[str] = []
        self.velocity_radps = 0.0          # the emulator's speed model: the power stage's speed
        self.measured_velocity_radps = None  # a plant's motor speed, when one is coupled
        self.load_torque_Nm = 0.0
        self.torque_Nm = 0.0
        self._fault_code = 0
        self._reset_edge = False
        self._last_cw = 0
        self._profile_ref = 0.0
        self._accel_radps2 = 0.0
        super().__init__(network, node_id, eds, fixed_pdo_maps)
        self.node.add_write_callback(self._on_controlword)

    # -- the SI API -----------------------------------------------------------
    @property
    def target_velocity_radps(self) -> float:
        """The commanded speed (0x60FF) in rad/s."""
        return self.get_raw(0x60FF) * VELOCITY_UNIT_RADPS

    @property
    def velocity_actual_radps(self) -> float:
        """0x606C in rad/s: the coupled plant's motor speed, else the model's."""
        w = self.measured_velocity_radps
        return self.velocity_radps if w is None else w

    @property
    def speed_reference_radps(self) -> float:
        """What the emulator's speed model makes of the commands this cycle
        (the state, the mode's ramp, quick stop): the speed reference of a
        coupled plant's drive model (0 with the power stage off)."""
        return self.velocity_radps if self.state in (OPERATION_ENABLED, QUICK_STOP_ACTIVE,
                                                     FAULT_REACTION_ACTIVE) else 0.0

    def set_velocity_measurement(self, w_radps: float | None) -> None:
        """The motor speed of a coupled plant (its drive model), reported as
        0x606C instead of the emulator's own model; None to go back."""
        with self._lock:
            self.measured_velocity_radps = None if w_radps is None else float(w_radps)

    @property
    def enabled(self) -> bool:
        return self.state == OPERATION_ENABLED

    @property
    def mode(self) -> int:
        return self.get_raw(0x6061)

    def set_load_torque(self, torque_Nm: float) -> None:
        """The pumps' load torque on the shaft (from a plant); the torque
        actual is the load plus the rotor's inertia times its acceleration."""
        with self._lock:
            self.load_torque_Nm = float(torque_Nm)

    def inject_fault(self, code: int = 0x2310, register: int = 0x03, data: bytes = b"") -> None:
        """A drive fault: an EMCY with ``code`` (default 0x2310, continuous
        over-current) and error register ``register`` (bit 0 generic, bit 1
        current), 0x603F = code, then FAULT REACTION ACTIVE and FAULT."""
        with self._lock:
            self._enter_fault(code, register, data)

    def drop_out(self, state: str = SWITCH_ON_DISABLED) -> None:
        """The power stage turns off by itself without a fault (the DC link
        lost, a safe torque off): from OPERATION ENABLED to ``state``
        (SWITCH ON DISABLED by default), no EMCY; the motor coasts."""
        with self._lock:
            self._set_state(state)

    @property
    def fault_code(self) -> int:
        return self._fault_code

    # -- the device -----------------------------------------------------------
    def _reset_application(self) -> None:
        self.state = NOT_READY
        self.velocity_radps = 0.0
        self._fault_code = 0
        self._set_state(NOT_READY)

    def _set_state(self, state: str) -> None:
        if not self.state_history or self.state_history[-1] != state:
            self.state_history.append(state)
        self.state = state
        self._write_statusword()

    def _write_statusword(self) -> None:
        sw = STATUSWORD[self.state] | SW_REMOTE
        if self.state == OPERATION_ENABLED:
            target = self._reference_radps()
            if abs(self.velocity_actual_radps - target) < 2 * STANDSTILL_RADPS:
                sw |= SW_TARGET_REACHED
            if self.get_raw(0x6061) == MODE_CSV or abs(self.velocity_actual_radps) > STANDSTILL_RADPS:
                sw |= SW_MODE_12
        self.put_raw(0x6041, 0, sw)

    def _enter_fault(self, code: int, register: int, data: bytes) -> None:
        self._fault_code = code
        self.put_raw(0x603F, 0, code)
        self.put_raw(0x1001, 0, register | 0x01)
        self.node.emcy.send(code, register | 0x01, data)
        if self.state not in (FAULT, FAULT_REACTION_ACTIVE):
            self._set_state(FAULT_REACTION_ACTIVE)

    def _on_controlword(self, index, subindex, od, data) -> None:
        if index != 0x6040:
            return
        cw = int.from_bytes(data[:2], "little")
        old = self.get_raw(0x6040)
        if cw & 0x80 and not old & 0x80:
            self._reset_edge = True

    def _reference_radps(self) -> float:
        if self.get_raw(0x6061) == MODE_PV:
            return self._profile_ref
        return self.target_velocity_radps

    def _transition(self, cw: int) -> None:
        cmd = command_of(cw)
        s = self.state
        qs_option = self.get_raw(0x605A)
        if s == NOT_READY:
            self._set_state(SWITCH_ON_DISABLED)                             # 1
        elif s == SWITCH_ON_DISABLED:
            if cmd == "shutdown":
                self._set_state(READY_TO_SWITCH_ON)                         # 2
        elif s == READY_TO_SWITCH_ON:
            if cmd == "switch on":
                self._set_state(SWITCHED_ON)                                # 3
            elif cmd == "enable operation":
                self._set_state(SWITCHED_ON)                                # 3 + 4
                self._set_state(OPERATION_ENABLED)
            elif cmd in ("disable voltage", "quick stop"):
                self._set_state(SWITCH_ON_DISABLED)                         # 7
        elif s == SWITCHED_ON:
            if cmd == "enable operation":
                self._set_state(OPERATION_ENABLED)                          # 4
            elif cmd == "shutdown":
                self._set_state(READY_TO_SWITCH_ON)                         # 6
            elif cmd in ("disable voltage", "quick stop"):
                self._set_state(SWITCH_ON_DISABLED)                         # 10
        elif s == OPERATION_ENABLED:
            if cmd == "switch on":
                self._set_state(SWITCHED_ON)                                # 5
            elif cmd == "shutdown":
                self._set_state(READY_TO_SWITCH_ON)                         # 8
            elif cmd == "disable voltage":
                self._set_state(SWITCH_ON_DISABLED)                         # 9
            elif cmd == "quick stop":
                self._set_state(QUICK_STOP_ACTIVE)                          # 11
        elif s == QUICK_STOP_ACTIVE:
            if cmd == "disable voltage":
                self._set_state(SWITCH_ON_DISABLED)                         # 12
            elif cmd == "enable operation" and qs_option in (5, 6, 7, 8):
                self._set_state(OPERATION_ENABLED)                          # 16
        elif s == FAULT:
            if self._reset_edge:
                self._fault_code = 0
                self.put_raw(0x603F, 0, 0)
                self.put_raw(0x1001, 0, 0)
                self.node.emcy.reset()                                      # EMCY 0x0000
                self._set_state(SWITCH_ON_DISABLED)                         # 15

    def _cycle(self, dt_s: float) -> None:
        cw = self.get_raw(0x6040)
        if cw & 0x80 and not self._last_cw & 0x80:
            self._reset_edge = True
        self._last_cw = cw
        mode = self.get_raw(0x6060)
        if mode in SUPPORTED_MODES:
            self.put_raw(0x6061, 0, mode)
        if self.state != FAULT_REACTION_ACTIVE:
            self._transition(cw)
        self._reset_edge = False
        w0 = self.velocity_radps
        dyn = self.dynamics
        qs_option = self.get_raw(0x605A)
        if self.state == OPERATION_ENABLED:
            target = self.target_velocity_radps
            if self.get_raw(0x6061) == MODE_PV:
                accel = (self.get_raw(0x6083) if abs(target) > abs(self._profile_ref) else self.get_raw(0x6084))
                step = accel * RPM_RADPS * dt_s
                self._profile_ref += max(-step, min(step, target - self._profile_ref))
            else:
                self._profile_ref = w0
            self.velocity_radps = dyn.step(w0, self._reference_radps(), dt_s)
        elif self.state in (QUICK_STOP_ACTIVE, FAULT_REACTION_ACTIVE):
            ramp = self.get_raw(0x6084) if (self.state == QUICK_STOP_ACTIVE and qs_option in (1, 5)) \
                else self.get_raw(0x6085)
            self.velocity_radps = dyn.step(w0, 0.0, dt_s, accel_limit=ramp * RPM_RADPS)
            self._profile_ref = self.velocity_radps
            if abs(self.velocity_radps) < STANDSTILL_RADPS and abs(self.velocity_actual_radps) < STANDSTILL_RADPS:
                self.velocity_radps = 0.0
                if self.state == FAULT_REACTION_ACTIVE:
                    self._set_state(FAULT)                                  # 14
                elif qs_option in (1, 2):
                    self._set_state(SWITCH_ON_DISABLED)                     # 12 (automatic)
        else:                                  # power stage off: the motor coasts
            self.velocity_radps = w0 * math.exp(-dt_s / self.coast_time_constant_s) if dt_s > 0 else w0
            if abs(self.velocity_radps) < 1e-3:
                self.velocity_radps = 0.0
            self._profile_ref = 0.0
        self._accel_radps2 = (self.velocity_radps - w0) / dt_s if dt_s > 0 else 0.0
        self.write_actuals()

    def write_actuals(self) -> None:
        """0x6077 torque actual (the rotor's inertia times the model's
        acceleration plus the load torque, 0 unpowered), 0x606C velocity
        actual and the statusword from the present state and measurement
        (a coupled plant calls it after giving the new motor speed)."""
        with self._lock:
            powered = self.state in (OPERATION_ENABLED, QUICK_STOP_ACTIVE, FAULT_REACTION_ACTIVE)
            self.torque_Nm = (self.dynamics.inertia_kgm2 * self._accel_radps2 + self.load_torque_Nm) if powered else 0.0
            rated_Nm = self.get_raw(0x6076) * 1e-3
            permille = round(1000.0 * self.torque_Nm / rated_Nm) if rated_Nm > 0 else 0
            self.put_raw(0x6077, 0, max(-32768, min(32767, permille)))
            self.put_raw(0x606C, 0, max(-2**31, min(2**31 - 1,
                                                    round(self.velocity_actual_radps / VELOCITY_UNIT_RADPS))))
            self._write_statusword()
