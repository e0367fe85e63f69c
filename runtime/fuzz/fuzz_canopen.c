/*
 * fuzz_canopen.c - libFuzzer target: the CANopen master core
 * (runtime/canopen/include/co/co.h), everything that parses frames from the
 * bus, driven by a script of frames and times.
 *
 * Input: a header of HDR_LEN bytes (zero-padded when short) that sets up
 *   one SDO client (node, timeout) with a first transfer (upload into a
 *     buffer of 0..511 bytes, or download of 0..511 bytes, index/subindex),
 *   one heartbeat consumer (node, consumer time),
 *   one PDO mapping of 0..10 entries (bits 1..64, signed or not; the
 *     co_pdo_check verdict is compared to our own, then the mapping is cut
 *     to its longest valid prefix),
 *   one CiA 402 stepper (step timeout, wanted state),
 * then records, each an op byte and its operands:
 *   FRAME  kind, len, 8 data bytes: a frame to every consumer (SDO feed,
 *          heartbeat, EMCY decode, PDO unpack, the 402 stepper with the
 *          statusword from bytes 0-1); kind picks the COB-ID (this node's
 *          SDO response, heartbeat, EMCY, or a raw 11-bit ID)
 *   POLL   co_sdo_poll until it stops sending
 *   START  a new transfer (CO_ERR_BUSY while one runs)
 *   ABORT  co_sdo_abort
 *   STEP   co_402_step with a statusword and a wanted state
 * Every op advances the monotonic time by a fuzzer-chosen delta (times stay
 * below 2^62: a monotonic microsecond clock does not get near 2^64).
 *
 * Frame length: co_frame_t.len is a uint8_t and the API's consumers check it
 * themselves (SDO and EMCY need 8, heartbeat 1, PDO at least the mapping's
 * length, "extra bytes ignored"), so the raw length 0..255 is passed as it
 * is, no clamping; the checks assert that len > 8 is rejected or ignored and
 * never read past data[8] (the frame sits at the end of its allocation).
 *
 * Checks after every call: return codes in their sets, results and states
 * in their enums; the SDO client never writes outside [0, size) of the
 * caller's buffer (the buffer ends its allocation, the rest keeps its fill
 * pattern) and never reads past the download source (ends its allocation);
 * uploaded bytes are the frames' bytes; size <= capacity, a finished upload's
 * indicated size is 0 or its size, a finished download moved everything;
 * every sent frame is 0x600 + node, len 8, a download's segments carry the
 * source's bytes at the right offset; WAIT only before the deadline, abort
 * codes match the abort frames; PDO unpack -> pack gives the frame's bytes
 * back, a short frame writes nothing, no byte outside the entries' storage
 * is written, signed entries are sign-extended; EMCY fields are the frame's
 * bytes; heartbeat counters only grow.
 */
#include <assert.h>
#include <stdint.h>
#ifdef FZ_DEBUG
#include <stdio.h>
#endif
#include <stdlib.h>
#include <string.h>

#include "co/co.h"

#define HDR_LEN 48u
#define MAX_BUF 512u
#define MAX_ENTRIES 10u
#define SLOT 8u /* one entry's storage slot in the value block */
#define FILL 0xA5u
#define TIME_MAX ((uint64_t)1 << 62)

typedef struct {
    const uint8_t *p;
    size_t n;
} rd_t;

static uint8_t u8(rd_t *r)
{
    if (r->n == 0u)
        return 0u;
    r->n--;
    return *r->p++;
}

static uint16_t u16(rd_t *r)
{
    uint16_t v = u8(r);
    return (uint16_t)(v | (uint16_t)(u8(r) << 8));
}

static uint32_t u32(rd_t *r)
{
    uint32_t v = u16(r);
    return v | ((uint32_t)u16(r) << 16);
}

typedef struct {
    co_sdo_client_t sdo;
    uint8_t *buf;           /* upload destination: exactly cap bytes, the end of its allocation */
    uint8_t *src;           /* download source: exactly cap bytes */
    size_t cap;
    int upload;
    uint64_t last_send_us;
    int sent_since_start;
    co_hb_t hb;
    co_pdo_entry_t entries[MAX_ENTRIES];
    co_pdo_map_t map;
    int pdo_len;
    co_402_t d;
    co_402_state_t wanted;
    uint64_t now;
} fz_t;

static const co_402_state_t WANTED[] = {CO_402_SWITCH_ON_DISABLED, CO_402_READY_TO_SWITCH_ON, CO_402_SWITCHED_ON,
                                        CO_402_OPERATION_ENABLED, CO_402_QUICK_STOP_ACTIVE};

static void free_bufs(fz_t *z)
{
    free(z->buf);
    free(z->src);
    z->buf = NULL;
    z->src = NULL;
}

static void check_sdo_state(const fz_t *z)
{
    const co_sdo_client_t *c = &z->sdo;
    assert(c->phase >= 0 && c->phase <= 5); /* PH_IDLE..PH_END of co_sdo_client.c */
    assert(c->result >= CO_SDO_IDLE && c->result <= CO_SDO_ERROR);
    assert(c->toggle == 0x00u || c->toggle == 0x10u);
    assert(c->size <= c->capacity);
    if (z->buf != NULL && z->upload) {
        for (size_t i = c->size; i < z->cap; i++)
            assert(z->buf[i] == FILL); /* nothing written past the reported size */
    }
    if (c->result == CO_SDO_DONE && c->phase == 5) {
        if (z->upload) {
            assert(c->indicated == 0u || c->indicated == c->size);
        } else {
            assert(c->size == c->capacity);
        }
    }
}

/* Start a transfer with parameters from the reader. */
static void start(fz_t *z, rd_t *r)
{
    const uint8_t how = u8(r);
    const uint16_t index = u16(r);
    const uint8_t sub = u8(r);
    size_t cap = u16(r) % MAX_BUF;
    if (how & 0x02u)
        cap %= 12u; /* mostly around the expedited / segmented border */
    const int busy_before = z->sdo.phase != 0 && z->sdo.phase != 5;
    uint8_t *mem = malloc(cap > 0u ? cap : 1u);
    assert(mem != NULL);
    uint8_t *p = cap > 0u ? mem : mem + 1; /* an empty buffer at the end of its allocation */
    int rc;
    if (how & 0x01u) {
        memset(mem, FILL, cap > 0u ? cap : 1u);
        rc = co_sdo_start_upload(&z->sdo, index, sub, p, cap, z->now);
    } else {
        for (size_t i = 0; i < cap; i++)
            mem[i] = (uint8_t)(i * 7u + how);
        rc = co_sdo_start_download(&z->sdo, index, sub, p, cap, z->now);
    }
    if (busy_before) {
        assert(rc == CO_ERR_BUSY);
        free(mem);
    } else {
        assert(rc == CO_OK);
        free_bufs(z);
        z->upload = (how & 0x01u) != 0u;
        z->cap = cap;
        /* keep the allocation's start to free it; p is where the API looks */
        if (z->upload) {
            z->buf = mem;
        } else {
            z->src = mem;
        }
        z->sent_since_start = 0;
        assert(z->sdo.phase != 0 && z->sdo.phase != 5 && z->sdo.tx_pending);
        assert(z->sdo.result == CO_SDO_WAIT);
    }
    check_sdo_state(z);
}

static void check_sent(fz_t *z, const co_frame_t *out)
{
    const co_sdo_client_t *c = &z->sdo;
    assert(out->id == 0x600u + c->node_id);
    assert(out->len == 8u);
    const uint8_t cmd = out->data[0];
    z->last_send_us = z->now;
    if (cmd == 0x80u) { /* our abort */
        const uint32_t code = (uint32_t)out->data[4] | ((uint32_t)out->data[5] << 8) |
                              ((uint32_t)out->data[6] << 16) | ((uint32_t)out->data[7] << 24);
        assert(code == c->abort_code);
        assert(c->result == CO_SDO_ERROR && !c->abort_by_server && c->phase == 5);
        return;
    }
    assert(c->phase != 5);
    const unsigned ccs = cmd & 0xE0u;
    if (z->upload) {
        assert(ccs == 0x40u || ccs == 0x60u); /* initiate / segment request */
        return;
    }
    if (ccs == 0x20u) { /* download initiate */
        assert(out->data[1] == (uint8_t)c->index && out->data[2] == (uint8_t)(c->index >> 8) &&
               out->data[3] == c->subindex);
        if (cmd & 0x02u) {
            const size_t n = 4u - ((cmd >> 2) & 0x03u);
            assert(n == z->cap);
            assert(memcmp(&out->data[4], z->src, n) == 0);
        } else {
            assert(z->cap == 0u || z->cap > 4u);
            const uint32_t len = (uint32_t)out->data[4] | ((uint32_t)out->data[5] << 8) |
                                 ((uint32_t)out->data[6] << 16) | ((uint32_t)out->data[7] << 24);
            assert(len == z->cap);
        }
    } else { /* download segment: the bytes before c->size */
        assert(ccs == 0x00u);
        const size_t n = 7u - ((cmd >> 1) & 0x07u);
        assert(n <= c->size);
        assert((cmd & 0x10u) == c->toggle);
        assert(((cmd & 0x01u) != 0u) == (c->size == z->cap));
        assert(memcmp(&out->data[1], z->src + (c->size - n), n) == 0);
    }
}

static void poll(fz_t *z)
{
    co_sdo_client_t *c = &z->sdo;
    for (int i = 0; i < 4; i++) {
        const int busy_before = c->phase != 0 && c->phase != 5;
        const int timed_out = busy_before && !c->tx_pending && z->now >= c->deadline_us;
        co_frame_t out;
        memset(&out, 0x5A, sizeof out);
        const co_sdo_result_t res = co_sdo_poll(c, z->now, &out);
        assert(res >= CO_SDO_IDLE && res <= CO_SDO_ERROR);
        if (timed_out) {
            assert(res == CO_SDO_SEND && c->abort_code == CO_SDO_ABORT_TIMEOUT && c->result == CO_SDO_ERROR);
        }
        if (res == CO_SDO_SEND) {
            check_sent(z, &out);
            z->sent_since_start = 1;
        } else if (res == CO_SDO_WAIT) {
            assert(z->sent_since_start && z->now < z->last_send_us + c->timeout_us);
        } else if (res == CO_SDO_IDLE) {
            assert(c->phase == 0);
        } else {
            assert(c->phase == 5 && (int)res == c->result);
        }
#ifdef FZ_DEBUG
        fprintf(stderr, "poll %d size %zu abort %08x\n", (int)res, c->size, c->abort_code);
#endif
        check_sdo_state(z);
        if (res != CO_SDO_SEND)
            break;
    }
}

static void check_pdo(fz_t *z, const co_frame_t *f)
{
    /* the value block: one 8-byte slot per entry, the rest of a slot
     * beyond the entry's storage keeps the fill pattern */
    uint8_t *vals = malloc(MAX_ENTRIES * SLOT);
    assert(vals != NULL);
    memset(vals, FILL, MAX_ENTRIES * SLOT);
    const int rc = co_pdo_unpack(&z->map, f, vals);
    if (f->len < (unsigned)z->pdo_len) {
        assert(rc == CO_ERR_PDO_LENGTH);
        for (size_t i = 0; i < MAX_ENTRIES * SLOT; i++)
            assert(vals[i] == FILL);
        free(vals);
        return;
    }
    assert(rc == z->pdo_len && rc >= 0 && rc <= 8);
    unsigned pos = 0u;
    for (size_t i = 0; i < z->map.count; i++) {
        const co_pdo_entry_t *e = &z->entries[i];
        const size_t width = e->bits <= 8u ? 1u : e->bits <= 16u ? 2u : e->bits <= 32u ? 4u : 8u;
        for (size_t b = width; b < SLOT; b++)
            assert(vals[e->offset + b] == FILL);
        uint64_t v = 0u;
        memcpy(&v, vals + e->offset, width); /* little-endian host */
        if (e->is_signed && e->bits < width * 8u && (v >> (e->bits - 1u)) & 1u) {
            const uint64_t high = (width == 8u ? ~(uint64_t)0 : ((uint64_t)1 << (width * 8u)) - 1u) &
                                  (~(uint64_t)0 << e->bits);
            assert((v & high) == high);
        } else if (e->bits < width * 8u) {
            assert((v >> e->bits) == 0u);
        }
        pos += e->bits;
    }
    /* and back: pack gives the frame's bits */
    co_frame_t back;
    memset(&back, 0x5A, sizeof back);
    back.id = 0x1234u;
    assert(co_pdo_pack(&z->map, vals, &back) == z->pdo_len);
    assert(back.id == 0x1234u && back.len == (uint8_t)z->pdo_len);
    for (unsigned i = 0; i < 8u; i++) {
        uint8_t want = 0u;
        if (i < (unsigned)z->pdo_len) {
            want = f->data[i];
            if (pos < 8u * (i + 1u) && pos > 8u * i)
                want &= (uint8_t)((1u << (pos - 8u * i)) - 1u);
            else if (pos <= 8u * i)
                want = 0u;
        }
        assert(back.data[i] == want);
    }
    free(vals);
}

static void feed_frame(fz_t *z, rd_t *r)
{
    const uint8_t kind = u8(r);
    const uint8_t len = u8(r);
    /* the frame at the end of its allocation: a read past data[8] is caught */
    co_frame_t *f = malloc(sizeof *f);
    assert(f != NULL);
    memset(f, 0, sizeof *f);
    switch (kind & 0x07u) {
    case 0:
    case 1:
    case 2: f->id = 0x580u + z->sdo.node_id; break;
    case 3: f->id = 0x700u + z->hb.node_id; break;
    case 4: f->id = 0x080u + (kind >> 3) % 129u; break; /* SYNC, EMCY 1..127, 0x100 */
    default: f->id = ((uint32_t)kind << 3 | (u8(r) & 0x07u)) & 0x7FFu; break;
    }
    f->len = len;
    for (unsigned i = 0; i < 8u; i++)
        f->data[i] = u8(r);

    /* SDO */
    {
        co_sdo_client_t *c = &z->sdo;
        const int busy_before = c->phase != 0 && c->phase != 5;
        const size_t size_before = c->size;
        const int pending_before = c->tx_pending;
        const int rc = co_sdo_feed(c, f, z->now);
        if (f->id != 0x580u + c->node_id || !busy_before || pending_before) {
            assert(rc == 0);
        } else if (f->len != 8u) {
            assert(rc == CO_ERR_FRAME);
        } else {
            assert(rc == 1);
            if (f->data[0] == 0x80u) {
                const uint32_t code = (uint32_t)f->data[4] | ((uint32_t)f->data[5] << 8) |
                                      ((uint32_t)f->data[6] << 16) | ((uint32_t)f->data[7] << 24);
                assert(c->result == CO_SDO_ERROR && c->abort_by_server && c->abort_code == code);
                assert(!c->tx_pending);
            }
        }
        if (rc != 1)
            assert(c->size == size_before);
        if (z->upload && c->size != size_before) {
            assert(c->size > size_before);
            const size_t n = c->size - size_before;
            assert(n <= 7u);
            const uint8_t *from = (f->data[0] & 0xE0u) == 0x40u ? &f->data[4] : &f->data[1];
            assert(memcmp(z->buf + size_before, from, n) == 0);
        }
        check_sdo_state(z);
    }
    /* heartbeat */
    {
        const co_hb_t before = z->hb;
        const int rc = co_hb_feed(&z->hb, f, z->now);
        if (f->id != 0x700u + z->hb.node_id) {
            assert(rc == 0 && memcmp(&before, &z->hb, sizeof before) == 0);
        } else if (f->len != 1u) {
            assert(rc == CO_ERR_FRAME && memcmp(&before, &z->hb, sizeof before) == 0);
        } else {
            assert(rc == 1 && z->hb.seen && z->hb.last_us == z->now);
            assert((unsigned)z->hb.state == (f->data[0] & 0x7Fu));
            assert(z->hb.heartbeats == before.heartbeats + 1u);
            assert(z->hb.bootups == before.bootups + (z->hb.state == CO_NMT_STATE_BOOTUP ? 1u : 0u));
        }
        const co_hb_status_t st = co_hb_status(&z->hb, z->now);
        assert(st == CO_HB_MISSING || st == CO_HB_OK || st == CO_HB_TIMEOUT);
        assert(st == CO_HB_OK || rc != 1);
        const int ok = co_nmt_node_ok(&z->hb, z->now, kind & 0x80u);
        assert(ok == 0 || ok == 1);
    }
    /* EMCY */
    {
        co_emcy_t e;
        memset(&e, 0x5A, sizeof e);
        const int rc = co_emcy_decode(f, &e);
        if (f->id <= 0x080u || f->id > 0x0FFu) {
            assert(rc == 0);
        } else if (f->len != 8u) {
            assert(rc == CO_ERR_FRAME);
        } else {
            assert(rc == 1 && e.node_id == f->id - 0x080u && e.node_id >= 1u && e.node_id <= 127u);
            assert(e.error_code == (uint16_t)(f->data[0] | f->data[1] << 8));
            assert(e.error_register == f->data[2] && memcmp(e.vendor, &f->data[3], 5) == 0);
        }
    }
    /* PDO */
    check_pdo(z, f);
    /* CiA 402: the statusword from the frame's first two bytes */
    {
        uint16_t cw = 0xFFFFu;
        const uint16_t sw = (uint16_t)(f->data[0] | f->data[1] << 8);
        const int rc = co_402_step(&z->d, z->wanted, sw, z->now, &cw);
        assert(rc == CO_402_REACHED || rc == CO_402_STEPPING || rc == CO_402_STEP_TIMEOUT);
        assert((cw & ~0x008Fu) == 0u && cw == z->d.controlword);
        assert((rc == CO_402_REACHED) == (co_402_state(sw) == z->wanted));
    }
    free(f);
}

static void step402(fz_t *z, rd_t *r)
{
    const uint16_t sw = u16(r);
    const uint8_t w = u8(r);
    if (w & 0x80u)
        z->wanted = WANTED[w % 5u];
    const co_402_state_t s = co_402_state(sw);
    assert(s >= CO_402_UNKNOWN && s <= CO_402_FAULT);
    assert(co_402_state_name(s) != NULL);
    uint16_t cw = 0xFFFFu;
    const co_402_state_t wanted = (w & 0x40u) ? (co_402_state_t)(w & 0x0Fu) : z->wanted;
    const int valid = wanted == CO_402_SWITCH_ON_DISABLED || wanted == CO_402_READY_TO_SWITCH_ON ||
                      wanted == CO_402_SWITCHED_ON || wanted == CO_402_OPERATION_ENABLED ||
                      wanted == CO_402_QUICK_STOP_ACTIVE;
    const co_402_t before = z->d;
    const int rc = co_402_step(&z->d, wanted, sw, z->now, &cw);
    if (!valid) {
        assert(rc == CO_ERR_ARG && memcmp(&before, &z->d, sizeof before) == 0);
        return;
    }
    assert(rc == CO_402_REACHED || rc == CO_402_STEPPING || rc == CO_402_STEP_TIMEOUT);
    assert((cw & ~0x008Fu) == 0u && cw == z->d.controlword);
    if (rc == CO_402_STEP_TIMEOUT) {
        assert(z->d.step_active && z->now - z->d.step_start_us > z->d.step_timeout_us);
        assert(co_402_transition_name(z->d.failed_transition) != NULL);
    }
    if (rc == CO_402_REACHED)
        assert(s == wanted && !z->d.step_active);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t hdr[HDR_LEN] = {0};
    memcpy(hdr, data, size < HDR_LEN ? size : HDR_LEN);
    rd_t h = {hdr, HDR_LEN};
    rd_t r = {data + (size < HDR_LEN ? size : HDR_LEN), size < HDR_LEN ? 0u : size - HDR_LEN};
    static fz_t z;
    memset(&z, 0, sizeof z);

    const uint8_t sdo_node = (uint8_t)(1u + u8(&h) % CO_NODE_ID_MAX);
    const uint32_t sdo_timeout = 1u + u32(&h) % 10000000u;
    assert(co_sdo_client_init(&z.sdo, sdo_node, sdo_timeout) == CO_OK);
    assert(co_sdo_client_init(&z.sdo, 0u, sdo_timeout) == CO_ERR_ARG);
    assert(co_sdo_client_init(&z.sdo, sdo_node, 0u) == CO_ERR_ARG);
    assert(co_sdo_client_init(&z.sdo, sdo_node, sdo_timeout) == CO_OK);
    const uint8_t hb_node = (uint8_t)(1u + u8(&h) % CO_NODE_ID_MAX);
    assert(co_hb_init(&z.hb, hb_node, u32(&h) % 10000000u) == CO_OK);
    assert(co_402_init(&z.d, 1u + u32(&h) % 10000000u) == CO_OK);
    z.wanted = WANTED[u8(&h) % 5u];
    z.now = u32(&h);

    /* the PDO mapping: our verdict against co_pdo_check's, then the longest valid prefix */
    const size_t count = u8(&h) % (MAX_ENTRIES + 1u);
    unsigned total = 0u;
    int valid = 1;
    for (size_t i = 0; i < count; i++) {
        const uint8_t b = u8(&h);
        const uint8_t bits = (uint8_t)(b & 0x7Fu); /* 0..127: invalid ones too */
        z.entries[i] = (co_pdo_entry_t){.index = (uint16_t)(0x6000u + i), .subindex = (uint8_t)i,
                                        .bits = bits, .is_signed = (uint8_t)(b >> 7), .offset = i * SLOT};
        if (bits == 0u || bits > 64u)
            valid = 0;
        total += bits;
        if (total > 64u)
            valid = 0;
    }
    z.map = (co_pdo_map_t){z.entries, count};
    int rc = co_pdo_check(&z.map);
    assert(valid ? rc == (int)((total + 7u) / 8u) : rc == CO_ERR_PDO_OVERFLOW);
    if (!valid) {
        co_frame_t f = {.len = 8u};
        uint8_t vals[MAX_ENTRIES * SLOT];
        assert(co_pdo_unpack(&z.map, &f, vals) == CO_ERR_PDO_OVERFLOW);
        assert(co_pdo_pack(&z.map, vals, &f) == CO_ERR_PDO_OVERFLOW);
        while (z.map.count > 0u && co_pdo_check(&z.map) < 0)
            z.map.count--;
    }
    z.pdo_len = co_pdo_check(&z.map);
    assert(z.pdo_len >= 0 && z.pdo_len <= 8);

    /* the first transfer */
    start(&z, &h);
    poll(&z);

    while (r.n > 0u) {
        const uint8_t op = u8(&r);
        const uint64_t delta = (uint64_t)u16(&r) << (2u * ((op >> 4) & 0x0Fu));
        if (z.now + delta >= TIME_MAX)
            break;
        z.now += delta;
        switch (op & 0x0Fu) {
        case 0:
        case 1:
        case 2:
        case 3:
        case 4:
        case 5: feed_frame(&z, &r); break;
        case 6:
        case 7:
        case 8: poll(&z); break;
        case 9: start(&z, &r); break;
        case 10: {
            const int busy_before = z.sdo.phase != 0 && z.sdo.phase != 5;
            const uint32_t code = u32(&r);
            rc = co_sdo_abort(&z.sdo, code);
            assert(busy_before ? rc == CO_OK && z.sdo.abort_code == code && z.sdo.tx_pending : rc == CO_ERR_ARG);
            check_sdo_state(&z);
            break;
        }
        case 11: {
            const co_hb_status_t st = co_hb_status(&z.hb, z.now);
            assert(st == CO_HB_MISSING || st == CO_HB_OK || st == CO_HB_TIMEOUT);
            assert((st == CO_HB_MISSING) == !z.hb.seen);
            if (st == CO_HB_TIMEOUT)
                assert(z.hb.consumer_time_us != 0u && z.now - z.hb.last_us > z.hb.consumer_time_us);
            break;
        }
        default: step402(&z, &r); break;
        }
    }
    free_bufs(&z);
    return 0;
}
