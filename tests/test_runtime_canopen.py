"""svsdp-runtime --io canopen:slcan:PTY (runtime/src/rt_io_canopen.c).

A silent bus: the runtime opens the slave end of a pty where nothing
answers. It must reset the network, wait for the boot-ups, give up after
the boot timeout naming every missing node (stderr and the summary's
io_status), and never send a PDO: no RPDO of the drive at all (so no
controlword 0x0F, no target velocity), only the SLCAN set-up lines and NMT
commands. The frames are parsed from the pty by hand (SLCAN 't' lines)."""
import os
import pty
import select
import time
import tty

import pytest

from svsdp.testing.runtime import start_runtime

DRIVE_RPDO = 0x201       # configs/canopen.yaml nodes.drive.rpdo[0].cob_id
IO_RPDO = 0x203
NODES = ("drive (node 1)", "position (node 2)", "io (node 3)")


def parse_slcan(data: bytes):
    """(id, bytes) of every standard data frame line 'tIIILDD..'."""
    frames = []
    for line in data.replace(b"\n", b"\r").split(b"\r"):
        if line[:1] == b"t" and len(line) >= 5:
            ident, dlc = int(line[1:4], 16), int(line[4:5], 16)
            frames.append((ident, bytes.fromhex(line[5:5 + 2 * dlc].decode())))
    return frames


@pytest.fixture
def silent_pty():
    master, slave = pty.openpty()
    tty.setraw(slave)
    yield master, os.ttyname(slave)
    os.close(master)
    os.close(slave)


def test_silent_bus_reports_missing_nodes_and_never_enables(tmp_path, silent_pty):
    master, name = silent_pty
    rt = start_runtime(tmp_path / "rt", f"canopen:slcan:{name}", duration_s=3.0)
    data = b""
    try:
        rt.client.send_command("ENABLE")                           # an operator asks: nothing may move
        deadline = time.monotonic() + 20.0
        while rt.running() and time.monotonic() < deadline:
            if select.select([master], [], [], 0.05)[0]:
                data += os.read(master, 65536)
        rc = rt.wait(10.0)
        while select.select([master], [], [], 0.05)[0]:
            data += os.read(master, 65536)
        summary = rt.summary()
        stderr = rt.stderr
    finally:
        rt.close()
    assert rc == 0
    frames = parse_slcan(data)
    assert (0x000, bytes([0x82, 0x00])) in frames                 # NMT reset communication, all nodes
    for ident, payload in frames:
        assert ident == 0x000, f"only NMT commands on a silent bus, got 0x{ident:03X} {payload.hex()}"
        if ident == DRIVE_RPDO:                                    # (never reached: kept as the safety statement)
            assert int.from_bytes(payload[0:2], "little") & 0x0F != 0x0F
            assert int.from_bytes(payload[2:6], "little", signed=True) == 0
    status = summary["io_status"]
    assert "phase failed" in status and "no boot-up" in status
    for node in NODES:
        assert node in status and node in stderr
    assert summary["final_state"] == "DISABLED"
    assert summary["faults"] == 0 or "DRIVE" not in summary["fault_reasons"]
