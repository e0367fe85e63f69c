/*
 * rt_canopen_boot.c - the SDO configuration of one node at start-up
 * (rt_canopen_boot.h): a plan of SDO steps and the one step that runs.
 */
#include "rt_canopen_boot.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define COB_ID_NOT_VALID 0x80000000u /* bit 31 of a PDO's COB-ID entry (CiA 301) */

enum {
    K_WRITE = 0,     /* a refusal is a fault */
    K_DEVICE_TYPE,   /* read 0x1000 */
    K_MODE,          /* write 0x6060: a refusal tries the fallback */
    K_MODE_DISPLAY,  /* read 0x6061: must be the mode asked for */
    K_PDO_DISABLE,   /* the first step of a PDO */
    K_MAP_WRITE,     /* a refusal switches the PDO to the read-back */
    K_MAP_READ,      /* only when the PDO is read back: must equal value */
    K_PDO_ENABLE,    /* the last step of a PDO */
    K_UNUSED_READ,   /* the COB-ID of a PDO the file does not list (a refusal: the node lacks it) */
    K_UNUSED_DISABLE /* ... set not valid unless it is (a refusal: counted, left valid) */
};

static void add(rt_co_boot_t *b, int kind, uint16_t index, uint8_t sub, uint8_t len, uint32_t value, uint8_t pdo) {
    rt_co_boot_step_t *s = &b->steps[b->n_steps++];
    s->index = index;
    s->subindex = sub;
    s->len = len;
    s->kind = (uint8_t)kind;
    s->pdo = pdo;
    s->value = value;
}

static uint32_t entry_word(const co_pdo_entry_t *e) {
    return (uint32_t)e->index << 16 | (uint32_t)e->subindex << 8 | e->bits;
}

static void plan_pdo(rt_co_boot_t *b, const rt_co_pdo_t *p, int rx, size_t n) {
    const uint16_t comm = (uint16_t)((rx ? 0x1400u : 0x1800u) + n);
    const uint16_t map = (uint16_t)(comm + 0x200u);
    const uint8_t label = (uint8_t)((rx ? 1u : 5u) + n);
    add(b, K_PDO_DISABLE, comm, 1, 4, p->cob_id | COB_ID_NOT_VALID, label);
    if (!b->fixed) {
        add(b, K_MAP_WRITE, map, 0, 1, 0, label);
        for (size_t e = 0; e < p->count; e++)
            add(b, K_MAP_WRITE, map, (uint8_t)(e + 1), 4, entry_word(&p->entries[e]), label);
        add(b, K_MAP_WRITE, map, 0, 1, (uint32_t)p->count, label);
    }
    add(b, K_MAP_READ, map, 0, 0, (uint32_t)p->count, label);
    for (size_t e = 0; e < p->count; e++)
        add(b, K_MAP_READ, map, (uint8_t)(e + 1), 0, entry_word(&p->entries[e]), label);
    add(b, K_WRITE, comm, 2, 1, p->transmission_type, label);
    add(b, K_PDO_ENABLE, comm, 1, 4, p->cob_id, label);
}

/* PDO n+1 the file does not list: read its COB-ID, then set bit 31. */
static void plan_unused(rt_co_boot_t *b, int rx, size_t n) {
    const uint16_t comm = (uint16_t)((rx ? 0x1400u : 0x1800u) + n);
    const uint8_t label = (uint8_t)((rx ? 1u : 5u) + n);
    add(b, K_UNUSED_READ, comm, 1, 0, 0, label);
    add(b, K_UNUSED_DISABLE, comm, 1, 4, 0, label);
}

void rt_co_boot_plan(rt_co_boot_t *b, const rt_co_node_t *node, int mode, int mode_fallback) {
    memset(b, 0, sizeof *b);
    b->fixed = node->pdo_mapping == RT_CO_PDO_MAPPING_FIXED;
    b->mode = mode;
    b->mode_fallback = mode_fallback;
    b->profile = node->profile;
    add(b, K_WRITE, 0x1017, 0, 2, (uint32_t)lround(node->hb_producer_s * 1e3), 0);
    add(b, K_DEVICE_TYPE, 0x1000, 0, 0, 0, 0);
    for (size_t p = 0; p < RT_CO_PDOS_MAX; p++) {
        if (p < node->n_rpdo)
            plan_pdo(b, &node->rpdo[p], 1, p);
        else
            plan_unused(b, 1, p);
    }
    for (size_t p = 0; p < RT_CO_PDOS_MAX; p++) {
        if (p < node->n_tpdo)
            plan_pdo(b, &node->tpdo[p], 0, p);
        else
            plan_unused(b, 0, p);
    }
    if (mode != 0) {
        add(b, K_MODE, 0x6060, 0, 1, (uint32_t)(uint8_t)mode, 0);
        add(b, K_MODE_DISPLAY, 0x6061, 0, 0, (uint32_t)(uint8_t)mode, 0);
    }
}

static rt_co_boot_result_t fail(rt_co_boot_t *b, rt_co_boot_fault_t fault, uint32_t abort, uint32_t found,
                                uint32_t expected) {
    const rt_co_boot_step_t *s = &b->steps[b->step];
    b->fault = fault;
    b->fault_index = s->index;
    b->fault_subindex = s->subindex;
    b->fault_pdo = s->pdo;
    b->fault_abort = abort;
    b->fault_found = found;
    b->fault_expected = expected;
    return RT_CO_BOOT_FAILED;
}

/* The next step (skipping the read-backs of a PDO that is written). */
static void next(rt_co_boot_t *b) {
    b->started = 0;
    b->retries = 0;
    b->step++;
    while (b->step < b->n_steps && b->steps[b->step].kind == K_MAP_READ && !b->read_back)
        b->step++;
}

/* Back to the 0x6060 write with the fallback mode. */
static void try_fallback(rt_co_boot_t *b) {
    while (b->steps[b->step].kind != K_MODE)
        b->step--;
    b->mode = b->mode_fallback;
    b->steps[b->step].value = (uint32_t)(uint8_t)b->mode;
    b->steps[b->step + 1].value = (uint32_t)(uint8_t)b->mode;
    b->started = 0;
    b->retries = 0;
}

rt_co_boot_result_t rt_co_boot_advance(rt_co_boot_t *b, co_sdo_client_t *sdo, uint64_t now_us, co_frame_t *tx,
                                       size_t *ntx, size_t ntx_max) {
    if (b->fault != RT_CO_BOOT_OK)
        return RT_CO_BOOT_FAILED;
    if (b->step >= b->n_steps)
        return RT_CO_BOOT_DONE;
    rt_co_boot_step_t *s = &b->steps[b->step];
    if (!b->started) {
        if (s->kind == K_PDO_DISABLE)
            b->read_back = b->fixed;
        memset(b->rx, 0, sizeof b->rx);
        for (unsigned i = 0; i < 4; i++)
            b->tx[i] = (uint8_t)(s->value >> (8 * i));
        const int rc = s->len ? co_sdo_start_download(sdo, s->index, s->subindex, b->tx, s->len, now_us)
                              : co_sdo_start_upload(sdo, s->index, s->subindex, b->rx, sizeof b->rx, now_us);
        if (rc != CO_OK)
            return fail(b, RT_CO_BOOT_SDO_FAILED, CO_SDO_ABORT_COMMAND, 0, 0); /* the client is busy: a bug */
        b->started = 1;
    }
    co_frame_t f;
    co_sdo_result_t res = CO_SDO_WAIT;
    while (*ntx < ntx_max && (res = co_sdo_poll(sdo, now_us, &f)) == CO_SDO_SEND)
        tx[(*ntx)++] = f;
    if (*ntx >= ntx_max)
        return RT_CO_BOOT_BUSY; /* the rest next cycle */
    if (res == CO_SDO_ERROR) {
        if (!sdo->abort_by_server && sdo->abort_code == CO_SDO_ABORT_TIMEOUT && b->retries < RT_CO_BOOT_RETRIES) {
            b->retries++; /* no answer (a node still busy with its reset?): again */
            b->started = 0;
            return RT_CO_BOOT_BUSY;
        }
        if (sdo->abort_by_server && s->kind == K_MAP_WRITE) {
            b->read_back = 1; /* the node keeps its mapping: read it back */
            while (b->steps[b->step].kind == K_MAP_WRITE)
                b->step++;
            b->started = 0;
            b->retries = 0;
            return RT_CO_BOOT_BUSY;
        }
        if (sdo->abort_by_server && (s->kind == K_UNUSED_READ || s->kind == K_UNUSED_DISABLE)) {
            if (s->kind == K_UNUSED_READ)
                next(b); /* no such PDO: nothing to disable */
            else
                b->pdos_left_valid++;
            next(b);
            return b->step >= b->n_steps ? RT_CO_BOOT_DONE : RT_CO_BOOT_BUSY;
        }
        if (s->kind == K_MODE && b->mode != b->mode_fallback) {
            try_fallback(b);
            return RT_CO_BOOT_BUSY;
        }
        return fail(b, RT_CO_BOOT_SDO_FAILED, sdo->abort_code, 0, 0);
    }
    if (res != CO_SDO_DONE)
        return RT_CO_BOOT_BUSY;
    uint32_t got = 0;
    for (size_t i = 0; i < sdo->size && i < 4; i++)
        got |= (uint32_t)b->rx[i] << (8 * i);
    switch (s->kind) {
    case K_DEVICE_TYPE:
        b->device_type = got;
        if (b->profile != 0 && (got & 0xFFFFu) != (uint32_t)b->profile)
            return fail(b, RT_CO_BOOT_WRONG_PROFILE, 0, got, (uint32_t)b->profile);
        break;
    case K_MODE_DISPLAY:
        if ((int8_t)b->rx[0] != (int8_t)b->mode) {
            if (b->mode != b->mode_fallback) {
                try_fallback(b); /* not taken: the fallback */
                return RT_CO_BOOT_BUSY;
            }
            return fail(b, RT_CO_BOOT_MODE_NOT_TAKEN, 0, (uint32_t)(uint8_t)b->rx[0], s->value);
        }
        break;
    case K_MAP_READ:
        if (got != s->value)
            return fail(b, RT_CO_BOOT_MAP_DIFFERS, 0, got, s->value);
        break;
    case K_PDO_ENABLE:
        if (b->read_back)
            b->pdos_read_back++;
        else
            b->pdos_written++;
        break;
    case K_UNUSED_READ:
        if (got & COB_ID_NOT_VALID) {
            next(b); /* not valid already */
        } else {
            b->steps[b->step + 1].value = got | COB_ID_NOT_VALID;
        }
        break;
    case K_UNUSED_DISABLE:
        b->pdos_disabled++;
        break;
    default:
        break;
    }
    next(b);
    return b->step >= b->n_steps ? RT_CO_BOOT_DONE : RT_CO_BOOT_BUSY;
}

static void pdo_name(uint8_t pdo, char *buf, size_t n) {
    if (pdo == 0)
        buf[0] = '\0';
    else
        snprintf(buf, n, "%s%u ", pdo <= 4 ? "RPDO" : "TPDO", pdo <= 4 ? pdo : pdo - 4u);
}

int rt_co_boot_fault_text(const rt_co_boot_t *b, const rt_co_node_t *node, char *buf, size_t n) {
    char pdo[16];
    pdo_name(b->fault_pdo, pdo, sizeof pdo);
    switch (b->fault) {
    case RT_CO_BOOT_SDO_FAILED:
        return snprintf(buf, n, "SDO %s0x%04X:%u of %s (node %d) failed: abort 0x%08X", pdo, b->fault_index,
                        b->fault_subindex, node->name, node->node_id, b->fault_abort);
    case RT_CO_BOOT_MAP_DIFFERS:
        if (b->fault_subindex == 0)
            return snprintf(buf, n, "PDO mapping of %s (node %d) %s0x%04X:0: found %u entries, expected %u",
                            node->name, node->node_id, pdo, b->fault_index, b->fault_found, b->fault_expected);
        return snprintf(buf, n, "PDO mapping of %s (node %d) %s0x%04X:%u: found 0x%08X (0x%04X:%u %u bits), "
                        "expected 0x%08X (0x%04X:%u %u bits)", node->name, node->node_id, pdo, b->fault_index,
                        b->fault_subindex, b->fault_found, b->fault_found >> 16, (b->fault_found >> 8) & 0xFFu,
                        b->fault_found & 0xFFu, b->fault_expected, b->fault_expected >> 16,
                        (b->fault_expected >> 8) & 0xFFu, b->fault_expected & 0xFFu);
    case RT_CO_BOOT_MODE_NOT_TAKEN:
        return snprintf(buf, n, "modes of operation display 0x6061 of %s (node %d): found %d, expected %d",
                        node->name, node->node_id, (int)(int8_t)b->fault_found, (int)(int8_t)b->fault_expected);
    case RT_CO_BOOT_WRONG_PROFILE:
        return snprintf(buf, n, "device type 0x1000 of %s (node %d): found 0x%08X (profile %u), expected profile "
                        "CiA %u in bits 0-15", node->name, node->node_id, b->fault_found, b->fault_found & 0xFFFFu,
                        b->fault_expected);
    default:
        return snprintf(buf, n, "no fault");
    }
}
