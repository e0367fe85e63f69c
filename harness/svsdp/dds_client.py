"""A small DDS client of the SvSDP runtime (cyclonedds Python binding).

    with RuntimeClient(domain_id, "configs/cyclonedds.xml") as rt:
        rt.wait_for(lambda s: s.running, timeout_s=5)
        cid = rt.send_command("MOVE_TO", 0.05)
        rt.wait_for(lambda s: s.last_command_id == cid, timeout_s=2)
        samples = rt.take_telemetry()

Readers: svsdp/telemetry (best effort) and svsdp/status (reliable,
transient-local: the newest status at once, also for a late joiner).
Writers: svsdp/command (reliable, keep all) and svsdp/setpoint (reliable,
keep last 8). The QoS mirror runtime/src/rt_dds.c.

Nothing here runs in the background: samples are taken from the readers by
poll() and by every method that waits, and every wait has a timeout. Not
thread-safe: one client per thread.
"""
from __future__ import annotations

import math
import pathlib
import threading
import time
from collections import deque
from typing import Callable, Deque, List, Optional, Union

from cyclonedds.core import DDSException, InstanceState, Policy, Qos, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from .io.dds_types import (TOPIC_COMMAND, TOPIC_SETPOINT, TOPIC_STATUS, TOPIC_TELEMETRY, Command, CommandKind,
                           Setpoint, Status, Telemetry)

__all__ = ["RuntimeClient", "CommandKind", "Command", "Setpoint", "Status", "Telemetry", "command_kind"]

_TAKE_BATCH = 256

# One cyclonedds Domain (the configuration) per domain id and process, shared
# by the clients of that id: deleting a Domain deletes its participants.
_domains: dict = {}
_domains_lock = threading.Lock()


def _acquire_domain(domain_id: int, config_path: Optional[Union[str, pathlib.Path]]) -> None:
    with _domains_lock:
        entry = _domains.get(domain_id)
        if entry is not None:
            entry[1] += 1
            return
        domain = None
        if config_path is not None:
            path = pathlib.Path(config_path).resolve()
            if not path.is_file():
                raise FileNotFoundError(f"Cyclone DDS configuration {path} not found")
            try:
                domain = Domain(domain_id, f"file://{path}")
            except DDSException:
                # the domain exists already in this process (made outside this
                # module): its configuration stays
                domain = None
        _domains[domain_id] = [domain, 1]


def _release_domain(domain_id: int) -> None:
    with _domains_lock:
        entry = _domains.get(domain_id)
        if entry is None:
            return
        entry[1] -= 1
        if entry[1] <= 0:
            del _domains[domain_id]
            _delete(entry[0])


def _delete(entity) -> None:
    """Delete a cyclonedds entity now rather than at garbage collection."""
    if entity is not None:
        try:
            entity.__del__()
        except DDSException:
            pass


def command_kind(kind: Union[CommandKind, int, str]) -> CommandKind:
    """CommandKind from the enum, its value or its name ("MOVE_TO" or "COMMAND_MOVE_TO")."""
    if isinstance(kind, CommandKind):
        return kind
    if isinstance(kind, str):
        name = kind.upper()
        return CommandKind[name if name.startswith("COMMAND_") else "COMMAND_" + name]
    return CommandKind(int(kind))


class RuntimeClient:
    """Participant in `domain_id` (configuration `config_path`, a Cyclone XML
    file; None: CYCLONEDDS_URI or the defaults) with the runtime's readers and
    writers."""

    def __init__(self, domain_id: int, config_path: Optional[Union[str, pathlib.Path]] = None, *,
                 telemetry_depth: int = 100000, status_depth: int = 10000):
        self.domain_id = int(domain_id)
        _acquire_domain(self.domain_id, config_path)
        self._closed = False
        try:
            self._participant = DomainParticipant(self.domain_id)
            dp = self._participant
            self._topics = [Topic(dp, TOPIC_TELEMETRY, Telemetry), Topic(dp, TOPIC_STATUS, Status),
                            Topic(dp, TOPIC_COMMAND, Command), Topic(dp, TOPIC_SETPOINT, Setpoint)]
            t_tel, t_st, t_cmd, t_sp = self._topics
            reliable = Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1))
            self._telemetry_reader = DataReader(dp, t_tel, qos=Qos(
                Policy.Reliability.BestEffort, Policy.Durability.Volatile, Policy.History.KeepLast(4096)))
            self._status_reader = DataReader(dp, t_st, qos=Qos(
                reliable, Policy.Durability.TransientLocal, Policy.History.KeepLast(64)))
            self._command_writer = DataWriter(dp, t_cmd, qos=Qos(
                reliable, Policy.Durability.Volatile, Policy.History.KeepAll))
            self._setpoint_writer = DataWriter(dp, t_sp, qos=Qos(
                reliable, Policy.Durability.Volatile, Policy.History.KeepLast(8)))
            any_state = SampleState.Any | ViewState.Any | InstanceState.Any
            self._conditions = [ReadCondition(self._telemetry_reader, any_state),
                                ReadCondition(self._status_reader, any_state)]
            self._waitset = WaitSet(dp)
            for c in self._conditions:
                self._waitset.attach(c)
        except BaseException:
            self._closed = True
            _release_domain(self.domain_id)
            raise
        self._telemetry: Deque[Telemetry] = deque(maxlen=telemetry_depth)
        self.statuses: Deque[Status] = deque(maxlen=status_depth)
        self._latest: Optional[Status] = None
        self._next_id = 1
        self._next_seq = 0

    # ---- reception ----------------------------------------------------

    def _poll(self) -> List[Status]:
        """Take what has arrived (no waiting); the new statuses."""
        while True:
            raw = self._telemetry_reader.take(N=_TAKE_BATCH)
            self._telemetry.extend(s for s in raw if isinstance(s, Telemetry))
            if len(raw) < _TAKE_BATCH:
                break
        new: List[Status] = []
        while True:
            raw = self._status_reader.take(N=_TAKE_BATCH)
            new.extend(s for s in raw if isinstance(s, Status))  # not the invalid samples
            if len(raw) < _TAKE_BATCH:
                break
        if new:
            self.statuses.extend(new)
            self._latest = new[-1]
        return new

    def poll(self) -> int:
        """Take what has arrived (no waiting); the number of new statuses."""
        return len(self._poll())

    def _wait(self, timeout_s: float) -> None:
        """Wait for data on either reader, at most timeout_s."""
        if timeout_s > 0:
            self._waitset.wait(duration(seconds=min(timeout_s, 0.1)))

    def latest_status(self, timeout_s: float = 0.0) -> Optional[Status]:
        """The newest status, waiting up to timeout_s for the first one; None if none came."""
        deadline = time.monotonic() + timeout_s
        self.poll()
        while self._latest is None:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            self._wait(left)
            self.poll()
        return self._latest

    def wait_for(self, predicate: Callable[[Status], bool], timeout_s: float) -> Status:
        """The first status that satisfies predicate: the newest known one,
        then each arriving one in order. TimeoutError after timeout_s."""
        deadline = time.monotonic() + timeout_s
        self._poll()
        if self._latest is not None and predicate(self._latest):
            return self._latest
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no matching status within {timeout_s} s; newest: {self._latest}")
            self._wait(left)
            for s in self._poll():
                if predicate(s):
                    return s

    def telemetry(self) -> List[Telemetry]:
        """The telemetry received so far (kept), after a poll."""
        self.poll()
        return list(self._telemetry)

    def take_telemetry(self) -> List[Telemetry]:
        """The telemetry received so far, and forget it."""
        self.poll()
        out = list(self._telemetry)
        self._telemetry.clear()
        return out

    def wait_telemetry(self, count: int, timeout_s: float) -> List[Telemetry]:
        """Wait until `count` telemetry samples are held (or timeout_s); all of them."""
        deadline = time.monotonic() + timeout_s
        self.poll()
        while len(self._telemetry) < count:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            self._wait(left)
            self.poll()
        return list(self._telemetry)

    # ---- matching -----------------------------------------------------

    def runtime_matched(self) -> bool:
        """Whether the runtime's command and setpoint readers and its status writer are matched."""
        return (self._command_writer.get_publication_matched_status().current_count > 0
                and self._setpoint_writer.get_publication_matched_status().current_count > 0
                and self._status_reader.get_subscription_matched_status().current_count > 0)

    def wait_matched(self, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while not self.runtime_matched():
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.01)
        return True

    def _require_reader(self, writer, what: str, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while writer.get_publication_matched_status().current_count == 0:
            if time.monotonic() >= deadline:
                raise TimeoutError(f"no reader of {what} in domain {self.domain_id} within {timeout_s} s "
                                   "(is the runtime running, with DDS enabled, in this domain?)")
            time.sleep(0.01)

    # ---- sending ------------------------------------------------------

    def send_command(self, kind: Union[CommandKind, int, str], target_m: float = math.nan, *,
                     id: Optional[int] = None, match_timeout_s: float = 5.0) -> int:
        """Send a command; its id (from a counter from 1 unless given).
        target_m is for MOVE_TO; NaN or out-of-range values are sent as they
        are (the runtime rejects them), and so is an int kind outside
        CommandKind (the runtime counts it as UNKNOWN_COMMAND). Waits (up
        to match_timeout_s) until a
        reader of svsdp/command is matched, so that it is not sent to no one;
        TimeoutError when none appears."""
        k = int(kind) if isinstance(kind, int) else command_kind(kind).value
        if id is None:
            id = self._next_id
        self._next_id = (int(id) + 1) & 0xFFFFFFFF
        self._require_reader(self._command_writer, TOPIC_COMMAND, match_timeout_s)
        self._command_writer.write(Command(id=int(id), kind=k, target_m=float(target_m)))
        return int(id)

    def send_setpoint(self, x_m: float, *, match_timeout_s: float = 5.0) -> int:
        """Send a position setpoint; its sequence number (from 0)."""
        seq = self._next_seq
        self._next_seq += 1
        self._require_reader(self._setpoint_writer, TOPIC_SETPOINT, match_timeout_s)
        self._setpoint_writer.write(Setpoint(seq=seq, x_m=float(x_m)))
        return seq

    # ---- end ----------------------------------------------------------

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for c in self._conditions:
            try:
                self._waitset.detach(c)
            except DDSException:
                pass
        for e in [self._waitset, *self._conditions, self._telemetry_reader, self._status_reader,
                  self._command_writer, self._setpoint_writer, *self._topics, self._participant]:
            _delete(e)
        _release_domain(self.domain_id)

    def __enter__(self) -> "RuntimeClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass
