/*
 * rt_canopen_boot.h - the SDO configuration of one CANopen node at start-up
 * (after its boot-up, before NMT start), as a list of SDO steps advanced
 * from the runtime's cycle: nothing blocks, one transfer at a time per node.
 *
 * The steps, in order:
 *   0x1017:0   = the heartbeat producer time (ms, 16 bits);
 *   0x1000:0   read: the device type's profile (bits 0-15) must be the
 *              node's (402, 406, 401);
 *   every configured PDO, RPDOs then TPDOs, PDO n+1 of the list at
 *   communication 0x1400+n / 0x1800+n and mapping 0x1600+n / 0x1A00+n, in
 *   CiA 301's order (7.4.7.2 / 7.5.2.36, "dynamic mapping"):
 *     comm:1 = COB-ID | 0x80000000 (the PDO not valid),
 *     map:0 = 0, map:1..k = index << 16 | subindex << 8 | bits, map:0 = k,
 *     comm:2 = the transmission type, comm:1 = COB-ID (valid);
 *   with pdo_mapping `fixed` the three mapping writes are replaced by the
 *   read-back: map:0 and map:1..k read and compared with the configured
 *   mapping. In `write` mode a mapping write the node refuses (any SDO abort
 *   of the server: 0x06010002 read only, 0x06040041 not mappable, ...)
 *   switches that PDO to the same read-back;
 *   every PDO 1..RT_CO_PDOS_MAX of either direction the file does not list:
 *     comm:1 read; when valid, written back with bit 31 set (not valid), so
 *     no default PDO of the node sends or is taken unknown to the master;
 *     a refused read (the node lacks the PDO) skips it, a refused write
 *     leaves it valid (counted in pdos_left_valid, not a fault);
 *   the drive (mode given): 0x6060:0 = the mode, 0x6061:0 read back; when
 *   0x6060 is refused or 0x6061 differs, both again with the fallback mode.
 * A read-back that differs, a refused write other than a mapping write, and
 * a transfer that timed out RT_CO_BOOT_RETRIES + 1 times fail the node with a
 * fault rt_co_boot_fault_text describes.
 */
#ifndef SVSDP_RT_CANOPEN_BOOT_H
#define SVSDP_RT_CANOPEN_BOOT_H

#include <stddef.h>
#include <stdint.h>

#include "co/co.h"
#include "rt_canopen_config.h"

#define RT_CO_BOOT_RETRIES 2     /* a transfer that timed out (no answer) is tried again this many times */
/* 4 steps of the node and the mode, per PDO 6 + 2 x entries (writes and
 * read-backs), 2 for one the file does not list */
#define RT_CO_BOOT_STEPS_MAX (4 + 2 * RT_CO_PDOS_MAX * (6 + 2 * RT_CO_MAP_ENTRIES_MAX))

typedef enum { RT_CO_BOOT_BUSY = 0, RT_CO_BOOT_DONE = 1, RT_CO_BOOT_FAILED = 2 } rt_co_boot_result_t;

typedef enum {
    RT_CO_BOOT_OK = 0,
    RT_CO_BOOT_SDO_FAILED,       /* refused (abort_by_server) or timed out: fault_abort */
    RT_CO_BOOT_MAP_DIFFERS,      /* a mapping read back: fault_found != fault_expected */
    RT_CO_BOOT_MODE_NOT_TAKEN,   /* 0x6061 differs from the fallback mode too */
    RT_CO_BOOT_WRONG_PROFILE     /* 0x1000 bits 0-15 (fault_found) not the node's profile (fault_expected) */
} rt_co_boot_fault_t;

/* One SDO transfer of the plan. */
typedef struct {
    uint16_t index;
    uint8_t subindex;
    uint8_t len;                 /* download bytes (1, 2, 4); 0 for an upload */
    uint8_t kind;                /* internal: what the step is for */
    uint8_t pdo;                 /* 0: none; 1..4 RPDO1..4; 5..8 TPDO1..4 */
    uint32_t value;              /* written, or expected back */
} rt_co_boot_step_t;

/* The configuration of one node. Fields are read-only for the caller. */
typedef struct {
    rt_co_boot_step_t steps[RT_CO_BOOT_STEPS_MAX];
    int n_steps, step;
    int started, retries;
    int fixed;                   /* pdo_mapping fixed: every PDO read back */
    int read_back;               /* the current PDO is read back (fixed, or a mapping write refused) */
    int mode, mode_fallback;     /* the drive's 0x6060 wish and its fallback; 0: not a drive */
    int profile;                 /* CiA profile number 0x1000 must show in bits 0-15; 0 any */
    uint8_t tx[4], rx[8];
    uint32_t device_type;        /* 0x1000 as read */
    unsigned pdos_written;       /* PDOs whose mapping was written */
    unsigned pdos_read_back;     /* PDOs whose mapping was read back and found equal */
    unsigned pdos_disabled;      /* PDOs the file does not list, found valid and set not valid */
    unsigned pdos_left_valid;    /* ... found valid, the write refused */
    rt_co_boot_fault_t fault;
    uint16_t fault_index;
    uint8_t fault_subindex;
    uint8_t fault_pdo;           /* as rt_co_boot_step_t.pdo */
    uint32_t fault_abort;        /* RT_CO_BOOT_SDO_FAILED */
    uint32_t fault_found, fault_expected; /* RT_CO_BOOT_MAP_DIFFERS (entries; counts at subindex 0), _MODE_ */
} rt_co_boot_t;

/* Plan the configuration of `node` (loaded by rt_canopen_config_load;
 * node->profile the CiA profile 0x1000 must show, 0 for any);
 * mode / mode_fallback the drive's modes of operation (rt_co_mode_t), 0 for
 * a node without. O(steps). b and node must not be NULL; node within the
 * loader's limits (RT_CO_PDOS_MAX PDOs a direction, RT_CO_MAP_ENTRIES_MAX
 * entries a PDO), which RT_CO_BOOT_STEPS_MAX is sized for. */
void rt_co_boot_plan(rt_co_boot_t *b, const rt_co_node_t *node, int mode, int mode_fallback);

/* Advance with the node's SDO client `sdo` (idle or owned by this plan; its
 * frames fed by the caller): start the next transfer, append the frames to
 * send to tx[*ntx..ntx_max), take the result. O(1) per call (a finished
 * step starts the next at the next call). Returns RT_CO_BOOT_BUSY,
 * RT_CO_BOOT_DONE (b->mode the mode taken) or RT_CO_BOOT_FAILED (b->fault
 * and its fields; stays failed). */
rt_co_boot_result_t rt_co_boot_advance(rt_co_boot_t *b, co_sdo_client_t *sdo, uint64_t now_us, co_frame_t *tx,
                                       size_t *ntx, size_t ntx_max);

/* The fault in words, naming the node (node->name, node_id), the object and
 * what was found and expected, e.g. "PDO mapping of io (node 3) RPDO1
 * 0x1600:2: found 0x64110310, expected 0x64110210". Writes at most n bytes
 * (NUL-terminated when n > 0); returns what snprintf returns. */
int rt_co_boot_fault_text(const rt_co_boot_t *b, const rt_co_node_t *node, char *buf, size_t n);

#endif
