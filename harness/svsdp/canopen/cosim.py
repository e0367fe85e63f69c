"""The emulated rig: the three CANopen emulators around the simulated plant
(svsdp.sim.plant), stepped in wall-clock time by a thread of its own.

Each period: the plant advances with the drive emulator's speed
reference (its state machine, the mode's ramp, the quick stop; 0 with the
power stage off), the I/O module's valve setpoints as the valve commands
(load-hold valves open) and ``load_force_N``; then the encoder gets the rod
position, the I/O module the chamber pressures, and the drive the plant's
motor speed as its velocity actual (the plant's drive model: the closed
speed loop, configs/plant.yaml drive.*) and the pumps' torque as its load.
"""
from __future__ import annotations

import threading
import time

from .analog_io import AnalogIO
from .drive import Drive
from .position import PositionSensor


class PlantCoupling:
    def __init__(self, plant, drive: Drive, position: PositionSensor, io: AnalogIO,
                 period_s: float = 0.005, load_force_N: float = 0.0):
        self.plant, self.drive, self.position, self.io = plant, drive, position, io
        self.period_s = period_s
        self.load_force_N = load_force_N
        self.n_steps = max(1, round(period_s / plant.dt_s))
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.error: Exception | None = None
        self._publish()

    def _publish(self) -> None:
        out = self.plant.outputs
        self.position.set_position(out["x_m"])
        self.io.set_pressures(out["pA_Pa"], out["pB_Pa"])
        self.drive.set_load_torque(out["pump_torque_Nm"])
        self.drive.set_velocity_measurement(out["wm_radps"])

    def step(self) -> None:
        """One period of plant time."""
        valve_a, valve_b = self.io.valve_commands
        self.plant.advance(self.drive.speed_reference_radps, valve_a, valve_b, self.load_force_N, self.n_steps)
        self._publish()

    def _run(self) -> None:
        period = self.n_steps * self.plant.dt_s
        next_t = time.monotonic()
        try:
            while not self._stop.is_set():
                self.step()
                next_t += period
                delay = next_t - time.monotonic()
                if delay > 0:
                    self._stop.wait(delay)
                else:                       # behind: do not try to catch up in a burst
                    next_t = time.monotonic()
        except Exception as exc:            # reported to the caller by stop()
            self.error = exc

    def start(self) -> None:
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, daemon=True, name="canopen-plant")
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        self.drive.set_velocity_measurement(None)
        if self.error is not None:
            raise self.error
