"""What the three emulators share: a python-canopen LocalNode on a Network,
its NMT slave (boot-up, heartbeat 0x1017), its PDOs as the object dictionary
configures them (a master may remap them over SDO), and one cycle per SYNC.

PDO remapping over SDO is checked as a node with dynamic mapping does
(CiA 301 7.4.7.2, 7.5.2.35-38): the mapping (0x1600.. / 0x1A00..) may change
only while its PDO is not valid (COB-ID bit 31 set) and, for the entries,
while sub 0 is 0 (else abort 0x06010000); an entry must name an object of
the dictionary (0x06020000 / 0x06090011) that is PDO-mappable (0x06040041)
with its size in bits (0x06040041); sub 0 = k needs entries 1..k of at most
64 bits together (0x06040042); a valid PDO's COB-ID may change only bit 31
(0x06090030). ``fixed_pdo_maps=True`` makes the node one with a fixed
mapping: every write to a mapping object is refused as read only
(0x06010002), the EDS defaults stay. ``sdo_aborts`` lists what the node
refused: (index, subindex, abort code).

One cycle (on each SYNC, or on the emulator's own timer when started with
``period_s`` for a free-running node without a SYNC producer):

1. the RPDOs with a synchronous transmission type (0-240) received since the
   last SYNC are applied to the object dictionary (CiA 301: applied at the
   next SYNC); event-driven RPDOs (254, 255) are applied on reception;
2. ``_cycle(dt_s)``: the device's behaviour (state machine, model);
3. in NMT OPERATIONAL, the TPDOs are sent: transmission type 1-240 every
   n-th SYNC, 0 and 254/255 when their data changed.

A node whose ``clocked_externally`` is set ignores the SYNC itself: a
coupling (svsdp.canopen.cosim) runs the three steps on its SYNC, with the
plant stepped between them (``take_rpdos``, ``run_cycle``, ``send_tpdos``).

The values live in the LocalNode's data store in the raw units of the
object dictionary (what an SDO upload returns); the subclasses convert at
their SI API. Callbacks run in the network's receive thread; ``_lock``
guards what the API and the cycle share.
"""
from __future__ import annotations

import logging
import pathlib
import threading
import time

import canopen
from canopen.objectdictionary import ODArray, ODRecord
from canopen.sdo import SdoAbortedError

from .. import paths

logger = logging.getLogger(__name__)

SYNC_TYPES = range(0, 241)       # CiA 301 transmission types applied / sent on SYNC
PDO_CONFIG = range(0x1400, 0x1C00)  # RPDO/TPDO communication and mapping parameters
PDO_COMM = (range(0x1400, 0x1600), range(0x1800, 0x1A00))
PDO_MAPPING = (range(0x1600, 0x1800), range(0x1A00, 0x1C00))
COB_ID_NOT_VALID = 0x80000000
ABORT_UNSUPPORTED_ACCESS = 0x06010000
ABORT_READ_ONLY = 0x06010002
ABORT_NO_OBJECT = 0x06020000
ABORT_NOT_MAPPABLE = 0x06040041
ABORT_MAP_TOO_LONG = 0x06040042
ABORT_NO_SUBINDEX = 0x06090011
ABORT_INVALID_VALUE = 0x06090030
NMT_OPERATIONAL = 5
DT_MAX_S = 0.1                   # one cycle integrates at most this long (a stalled SYNC)


def eds_path(name: str) -> pathlib.Path:
    """configs/canopen/NAME (the emulators' EDS files)."""
    return paths.config_dir() / "canopen" / name


class EmulatedNode:
    """A CANopen slave on ``network`` (a connected canopen.Network) at
    ``node_id``, its object dictionary from ``eds``."""

    EDS = ""   # the file name in configs/canopen/

    def __init__(self, network: canopen.Network, node_id: int, eds: str | pathlib.Path | None = None,
                 fixed_pdo_maps: bool = False):
        self.network = network
        self.fixed_pdo_maps = fixed_pdo_maps
        self.sdo_aborts: list[tuple[int, int, int]] = []
        self.eds = pathlib.Path(eds) if eds is not None else eds_path(self.EDS)
        self.node = network.create_node(node_id, str(self.eds))
        self.id = node_id
        self._lock = threading.RLock()
        self._pdo_dirty = True
        self._sync_count = 0
        self._last_cycle = None
        self._last_sent: dict[int, bytes] = {}
        self._rpdo_pending: set[int] = set()
        self._running = False
        self.clocked_externally = False  # a coupling runs the cycle on SYNC (cosim.PlantCoupling)
        self.tpdos_silent = False        # silence_tpdos(): no TPDO, the heartbeat goes on
        self._timer: threading.Thread | None = None
        self._timer_stop = threading.Event()
        self.node.add_write_callback(self._on_sdo_write)
        for rpdo in self.node.rpdo.map.values():
            rpdo.add_callback(self._on_rpdo)

    # -- raw object access (no write callbacks) ------------------------------
    def _od(self, index: int, subindex: int = 0):
        obj = self.node.object_dictionary[index]
        return obj[subindex] if isinstance(obj, (ODRecord, ODArray)) else obj

    def get_raw(self, index: int, subindex: int = 0):
        """An object's value in its raw unit (what an SDO upload returns)."""
        return self._od(index, subindex).decode_raw(self.node.get_data(index, subindex))

    def put_raw(self, index: int, subindex: int, value) -> None:
        """Set an object's raw value as the device does (no write callbacks)."""
        od = self._od(index, subindex)
        self.node.data_store.setdefault(index, {})[subindex] = bytes(od.encode_raw(value))

    # -- life cycle -----------------------------------------------------------
    def start(self, period_s: float | None = None) -> None:
        """Boot: the boot-up message, PRE-OPERATIONAL, the heartbeat of 0x1017;
        then cycle on each SYNC, or every ``period_s`` without one."""
        self._sync_cob = self.get_raw(0x1005) & 0x7FF
        self.network.subscribe(self._sync_cob, self._on_sync)
        self.network.subscribe(0, self._on_nmt)   # after the NmtSlave's own subscription
        self._running = True
        self._boot()
        if period_s is not None:
            self._timer_stop.clear()
            self._timer = threading.Thread(target=self._run_timer, args=(period_s,), daemon=True,
                                           name=f"canopen-emulator-{self.id}")
            self._timer.start()

    def stop(self) -> None:
        """Stop cycling, the heartbeat and any periodic transmission."""
        self._running = False
        if self._timer is not None:
            self._timer_stop.set()
            self._timer.join(timeout=2.0)
            self._timer = None
        self.network.unsubscribe(self._sync_cob, self._on_sync)
        self.network.unsubscribe(0, self._on_nmt)
        self.node.nmt.stop_heartbeat()

    def silence_tpdos(self, silent: bool = True) -> None:
        """A PDO that stops: no TPDO from now on (or again with False) while
        the node stays OPERATIONAL and its heartbeat goes on."""
        with self._lock:
            self.tpdos_silent = silent

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop()

    def _boot(self) -> None:
        nmt = self.node.nmt
        nmt.send_command(0x81)     # INITIALISING: sends the boot-up message (0x700 + id, 0x00)
        nmt.send_command(0x80)     # PRE-OPERATIONAL: starts the heartbeat from 0x1017
        with self._lock:
            self._pdo_dirty = True
            self._reset_application()

    def _reset_application(self) -> None:
        """Subclasses: the device's state after a boot."""

    @property
    def nmt_state(self) -> str:
        return self.node.nmt.state

    def _on_nmt(self, can_id, data, timestamp) -> None:
        cmd, node_id = data[0], data[1]
        if node_id not in (0, self.id) or not self._running:
            return
        if cmd in (0x81, 0x82):            # reset node / communication: defaults, boot again
            with self._lock:
                store = self.node.data_store
                for index in [i for i in store if cmd == 0x81 or 0x1000 <= i < 0x2000]:
                    del store[index]        # 0x81: every object; 0x82: the communication area
            self._boot()
        elif cmd == 0x01:
            with self._lock:
                self._pdo_dirty = True

    def _on_sdo_write(self, index, subindex, od, data) -> None:
        if index in PDO_CONFIG:
            try:
                self._check_pdo_write(index, subindex, int.from_bytes(data, "little"))
            except SdoAbortedError as e:
                self.sdo_aborts.append((index, subindex, e.code))
                raise
            self._pdo_dirty = True

    def _check_pdo_write(self, index: int, subindex: int, value: int) -> None:
        """Refuse a PDO parameter write as a node with dynamic mapping does
        (or, fixed_pdo_maps, any mapping write): SdoAbortedError."""
        if any(index in r for r in PDO_COMM):
            if subindex == 1:
                old = self.get_raw(index, 1)
                if not old & COB_ID_NOT_VALID and not value & COB_ID_NOT_VALID and (old ^ value) & 0x7FF:
                    raise SdoAbortedError(ABORT_INVALID_VALUE)     # a valid PDO's COB-ID
            return
        if self.fixed_pdo_maps:
            raise SdoAbortedError(ABORT_READ_ONLY)
        comm = index - 0x200
        if not self.get_raw(comm, 1) & COB_ID_NOT_VALID:
            raise SdoAbortedError(ABORT_UNSUPPORTED_ACCESS)        # the PDO is valid
        if subindex == 0:
            bits = 0
            for sub in range(1, value + 1):
                entry = self.get_raw(index, sub) if sub in self.node.object_dictionary[index] else 0
                bits += entry & 0xFF
                if entry == 0 or bits > 64:
                    raise SdoAbortedError(ABORT_MAP_TOO_LONG)
            return
        if self.get_raw(index, 0) != 0:
            raise SdoAbortedError(ABORT_UNSUPPORTED_ACCESS)        # entries only while sub 0 is 0
        obj_index, obj_sub, bits = value >> 16, (value >> 8) & 0xFF, value & 0xFF
        od = self.node.object_dictionary
        if obj_index not in od:
            raise SdoAbortedError(ABORT_NO_OBJECT)
        obj = od[obj_index]
        if isinstance(obj, (ODRecord, ODArray)):
            if obj_sub not in obj:
                raise SdoAbortedError(ABORT_NO_SUBINDEX)
            obj = obj[obj_sub]
        if not obj.pdo_mappable or len(obj) != bits:
            raise SdoAbortedError(ABORT_NOT_MAPPABLE)

    # -- PDOs -----------------------------------------------------------------
    def _configure_pdos(self) -> None:
        """Read the PDO configuration from the object dictionary (as the
        master left it) into the LocalNode's PDO maps."""
        for rpdo in self.node.rpdo.map.values():     # a remapped COB-ID: drop the old one
            self._unsubscribe(rpdo)
        self.node.rpdo.read()            # subscribes the enabled RPDOs
        self.node.tpdo.read()
        for tpdo in self.node.tpdo.map.values():     # our own TPDOs are not for us to receive
            self._unsubscribe(tpdo)
        self._last_sent.clear()
        self._pdo_dirty = False

    def _unsubscribe(self, pdo_map) -> None:
        if pdo_map.on_message in self.network.subscribers.get(pdo_map.cob_id, []):
            self.network.unsubscribe(pdo_map.cob_id, pdo_map.on_message)

    def _on_rpdo(self, pdo_map) -> None:
        if pdo_map.trans_type in SYNC_TYPES:
            with self._lock:
                self._rpdo_pending.add(pdo_map.cob_id)
        else:
            with self._lock:
                self._apply_rpdo(pdo_map)

    def _apply_rpdo(self, pdo_map) -> None:
        if self.nmt_state != "OPERATIONAL":
            return
        for var in pdo_map:
            if var.length:
                self.node.set_data(var.index, var.subindex, var.get_data())

    def send_tpdos(self, on_sync: bool = True) -> None:
        """Step 3 of the cycle: the TPDOs that are due (in NMT OPERATIONAL)."""
        with self._lock:
            if self.nmt_state != "OPERATIONAL" or self.tpdos_silent:
                return
            for tpdo in self.node.tpdo.map.values():
                if not tpdo.enabled or not tpdo.map:
                    continue
                for var in tpdo:
                    if var.length:
                        var.set_data(self.node.get_data(var.index, var.subindex))
                data = bytes(tpdo.data)
                tt = tpdo.trans_type
                if 1 <= tt <= 240:
                    due = on_sync and self._sync_count % tt == 0
                else:                                          # 0 (acyclic sync), 254, 255: on change
                    due = (on_sync or tt >= 254) and self._last_sent.get(tpdo.cob_id) != data
                if due:
                    self.network.send_message(tpdo.cob_id, data)
                    self._last_sent[tpdo.cob_id] = data

    # -- the cycle ------------------------------------------------------------
    def _on_sync(self, can_id, data, timestamp) -> None:
        if self._running and not self.clocked_externally:
            self._step(on_sync=True)

    def _run_timer(self, period_s: float) -> None:
        while not self._timer_stop.wait(period_s):
            if self._running:
                self._step(on_sync=False)

    def _step(self, on_sync: bool) -> None:
        now = time.monotonic()
        with self._lock:
            dt = 0.0 if self._last_cycle is None else min(now - self._last_cycle, DT_MAX_S)
            self._last_cycle = now
            self.take_rpdos(on_sync)
            self.run_cycle(dt)
            self.send_tpdos(on_sync)

    def take_rpdos(self, on_sync: bool = True) -> None:
        """Step 1 of the cycle: the PDO configuration as the master left it,
        and on SYNC the synchronous RPDOs received since the last one."""
        with self._lock:
            if self._pdo_dirty:
                self._configure_pdos()
            if on_sync:
                self._sync_count += 1
                for rpdo in self.node.rpdo.map.values():
                    if rpdo.cob_id in self._rpdo_pending:
                        self._apply_rpdo(rpdo)
                self._rpdo_pending.clear()

    def run_cycle(self, dt_s: float) -> None:
        """Step 2 of the cycle: ``dt_s`` of the device's behaviour."""
        with self._lock:
            try:
                self._cycle(dt_s)
            except Exception:              # a broken model must not kill the receive thread
                logger.exception("node %d: cycle failed", self.id)

    def _cycle(self, dt_s: float) -> None:
        """Subclasses: one cycle of the device's behaviour."""
