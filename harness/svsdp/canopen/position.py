"""A CiA 406 absolute linear encoder on the cylinder rod as a CANopen slave:
configs/canopen/position-cia406.eds.

Position value 0x6004 (UNSIGNED32) in ``POSITION_UNIT_M`` = 1 um a count
(0x6005 sub 1, the measuring step, 1000 nm), 0 with the cylinder fully
retracted (x = 0 in configs/plant.yaml), plus the preset 0x6010; sent in
TPDO1 on every SYNC by default. ``set_position(x_m)`` from a plant.
"""
from __future__ import annotations

from .node import EmulatedNode

POSITION_UNIT_M = 1e-6


class PositionSensor(EmulatedNode):
    """The CiA 406 encoder emulator: metres at the API, 1 um counts on the bus."""

    EDS = "position-cia406.eds"

    def __init__(self, network, node_id: int, eds=None, fixed_pdo_maps: bool = False):
        self.x_m = 0.0
        super().__init__(network, node_id, eds, fixed_pdo_maps)

    @property
    def step_m(self) -> float:
        """The measuring step (0x6005 sub 1, nm) in metres."""
        return self.get_raw(0x6005, 1) * 1e-9

    def set_position(self, x_m: float) -> None:
        """The rod position in m (0 = fully retracted); sent at the next cycle."""
        with self._lock:
            self.x_m = float(x_m)
            self._write()

    def _write(self) -> None:
        counts = round(self.x_m / self.step_m) + self.get_raw(0x6010)
        self.put_raw(0x6004, 0, max(0, min(2**32 - 1, counts)))

    def _reset_application(self) -> None:
        self._write()

    def _cycle(self, dt_s: float) -> None:
        self._write()
