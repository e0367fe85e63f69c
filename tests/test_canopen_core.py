"""The C CANopen master core (runtime/canopen) against python-canopen, the
independent implementation: python-canopen LocalNodes on an in-process
python-can virtual bus act as SDO servers, NMT slaves, heartbeat and EMCY
producers; python-canopen's PDO maps pack and unpack the frames.

The C side is build/lib/libsvsdp_canopen_test.so (cffi ABI mode). The test
relays frames deterministically: what C emits is sent on the bus, what
arrives is fed back to C; C's time is passed explicitly (a fake clock), so
only python-canopen's own receive thread runs on wall time.
"""
import pathlib
import struct
import time

import can
import canopen
import pytest
from canopen import objectdictionary as od
from cffi import FFI

ROOT = pathlib.Path(__file__).resolve().parents[1]
SO = ROOT / "build" / "lib" / "libsvsdp_canopen_test.so"

CDEF = """
typedef struct { uint32_t id; uint8_t len; uint8_t data[8]; } co_frame_t;
typedef enum { CO_NMT_START = 0x01, CO_NMT_STOP = 0x02, CO_NMT_PRE_OPERATIONAL = 0x80,
               CO_NMT_RESET_NODE = 0x81, CO_NMT_RESET_COMMUNICATION = 0x82 } co_nmt_cmd_t;
typedef enum { CO_NMT_STATE_BOOTUP = 0x00, CO_NMT_STATE_STOPPED = 0x04, CO_NMT_STATE_OPERATIONAL = 0x05,
               CO_NMT_STATE_PRE_OPERATIONAL = 0x7F, CO_NMT_STATE_UNKNOWN = 0xFF } co_nmt_state_t;
typedef enum { CO_HB_MISSING = 0, CO_HB_OK = 1, CO_HB_TIMEOUT = 2 } co_hb_status_t;
typedef struct {
    uint8_t node_id; uint32_t consumer_time_us; co_nmt_state_t state; int seen; uint64_t last_us;
    uint32_t bootups; uint32_t heartbeats;
} co_hb_t;
int co_nmt_command(co_nmt_cmd_t cmd, uint8_t node_id, co_frame_t *out);
int co_hb_init(co_hb_t *hb, uint8_t node_id, uint32_t consumer_time_us);
int co_hb_feed(co_hb_t *hb, const co_frame_t *f, uint64_t now_us);
co_hb_status_t co_hb_status(const co_hb_t *hb, uint64_t now_us);
int co_nmt_node_ok(const co_hb_t *hb, uint64_t now_us, int want_operational);

typedef enum { CO_SDO_IDLE = 0, CO_SDO_SEND = 1, CO_SDO_WAIT = 2, CO_SDO_DONE = 3, CO_SDO_ERROR = 4 } co_sdo_result_t;
typedef struct {
    uint8_t node_id; uint32_t timeout_us; int phase; int result; uint16_t index; uint8_t subindex;
    const uint8_t *tx_data; uint8_t *rx_buf; size_t capacity; size_t size; size_t indicated;
    uint8_t toggle; int tx_pending; co_frame_t tx; uint64_t deadline_us; uint32_t abort_code;
    int abort_by_server;
} co_sdo_client_t;
int co_sdo_client_init(co_sdo_client_t *c, uint8_t node_id, uint32_t timeout_us);
int co_sdo_start_download(co_sdo_client_t *c, uint16_t index, uint8_t subindex, const uint8_t *data,
                          size_t len, uint64_t now_us);
int co_sdo_start_upload(co_sdo_client_t *c, uint16_t index, uint8_t subindex, uint8_t *buf, size_t capacity,
                        uint64_t now_us);
int co_sdo_feed(co_sdo_client_t *c, const co_frame_t *f, uint64_t now_us);
co_sdo_result_t co_sdo_poll(co_sdo_client_t *c, uint64_t now_us, co_frame_t *out);

typedef struct { uint16_t index; uint8_t subindex; uint8_t bits; uint8_t is_signed; size_t offset; } co_pdo_entry_t;
typedef struct { const co_pdo_entry_t *entries; size_t count; } co_pdo_map_t;
int co_pdo_check(const co_pdo_map_t *map);
int co_pdo_pack(const co_pdo_map_t *map, const void *values, co_frame_t *out);
int co_pdo_unpack(const co_pdo_map_t *map, const co_frame_t *f, void *values);

typedef struct {
    uint32_t period_us; uint8_t counter_overflow; uint8_t counter; int started; uint64_t next_us; uint32_t late;
} co_sync_t;
typedef struct { uint8_t node_id; uint16_t error_code; uint8_t error_register; uint8_t vendor[5]; } co_emcy_t;
int co_emcy_decode(const co_frame_t *f, co_emcy_t *out);

typedef enum { CO_402_UNKNOWN = 0, CO_402_NOT_READY_TO_SWITCH_ON, CO_402_SWITCH_ON_DISABLED,
    CO_402_READY_TO_SWITCH_ON, CO_402_SWITCHED_ON, CO_402_OPERATION_ENABLED, CO_402_QUICK_STOP_ACTIVE,
    CO_402_FAULT_REACTION_ACTIVE, CO_402_FAULT } co_402_state_t;
typedef struct {
    uint32_t step_timeout_us; uint16_t controlword; int step_active; co_402_state_t step_from;
    uint8_t step_transition; uint64_t step_start_us; uint8_t failed_transition; co_402_state_t failed_from;
} co_402_t;

int co_402_init(co_402_t *d, uint32_t step_timeout_us);
co_402_state_t co_402_state(uint16_t statusword);
int co_402_step(co_402_t *d, co_402_state_t wanted, uint16_t statusword, uint64_t now_us, uint16_t *controlword);
const char *co_402_transition_name(uint8_t transition);

size_t co_test_sizeof(int which);

/* the values the PDO test maps */
typedef struct { uint16_t statusword; int32_t position_inc; uint8_t flag; uint8_t seven; int8_t small; } pdo_values_t;
"""

ffi = FFI()
ffi.cdef(CDEF)
TIMEOUT_S = 5.0   # generous: python-canopen's receive thread on a loaded machine


@pytest.fixture(scope="module")
def lib():
    if not SO.exists():
        pytest.fail(f"{SO} missing: run make")
    return ffi.dlopen(str(SO))


def test_struct_layouts_match(lib):
    """The cdef above has the header's layouts (else every other test lies)."""
    names = ["co_frame_t", "co_hb_t", "co_sdo_client_t", "co_pdo_entry_t", "co_pdo_map_t",
             "co_sync_t", "co_emcy_t", "co_402_t"]
    for i, n in enumerate(names):
        assert ffi.sizeof(n) == lib.co_test_sizeof(i), n


# ---------------------------------------------------------------- the rig

def _var(name, index, sub, dtype, access="rw", default=None):
    v = od.ODVariable(name, index, sub)
    v.data_type = dtype
    v.access_type = access
    v.default = default
    return v


def make_od():
    """A small object dictionary: identity, heartbeat time, the CiA 402
    objects the master maps, a record of test values (expedited and
    segmented), a read-only object."""
    d = od.ObjectDictionary()
    d.add_object(_var("Device type", 0x1000, 0, od.UNSIGNED32, "ro", 0x00020192))
    d.add_object(_var("Producer heartbeat time", 0x1017, 0, od.UNSIGNED16, "rw", 0))
    d.add_object(_var("Controlword", 0x6040, 0, od.UNSIGNED16, "rw", 0))
    d.add_object(_var("Statusword", 0x6041, 0, od.UNSIGNED16, "ro", 0x0250))
    d.add_object(_var("Position actual value", 0x6064, 0, od.INTEGER32, "ro", 0))
    rec = od.ODRecord("Test values", 0x2000)
    rec.add_member(_var("Highest sub-index", 0x2000, 0, od.UNSIGNED8, "ro", 4))
    rec.add_member(_var("u8", 0x2000, 1, od.UNSIGNED8, "rw", 0))
    rec.add_member(_var("i32", 0x2000, 2, od.INTEGER32, "rw", 0))
    rec.add_member(_var("domain", 0x2000, 3, od.DOMAIN, "rw", None))
    rec.add_member(_var("name", 0x2000, 4, od.VISIBLE_STRING, "rw", "svsdp drive emulator"))
    d.add_object(rec)
    d.add_object(_var("Flag", 0x2100, 0, od.BOOLEAN, "rw", False))
    d.add_object(_var("Seven bits", 0x2101, 0, od.UNSIGNED8, "rw", 0))
    d.add_object(_var("Small", 0x2102, 0, od.INTEGER8, "rw", 0))
    return d


class Rig:
    """python-canopen nodes on one side of a virtual bus, the C core on
    the other (its own bus object); C's clock is `now_us`."""

    def __init__(self, channel, node_ids=(5,)):
        self.network = canopen.Network()
        self.network.NOTIFIER_CYCLE = 0.05     # a quick teardown (the notifier's recv period)
        self.network.connect(interface="virtual", channel=channel, receive_own_messages=False)
        self.nodes = {}
        for n in node_ids:
            node = canopen.LocalNode(n, make_od())
            self.network.add_node(node)
            self.nodes[n] = node
        self.bus = can.Bus(interface="virtual", channel=channel, receive_own_messages=False)
        self.now_us = 1_000_000

    def close(self):
        for node in self.nodes.values():
            node.nmt.stop_heartbeat()
        self.network.disconnect()
        self.bus.shutdown()

    def send(self, frame):
        self.bus.send(can.Message(arbitration_id=frame.id, is_extended_id=False,
                                  data=bytes(frame.data[0:frame.len])))

    def recv(self, timeout_s=TIMEOUT_S, want=None):
        """The next frame from the python side (optionally with a wanted ID), as co_frame_t."""
        deadline = time.monotonic() + timeout_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            m = self.bus.recv(timeout=left)
            if m is None:
                return None
            if want is not None and m.arbitration_id != want:
                continue
            f = ffi.new("co_frame_t *")
            f.id = m.arbitration_id
            f.len = m.dlc
            for i, b in enumerate(m.data):
                f.data[i] = b
            return f


@pytest.fixture
def rig(request):
    r = Rig(f"co-{request.node.name}", node_ids=getattr(request, "param", (5,)))
    yield r
    r.close()


def sdo_run(lib, rig, c):
    """Relay one SDO transfer to its end; returns the result."""
    out = ffi.new("co_frame_t *")
    for _ in range(200):
        res = lib.co_sdo_poll(c, rig.now_us, out)
        if res in (lib.CO_SDO_DONE, lib.CO_SDO_ERROR):
            return res
        assert res == lib.CO_SDO_SEND
        rig.send(out)
        rig.now_us += 1000
        if out.data[0] & 0xE0 == 0x80:     # an abort from C: no answer
            continue
        r = rig.recv(want=0x580 + c.node_id)
        assert r is not None, "no SDO response from python-canopen"
        assert lib.co_sdo_feed(c, r, rig.now_us) == 1
    raise AssertionError("SDO transfer did not end")


def sdo_client(lib, node=5):
    c = ffi.new("co_sdo_client_t *")
    assert lib.co_sdo_client_init(c, node, 100_000) == 0
    return c


def download(lib, rig, c, index, sub, data):
    buf = ffi.new("uint8_t[]", max(len(data), 1))
    ffi.memmove(buf, data, len(data))
    assert lib.co_sdo_start_download(c, index, sub, buf, len(data), rig.now_us) == 0
    return sdo_run(lib, rig, c)


def upload(lib, rig, c, index, sub, capacity=64):
    buf = ffi.new("uint8_t[]", capacity)
    assert lib.co_sdo_start_upload(c, index, sub, buf, capacity, rig.now_us) == 0
    res = sdo_run(lib, rig, c)
    return res, bytes(ffi.buffer(buf, c.size))


# ------------------------------------------------------------------ SDO

def test_sdo_expedited(lib, rig):
    node = rig.nodes[5]
    c = sdo_client(lib)
    assert download(lib, rig, c, 0x2000, 1, b"\x2a") == lib.CO_SDO_DONE
    assert node.sdo[0x2000][1].raw == 0x2A
    assert download(lib, rig, c, 0x2000, 2, struct.pack("<i", -123456)) == lib.CO_SDO_DONE
    assert node.sdo[0x2000][2].raw == -123456
    assert download(lib, rig, c, 0x1017, 0, struct.pack("<H", 0)) == lib.CO_SDO_DONE
    node.sdo[0x2000][2].raw = 987654
    res, data = upload(lib, rig, c, 0x2000, 2)
    assert res == lib.CO_SDO_DONE and struct.unpack("<i", data)[0] == 987654
    res, data = upload(lib, rig, c, 0x1000, 0)
    assert res == lib.CO_SDO_DONE and struct.unpack("<I", data)[0] == 0x00020192
    res, data = upload(lib, rig, c, 0x6041, 0)
    assert res == lib.CO_SDO_DONE and data == b"\x50\x02"


@pytest.mark.parametrize("n", [5, 7, 8, 20, 50])
def test_sdo_segmented(lib, rig, n):
    node = rig.nodes[5]
    c = sdo_client(lib)
    payload = bytes((0x30 + 7 * i) & 0xFF for i in range(n))
    assert download(lib, rig, c, 0x2000, 3, payload) == lib.CO_SDO_DONE
    assert node.data_store[0x2000][3] == payload
    res, data = upload(lib, rig, c, 0x2000, 3)
    assert res == lib.CO_SDO_DONE
    assert data == payload and c.indicated == n


def test_sdo_segmented_zero_bytes(lib, rig):
    """0 bytes go as a segmented download with one empty last segment; the
    server stores b"" and (python-canopen) refuses to upload it: 0x08000024."""
    node = rig.nodes[5]
    c = sdo_client(lib)
    assert download(lib, rig, c, 0x2000, 3, b"") == lib.CO_SDO_DONE
    assert node.data_store[0x2000][3] == b""
    res, _ = upload(lib, rig, c, 0x2000, 3)
    assert res == lib.CO_SDO_ERROR and c.abort_by_server == 1
    assert c.abort_code == 0x08000024


def test_sdo_upload_string_default(lib, rig):
    c = sdo_client(lib)
    res, data = upload(lib, rig, c, 0x2000, 4)
    assert res == lib.CO_SDO_DONE and data == b"svsdp drive emulator"


def test_sdo_aborts_from_python_canopen(lib, rig):
    c = sdo_client(lib)
    res, _ = upload(lib, rig, c, 0x3000, 0)          # no such object
    assert res == lib.CO_SDO_ERROR
    assert c.abort_by_server == 1 and c.abort_code == 0x06020000
    assert download(lib, rig, c, 0x1000, 0, b"\x01\x02\x03\x04") == lib.CO_SDO_ERROR  # read only
    assert c.abort_by_server == 1 and c.abort_code == 0x06010002


def test_sdo_timeout_without_server(lib, rig):
    """Node 9 does not exist: no response; C aborts after its timeout in C's time."""
    c = sdo_client(lib, node=9)
    buf = ffi.new("uint8_t[4]")
    out = ffi.new("co_frame_t *")
    assert lib.co_sdo_start_upload(c, 0x1000, 0, buf, 4, rig.now_us) == 0
    assert lib.co_sdo_poll(c, rig.now_us, out) == lib.CO_SDO_SEND
    rig.send(out)
    assert rig.recv(timeout_s=0.3, want=0x589) is None
    assert lib.co_sdo_poll(c, rig.now_us + 99_999, out) == lib.CO_SDO_WAIT
    assert lib.co_sdo_poll(c, rig.now_us + 100_000, out) == lib.CO_SDO_SEND
    assert out.data[0] == 0x80 and bytes(out.data[4:8]) == struct.pack("<I", 0x05040000)
    assert lib.co_sdo_poll(c, rig.now_us + 100_000, out) == lib.CO_SDO_ERROR
    assert c.abort_code == 0x05040000 and c.abort_by_server == 0


# ------------------------------------------------------------ NMT, heartbeat

def wait_for(pred, timeout_s=TIMEOUT_S):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.005)
    return pred()


@pytest.mark.parametrize("rig", [(5, 6)], indirect=True)
def test_nmt_commands_change_local_node_state(lib, rig):
    out = ffi.new("co_frame_t *")
    a, b = rig.nodes[5], rig.nodes[6]
    for cmd, node_id, want_a, want_b in [
        (lib.CO_NMT_PRE_OPERATIONAL, 0, "PRE-OPERATIONAL", "PRE-OPERATIONAL"),
        (lib.CO_NMT_START, 5, "OPERATIONAL", "PRE-OPERATIONAL"),
        (lib.CO_NMT_START, 0, "OPERATIONAL", "OPERATIONAL"),
        (lib.CO_NMT_STOP, 6, "OPERATIONAL", "STOPPED"),
        (lib.CO_NMT_PRE_OPERATIONAL, 5, "PRE-OPERATIONAL", "STOPPED"),
        (lib.CO_NMT_RESET_COMMUNICATION, 6, "PRE-OPERATIONAL", "INITIALISING"),
        (lib.CO_NMT_RESET_NODE, 0, "INITIALISING", "INITIALISING"),
    ]:
        assert lib.co_nmt_command(cmd, node_id, out) == 0
        rig.send(out)
        assert wait_for(lambda: a.nmt.state == want_a and b.nmt.state == want_b), \
            (cmd, node_id, a.nmt.state, b.nmt.state)


def test_heartbeat_consumer(lib, rig):
    node = rig.nodes[5]
    hb = ffi.new("co_hb_t *")
    assert lib.co_hb_init(hb, 5, 150_000) == 0
    assert lib.co_hb_status(hb, rig.now_us) == lib.CO_HB_MISSING
    node.nmt.state = "INITIALISING"                 # python-canopen sends its boot-up
    f = rig.recv(want=0x705)
    assert f is not None and f.len == 1 and f.data[0] == 0
    assert lib.co_hb_feed(hb, f, rig.now_us) == 1
    assert hb.bootups == 1 and lib.co_nmt_node_ok(hb, rig.now_us, 0) == 0
    node.nmt.state = "OPERATIONAL"
    node.nmt.start_heartbeat(20)                    # every 20 ms of wall time
    for _ in range(5):
        f = rig.recv(want=0x705)
        assert f is not None
        rig.now_us += 100_000                       # C's time: one heartbeat per 100 ms
        assert lib.co_hb_feed(hb, f, rig.now_us) == 1
        assert lib.co_hb_status(hb, rig.now_us) == lib.CO_HB_OK
    assert hb.state == lib.CO_NMT_STATE_OPERATIONAL
    assert lib.co_nmt_node_ok(hb, rig.now_us, 1) == 1
    node.nmt.state = "PRE-OPERATIONAL"              # the heartbeat follows the state
    def preop_heartbeat():
        f = rig.recv(want=0x705)
        return f is not None and f.data[0] == 0x7F
    assert wait_for(preop_heartbeat)
    node.nmt.stop_heartbeat()
    while rig.recv(timeout_s=0.3, want=0x705) is not None:   # drain, then silence
        pass
    last = rig.now_us
    assert rig.recv(timeout_s=0.3, want=0x705) is None
    assert lib.co_hb_status(hb, last + 150_000) == lib.CO_HB_OK
    assert lib.co_hb_status(hb, last + 150_001) == lib.CO_HB_TIMEOUT
    assert lib.co_nmt_node_ok(hb, last + 150_001, 0) == 0


# ------------------------------------------------------------------- EMCY

def test_emcy_from_python_canopen(lib, rig):
    rig.nodes[5].emcy.send(0x2310, 0x05, b"\x01\x02\x03\x04\x05")
    f = rig.recv(want=0x85)
    assert f is not None
    e = ffi.new("co_emcy_t *")
    assert lib.co_emcy_decode(f, e) == 1
    assert (e.node_id, e.error_code, e.error_register) == (5, 0x2310, 0x05)
    assert bytes(e.vendor) == b"\x01\x02\x03\x04\x05"
    rig.nodes[5].emcy.reset()
    f = rig.recv(want=0x85)
    assert lib.co_emcy_decode(f, e) == 1 and e.error_code == 0 and e.error_register == 0


# -------------------------------------------------------------------- PDO

def pdo_maps(lib, node):
    """The same mapping in python-canopen and in C: statusword (16),
    position (i32), a flag (1 bit), 7 bits, an i8: 64 bits."""
    pm = canopen.pdo.base.PdoMap(node.tpdo, None, None)
    pm.cob_id = 0x185
    pm.add_variable(0x6041)
    pm.add_variable(0x6064)
    pm.add_variable(0x2100, 0, 1)
    pm.add_variable(0x2101, 0, 7)
    pm.add_variable(0x2102)
    off = lambda f: ffi.offsetof("pdo_values_t", f)
    entries = ffi.new("co_pdo_entry_t[5]", [
        (0x6041, 0, 16, 0, off("statusword")), (0x6064, 0, 32, 1, off("position_inc")),
        (0x2100, 0, 1, 0, off("flag")), (0x2101, 0, 7, 0, off("seven")), (0x2102, 0, 8, 1, off("small"))])
    cmap = ffi.new("co_pdo_map_t *", (entries, 5))
    return pm, cmap, entries


def test_pdo_from_python_canopen_unpacks_in_c(lib, rig):
    pm, cmap, _keep = pdo_maps(lib, rig.nodes[5])
    assert pm.length == 64 and lib.co_pdo_check(cmap) == 8
    pm[0x6041].raw = 0x1637
    pm[0x6064].raw = -1_000_000
    pm[0x2100].raw = True
    pm[0x2101].raw = 0x55
    pm[0x2102].raw = -7
    pm.transmit()
    f = rig.recv(want=0x185)
    assert f is not None and f.len == 8
    v = ffi.new("pdo_values_t *")
    assert lib.co_pdo_unpack(cmap, f, v) == 8
    assert (v.statusword, v.position_inc, v.flag, v.seven, v.small) == (0x1637, -1_000_000, 1, 0x55, -7)


def test_pdo_packed_in_c_reads_in_python_canopen(lib, rig):
    pm, cmap, _keep = pdo_maps(lib, rig.nodes[5])
    v = ffi.new("pdo_values_t *", (0x0237, 123456789, 0, 0x7F, -128))
    f = ffi.new("co_frame_t *")
    assert lib.co_pdo_pack(cmap, v, f) == 8
    pm.data = bytearray(bytes(f.data[0:f.len]))
    assert pm[0x6041].raw == 0x0237 and pm[0x6064].raw == 123456789
    assert pm[0x2100].raw in (0, False) and pm[0x2101].raw == 0x7F and pm[0x2102].raw == -128
    # a mapping of 65 bits: python-canopen warns, C refuses
    pm.add_variable(0x2100, 0, 1)
    assert pm.length == 65
    over = ffi.new("co_pdo_entry_t[6]", list(_keep) + [(0x2100, 0, 1, 0, 0)])
    assert lib.co_pdo_check(ffi.new("co_pdo_map_t *", (over, 6))) == -4


# ---------------------------------------------------------------- CiA 402

from canopen.profiles.p402 import State402  # noqa: E402

C_STATE = {
    "NOT READY TO SWITCH ON": "CO_402_NOT_READY_TO_SWITCH_ON",
    "SWITCH ON DISABLED": "CO_402_SWITCH_ON_DISABLED",
    "READY TO SWITCH ON": "CO_402_READY_TO_SWITCH_ON",
    "SWITCHED ON": "CO_402_SWITCHED_ON",
    "OPERATION ENABLED": "CO_402_OPERATION_ENABLED",
    "QUICK STOP ACTIVE": "CO_402_QUICK_STOP_ACTIVE",
    "FAULT REACTION ACTIVE": "CO_402_FAULT_REACTION_ACTIVE",
    "FAULT": "CO_402_FAULT",
}
SW_OF = {name: value for name, (_mask, value) in State402.SW_MASK.items()}


def py_state(sw):
    for name, (mask, value) in State402.SW_MASK.items():
        if sw & mask == value:
            return name
    return None


def test_cia402_statusword_decoding_matches_python_canopen(lib):
    """Every 16-bit statusword decodes to python-canopen's State402 state."""
    for sw in range(0x10000):
        name = py_state(sw)
        want = getattr(lib, C_STATE[name]) if name else lib.CO_402_UNKNOWN
        assert lib.co_402_state(sw) == want, hex(sw)


def test_cia402_transitions_match_python_canopen(lib):
    """Each commanded transition of python-canopen's TRANSITIONTABLE is the
    controlword the C stepper sends; of the automatic ones, 1 (not ready ->
    switch on disabled) is waited out with 0x00 as the table says, 0 and 14
    lead to states no one asks for."""
    d = ffi.new("co_402_t *")
    cw = ffi.new("uint16_t *")
    checked = 0
    for (frm, to), code in State402.TRANSITIONTABLE.items():
        if frm == "START" or to in ("NOT READY TO SWITCH ON", "FAULT"):
            continue
        assert lib.co_402_init(d, 1000) == 0
        r = lib.co_402_step(d, getattr(lib, C_STATE[to]), SW_OF[frm], 0, cw)
        assert r == 1, (frm, to)
        assert cw[0] == code, (frm, to, hex(cw[0]), hex(code))
        checked += 1
    assert checked == 14   # 13 commanded transitions and transition 1


def drive_emulator(node, start="SWITCH ON DISABLED"):
    """A LocalNode as a CiA 402 drive: a controlword written over SDO moves
    the statusword by python-canopen's TRANSITIONTABLE (fault reset on the
    rising edge of bit 7)."""
    state = {"s": start, "cw": 0}
    node.data_store.setdefault(0x6041, {})[0] = struct.pack("<H", SW_OF[start] | 0x0200)

    def on_write(index, subindex, od, data):
        if index != 0x6040:
            return
        cw, = struct.unpack("<H", data)
        s = state["s"]
        if s == "FAULT":
            if cw & 0x80 and not state["cw"] & 0x80:
                s = "SWITCH ON DISABLED"
        else:
            for (frm, to), code in State402.TRANSITIONTABLE.items():
                if frm == s and code == cw and to != "FAULT":
                    s = to
                    break
        state["s"], state["cw"] = s, cw
        node.data_store.setdefault(0x6041, {})[0] = struct.pack("<H", SW_OF[s] | 0x0200)

    node.add_write_callback(on_write)
    return state


@pytest.mark.parametrize("start", ["SWITCH ON DISABLED", "FAULT", "QUICK STOP ACTIVE"])
def test_cia402_enable_over_sdo(lib, rig, start):
    """The start-up a master does: read the statusword, step, write the
    controlword, over SDO to a python-canopen node, up to operation enabled
    and back to switch on disabled."""
    state = drive_emulator(rig.nodes[5], start)
    c = sdo_client(lib)
    d = ffi.new("co_402_t *")
    cw = ffi.new("uint16_t *")
    assert lib.co_402_init(d, 500_000) == 0
    for wanted, name in [(lib.CO_402_OPERATION_ENABLED, "OPERATION ENABLED"),
                         (lib.CO_402_SWITCH_ON_DISABLED, "SWITCH ON DISABLED")]:
        for _ in range(10):
            res, data = upload(lib, rig, c, 0x6041, 0)
            assert res == lib.CO_SDO_DONE
            r = lib.co_402_step(d, wanted, struct.unpack("<H", data)[0], rig.now_us, cw)
            if r == 0:
                break
            assert r == 1
            assert download(lib, rig, c, 0x6040, 0, struct.pack("<H", cw[0])) == lib.CO_SDO_DONE
        assert r == 0 and state["s"] == name


def test_cia402_step_timeout_names_the_step(lib, rig):
    """A drive that ignores the controlword: the step times out in C's time
    and names the transition."""
    c = sdo_client(lib)
    rig.nodes[5].data_store.setdefault(0x6041, {})[0] = struct.pack("<H", 0x0250)
    d = ffi.new("co_402_t *")
    cw = ffi.new("uint16_t *")
    lib.co_402_init(d, 500_000)
    r = None
    for _ in range(8):
        res, data = upload(lib, rig, c, 0x6041, 0)
        r = lib.co_402_step(d, lib.CO_402_OPERATION_ENABLED, struct.unpack("<H", data)[0], rig.now_us, cw)
        if r == 2:
            break
        assert download(lib, rig, c, 0x6040, 0, struct.pack("<H", cw[0])) == lib.CO_SDO_DONE
        rig.now_us += 100_000
    assert r == 2 and d.failed_transition == 2
    assert ffi.string(lib.co_402_transition_name(d.failed_transition)).decode() == \
        "2 shutdown (switch on disabled -> ready to switch on)"
