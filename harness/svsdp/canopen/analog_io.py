"""A CiA 401 analog I/O module as a CANopen slave: the chamber pressure
transmitters in, the proportional valves' amplifier setpoints out
(configs/canopen/analog-io-cia401.eds).

Inputs 0x6401 sub 1 (pressure A), sub 2 (pressure B), INTEGER16: 4-20 mA
transmitters over 0-400 bar gauge, digitised 0 = 4 mA = 0 bar, 32000 =
20 mA = 400 bar: ``PRESSURE_UNIT_PA`` = 1250 Pa (0.5 uA) a count; below
4 mA the value goes negative (``set_wire_break``: 0 mA = -8000). TPDO1.
Outputs 0x6411 sub 1 (valve A), sub 2 (valve B), INTEGER16: 0-10 V to the
valve amplifiers for commands 0-1, 32000 = 10 V = fully open:
``VALVE_UNIT`` = 1/32000 a count, clamped to 0..1 at the API. RPDO1.
"""
from __future__ import annotations

from .node import EmulatedNode

PRESSURE_UNIT_PA = 1250.0
VALVE_UNIT = 1.0 / 32000.0
WIRE_BREAK_COUNTS = -8000          # 0 mA


class AnalogIO(EmulatedNode):
    """The CiA 401 module emulator: Pa and 0..1 at the API, counts on the bus."""

    EDS = "analog-io-cia401.eds"
    CHANNELS = {"A": 1, "B": 2}

    def __init__(self, network, node_id: int, eds=None, fixed_pdo_maps: bool = False):
        self.pressures_Pa = {"A": 0.0, "B": 0.0}
        self.wire_break = {"A": False, "B": False}
        super().__init__(network, node_id, eds, fixed_pdo_maps)

    def set_pressures(self, pA_Pa: float, pB_Pa: float) -> None:
        """The chamber pressures (gauge, Pa) the transmitters see; sent at the next cycle."""
        with self._lock:
            self.pressures_Pa = {"A": float(pA_Pa), "B": float(pB_Pa)}
            self._write()

    def set_wire_break(self, channel: str, broken: bool = True) -> None:
        """A broken transmitter loop on channel "A" or "B": 0 mA."""
        with self._lock:
            self.wire_break[channel] = broken
            self._write()

    def valve_command(self, channel: str) -> float:
        """The commanded valve opening 0..1 of channel "A" or "B" (0x6411)."""
        raw = self.get_raw(0x6411, self.CHANNELS[channel])
        return max(0.0, min(1.0, raw * VALVE_UNIT))

    @property
    def valve_commands(self) -> tuple[float, float]:
        return self.valve_command("A"), self.valve_command("B")

    def _write(self) -> None:
        for name, sub in self.CHANNELS.items():
            if self.wire_break[name]:
                counts = WIRE_BREAK_COUNTS
            else:   # the 4-20 mA loop reads up to 32767 (20.38 mA, 409.6 bar)
                counts = max(-8000, min(32767, round(self.pressures_Pa[name] / PRESSURE_UNIT_PA)))
            self.put_raw(0x6401, sub, counts)

    def _reset_application(self) -> None:
        self._write()
        for sub in self.CHANNELS.values():
            self.put_raw(0x6411, sub, 0)

    def _cycle(self, dt_s: float) -> None:
        self._write()
