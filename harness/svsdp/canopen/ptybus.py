"""Two ptys joined by a relay thread: the runtime opens one slave end
(--io canopen:slcan:PTY_A), python-can's slcan interface the other
(PTY_B), so the emulators and the runtime exchange SLCAN lines as over a
USB-CAN adapter pair. Each side's set-up lines (C, Sn, O) reach the other,
which ignores them (rt_slcan.h; python-can's slcan skips non-frame lines)."""
from __future__ import annotations

import os
import pty
import select
import threading
import time
import tty


class PtyPair:
    def __init__(self):
        self._ends = []
        for _ in range(2):
            master, slave = pty.openpty()
            tty.setraw(slave)
            tty.setraw(master)
            self._ends.append((master, slave))
        self.runtime_pty = os.ttyname(self._ends[0][1])
        self.peer_pty = os.ttyname(self._ends[1][1])
        self.bytes_to_runtime = self.bytes_from_runtime = 0
        self.log_from_runtime = bytearray()
        self.log = []                 # (time.monotonic(), "rt" | "peer", bytes) in relay order
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._relay, daemon=True, name="pty-relay")
        self._thread.start()

    def _relay(self):
        a, b = self._ends[0][0], self._ends[1][0]
        while not self._stop.is_set():
            ready = select.select([a, b], [], [], 0.05)[0]
            for fd in ready:
                try:
                    data = os.read(fd, 65536)
                except OSError:
                    continue
                self.log.append((time.monotonic(), "rt" if fd == a else "peer", data))
                if fd == a:
                    self.bytes_from_runtime += len(data)
                    self.log_from_runtime += data
                    os.write(b, data)
                else:
                    self.bytes_to_runtime += len(data)
                    os.write(a, data)

    def close(self):
        self._stop.set()
        self._thread.join(timeout=2.0)
        for master, slave in self._ends:
            os.close(master)
            os.close(slave)


def slcan_frames(log, side):
    """(time, id, data) of the standard data frames one side sent (SLCAN 't' lines)."""
    frames, rest = [], b""
    for t, who, data in log:
        if who != side:
            continue
        rest += data
        *lines, rest = rest.replace(b"\n", b"\r").split(b"\r")
        for line in lines:
            if line[:1] == b"t" and len(line) >= 5:
                n = int(line[4:5], 16)
                frames.append((t, int(line[1:4], 16), bytes.fromhex(line[5:5 + 2 * n].decode())))
    return frames


def late_answers(log, tpdo_ids, sync_id=0x080):
    """SYNCs of the master ("rt") whose answer came late: some TPDO of
    ``tpdo_ids`` had not reached the master before its next SYNC (the relay
    forwards in the order of ``log``). The master held that input for a cycle."""
    late, waiting = 0, None
    for _, who, ident, _ in _frames_in_order(log):
        if who == "rt" and ident == sync_id:
            if waiting:
                late += 1
            waiting = set(tpdo_ids)
        elif who == "peer" and waiting is not None:
            waiting.discard(ident)
    return late


def _frames_in_order(log):
    """(time, side, id, data) of both sides' data frames in relay order."""
    rt, peer = slcan_frames(log, "rt"), slcan_frames(log, "peer")
    return sorted([(t, "rt", i, d) for t, i, d in rt] + [(t, "peer", i, d) for t, i, d in peer],
                  key=lambda f: f[0])
