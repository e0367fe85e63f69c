"""The emulated rig: the three CANopen emulators around the simulated plant
(svsdp.sim.plant), in lock-step with the master's SYNC.

Each SYNC is one period ``period_s`` of plant time (the master's SYNC
period: its cycle period times its SYNC spacing), whatever the wall clock
says: the emulators take the RPDOs the master sent before it (CiA 301: a
synchronous RPDO acts at the next SYNC); the drive emulator runs its state
machine and speed model for the period; the plant advances the period with
the drive's speed reference (its state machine, the mode's ramp, the quick
stop; 0 with the power stage off), the I/O module's valve setpoints as the
valve commands (load-hold valves open) and ``load_force_N``; the encoder
gets the new rod position, the I/O module the new chamber pressures, the
drive the plant's motor speed as its velocity actual (the plant's drive
model: the closed speed loop, configs/plant.yaml drive.*) and the pumps'
torque as its load; then every emulator sends its TPDOs at once. So the
plant's time is the master's SYNC count, and a slow Python process changes
nothing as long as it answers before the master's next read (the runtime
holds an input that came late: ``answer_s`` has each SYNC's handling time
for the caller to count).

The emulators are ``clocked_externally`` while coupled: a node stopped
(``EmulatedNode.stop``) is skipped; its inputs to the plant keep their last
value.
"""
from __future__ import annotations

import time

from .analog_io import AnalogIO
from .drive import Drive
from .position import PositionSensor


class PlantCoupling:
    def __init__(self, plant, drive: Drive, position: PositionSensor, io: AnalogIO,
                 period_s: float = 0.005, load_force_N: float = 0.0):
        self.plant, self.drive, self.position, self.io = plant, drive, position, io
        self.nodes = (drive, position, io)
        self.n_steps = round(period_s / plant.dt_s)
        if self.n_steps < 1 or abs(self.n_steps * plant.dt_s - period_s) > 1e-9 * period_s:
            raise ValueError(f"PlantCoupling: period_s {period_s!r} s: expected a whole multiple of the plant's "
                             f"integration step {plant.dt_s!r} s")
        self.period_s = period_s
        self.load_force_N = load_force_N
        self.syncs = 0                      # SYNCs handled: plant time = syncs * period_s
        self.answer_s: list[float] = []     # per SYNC: reception to the last TPDO sent, s (time.monotonic)
        self.error: Exception | None = None
        self._sync_cob = None
        self._publish()

    @property
    def plant_time_s(self) -> float:
        return self.syncs * self.period_s

    def _publish(self) -> None:
        out = self.plant.outputs
        self.position.set_position(out["x_m"])
        self.io.set_pressures(out["pA_Pa"], out["pB_Pa"])
        self.drive.set_load_torque(out["pump_torque_Nm"])
        self.drive.set_velocity_measurement(out["wm_radps"])

    def step(self) -> None:
        """One SYNC: the RPDOs, the drive's period, the plant's period, the TPDOs of the new state."""
        t0 = time.monotonic()
        running = [n for n in self.nodes if n._running]
        for node in running:
            node.take_rpdos()
        if self.drive._running:
            self.drive.run_cycle(self.period_s)
        valve_a, valve_b = self.io.valve_commands
        self.plant.advance(self.drive.speed_reference_radps, valve_a, valve_b, self.load_force_N, self.n_steps)
        self._publish()
        self.drive.write_actuals()          # 0x606C, 0x6077, the statusword of the new state
        for node in running:
            node.send_tpdos()
        self.syncs += 1
        self.answer_s.append(time.monotonic() - t0)

    def _on_sync(self, can_id, data, timestamp) -> None:
        if self.error is not None:
            return
        try:
            self.step()
        except Exception as exc:            # reported to the caller by stop()
            self.error = exc

    def start(self) -> None:
        """Take over the emulators' cycle: step on every SYNC from now on."""
        self._sync_cob = self.drive.get_raw(0x1005) & 0x7FF
        for node in self.nodes:
            node.clocked_externally = True
        self.drive.network.subscribe(self._sync_cob, self._on_sync)

    def stop(self) -> None:
        if self._sync_cob is not None:
            self.drive.network.unsubscribe(self._sync_cob, self._on_sync)
            self._sync_cob = None
        for node in self.nodes:
            node.clocked_externally = False
        self.drive.set_velocity_measurement(None)
        if self.error is not None:
            raise self.error
