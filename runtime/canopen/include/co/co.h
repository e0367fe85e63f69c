/*
 * co.h - the runtime's small CANopen master core (CiA 301 NMT, heartbeat
 * consumer, SDO client, PDO mapping, SYNC producer, EMCY consumer; the
 * CiA 402 power state machine seen from the master).
 *
 * Frame level and transport independent: the caller moves co_frame_t to and
 * from SLCAN or SocketCAN (runtime/src/rt_slcan.h, rt_socketcan.c). No heap,
 * no blocking calls, no globals, no clock calls: every function that needs
 * the time takes the caller's monotonic time `now_us` (microseconds).
 * Every state lives in a struct the caller owns; one struct per concept and
 * per remote node. Not thread-safe: one caller per struct.
 *
 * Costs are for one call; "O(1)" means a few dozen instructions.
 * Only 11-bit identifiers; remote frames are not used.
 */
#ifndef SVSDP_CO_H
#define SVSDP_CO_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------- common */

#define CO_FRAME_MAX_LEN 8u
#define CO_NODE_ID_MAX 127u

/* A classic CAN data frame: 11-bit COB-ID, len 0..8 data bytes (the rest 0). */
typedef struct {
    uint32_t id;
    uint8_t len;
    uint8_t data[CO_FRAME_MAX_LEN];
} co_frame_t;

/* Return codes (negative); 0 is CO_OK, positive values are per function. */
enum {
    CO_OK = 0,
    CO_ERR_ARG = -1,          /* a NULL pointer, a node ID outside 1..127 (0 where allowed), ... */
    CO_ERR_BUSY = -2,         /* an SDO transfer is in progress */
    CO_ERR_FRAME = -3,        /* a frame with the right COB-ID but the wrong length */
    CO_ERR_PDO_OVERFLOW = -4, /* a PDO mapping longer than 64 bits, or an entry of 0 or > 64 bits */
    CO_ERR_PDO_LENGTH = -5    /* a received PDO shorter than its mapping */
};

/* ------------------------------------------------------------- co_nmt.c */

/* NMT command specifiers (CiA 301 7.2.8.3.1). */
typedef enum {
    CO_NMT_START = 0x01,             /* -> operational */
    CO_NMT_STOP = 0x02,              /* -> stopped */
    CO_NMT_PRE_OPERATIONAL = 0x80,   /* -> pre-operational */
    CO_NMT_RESET_NODE = 0x81,        /* reset application */
    CO_NMT_RESET_COMMUNICATION = 0x82
} co_nmt_cmd_t;

/* NMT states as a node reports them in its heartbeat (bit 7, the node
 * guarding toggle, masked off); CO_NMT_STATE_UNKNOWN before any report. */
typedef enum {
    CO_NMT_STATE_BOOTUP = 0x00,
    CO_NMT_STATE_STOPPED = 0x04,
    CO_NMT_STATE_OPERATIONAL = 0x05,
    CO_NMT_STATE_PRE_OPERATIONAL = 0x7F,
    CO_NMT_STATE_UNKNOWN = 0xFF
} co_nmt_state_t;

/* Build the NMT command frame (COB-ID 0, 2 bytes) for node_id; node_id 0
 * addresses all nodes. O(1). Returns CO_OK, or CO_ERR_ARG (out NULL,
 * node_id > 127, cmd not a co_nmt_cmd_t). */
int co_nmt_command(co_nmt_cmd_t cmd, uint8_t node_id, co_frame_t *out);

/* What the heartbeat consumer knows of one node. */
typedef enum {
    CO_HB_MISSING = 0,  /* no heartbeat nor boot-up seen yet */
    CO_HB_OK = 1,       /* the last one within the consumer time */
    CO_HB_TIMEOUT = 2   /* seen once, then silent longer than the consumer time */
} co_hb_status_t;

/* Heartbeat consumer of one node (CiA 301 7.2.8.3.2.2, object 0x1016). */
typedef struct {
    uint8_t node_id;             /* 1..127 */
    uint32_t consumer_time_us;   /* 0: never times out */
    co_nmt_state_t state;        /* state last reported (CO_NMT_STATE_BOOTUP after a boot-up) */
    int seen;                    /* a heartbeat or boot-up arrived */
    uint64_t last_us;            /* caller time of the last one */
    uint32_t bootups;            /* boot-up messages counted (a reset the master must follow up) */
    uint32_t heartbeats;         /* heartbeat messages counted (boot-ups included) */
} co_hb_t;

/* Set up the consumer of node_id. O(1). Returns CO_OK or CO_ERR_ARG
 * (hb NULL, node_id outside 1..127). */
int co_hb_init(co_hb_t *hb, uint8_t node_id, uint32_t consumer_time_us);

/* Offer a received frame. O(1). Returns 1 when it was this node's heartbeat
 * or boot-up (COB-ID 0x700 + node), 0 when it is not for this consumer,
 * CO_ERR_FRAME for COB-ID 0x700 + node with len != 1, CO_ERR_ARG on NULL. */
int co_hb_feed(co_hb_t *hb, const co_frame_t *f, uint64_t now_us);

/* The node's status at now_us (now_us - last_us > consumer_time_us is a
 * timeout). O(1). hb must not be NULL. */
co_hb_status_t co_hb_status(const co_hb_t *hb, uint64_t now_us);

/* 1 when the node's status is CO_HB_OK and its last state is operational
 * (want_operational != 0) or any state but boot-up (want_operational == 0);
 * else 0. O(1). hb must not be NULL. */
int co_nmt_node_ok(const co_hb_t *hb, uint64_t now_us, int want_operational);

/* ------------------------------------------------------ co_sdo_client.c */

/* SDO abort codes the client sends itself (CiA 301 table 22). */
#define CO_SDO_ABORT_TOGGLE 0x05030000u      /* toggle bit not alternated */
#define CO_SDO_ABORT_TIMEOUT 0x05040000u     /* SDO protocol timed out */
#define CO_SDO_ABORT_COMMAND 0x05040001u     /* command specifier not valid or unknown */
#define CO_SDO_ABORT_OUT_OF_MEMORY 0x05040005u /* upload larger than the caller's buffer */
#define CO_SDO_ABORT_LENGTH 0x06070010u      /* data length does not match */
#define CO_SDO_ABORT_NOT_IN_OD 0x06020000u   /* (a server's) object does not exist */

/* What co_sdo_poll reports. */
typedef enum {
    CO_SDO_IDLE = 0,   /* no transfer started since init */
    CO_SDO_SEND = 1,   /* *out holds a frame to send now (call poll again) */
    CO_SDO_WAIT = 2,   /* waiting for the server */
    CO_SDO_DONE = 3,   /* the transfer finished; upload: c->size bytes in the buffer */
    CO_SDO_ERROR = 4   /* aborted: c->abort_code, c->abort_by_server */
} co_sdo_result_t;

/* Client of one server node: one transfer at a time (expedited and
 * segmented; no block transfer). COB-IDs 0x600 + node (requests) and
 * 0x580 + node (responses). Fields are read-only for the caller. */
typedef struct {
    uint8_t node_id;
    uint32_t timeout_us;         /* per response */
    int phase;                   /* internal */
    int result;                  /* co_sdo_result_t once finished */
    uint16_t index;
    uint8_t subindex;
    const uint8_t *tx_data;      /* download source */
    uint8_t *rx_buf;             /* upload destination */
    size_t capacity;             /* upload buffer size / download length */
    size_t size;                 /* bytes moved so far; upload: size when done */
    size_t indicated;            /* upload: size the server indicated (0: none) */
    uint8_t toggle;              /* 0x00 or 0x10: the next segment's */
    int tx_pending;
    co_frame_t tx;
    uint64_t deadline_us;
    uint32_t abort_code;         /* when CO_SDO_ERROR */
    int abort_by_server;         /* 1: the server aborted, 0: this client did */
} co_sdo_client_t;

/* Set up the client of server node_id, idle. O(1). Returns CO_OK or
 * CO_ERR_ARG (c NULL, node_id outside 1..127, timeout_us 0). */
int co_sdo_client_init(co_sdo_client_t *c, uint8_t node_id, uint32_t timeout_us);

/* Start writing len bytes to index:subindex: expedited for 1..4 bytes,
 * segmented (size indicated) for 0 and 5.. bytes. data must stay valid
 * until the transfer ends. O(1). Returns CO_OK (the request is pending:
 * poll), CO_ERR_BUSY (a transfer is running), CO_ERR_ARG (c NULL, data
 * NULL with len > 0, len > UINT32_MAX). */
int co_sdo_start_download(co_sdo_client_t *c, uint16_t index, uint8_t subindex, const uint8_t *data,
                          size_t len, uint64_t now_us);

/* Start reading index:subindex into buf (capacity bytes; buf must stay
 * valid until the transfer ends). O(1). Returns CO_OK, CO_ERR_BUSY or
 * CO_ERR_ARG (c or buf NULL). */
int co_sdo_start_upload(co_sdo_client_t *c, uint16_t index, uint8_t subindex, uint8_t *buf, size_t capacity,
                        uint64_t now_us);

/* Offer a received frame. O(1) (an upload segment: copies up to 7 bytes).
 * Returns 1 when it was this server's response (COB-ID 0x580 + node) and
 * was used, 0 when it is not for this client or no transfer waits for it
 * (none runs, or its next request is still to be sent by poll),
 * CO_ERR_FRAME for a response of len != 8 (ignored), CO_ERR_ARG on NULL.
 * A server abort ends the transfer (CO_SDO_ERROR, abort_by_server = 1); a
 * protocol error (wrong toggle, unknown command, wrong index, too large)
 * ends it with an abort frame pending for poll. */
int co_sdo_feed(co_sdo_client_t *c, const co_frame_t *f, uint64_t now_us);

/* Advance: first a timeout check (no response within timeout_us of the
 * request: abort 0x05040000 pending), then a pending frame (CO_SDO_SEND,
 * *out filled), else the transfer's result. O(1). c and out must not be
 * NULL. */
co_sdo_result_t co_sdo_poll(co_sdo_client_t *c, uint64_t now_us, co_frame_t *out);

/* Abandon the running transfer with `code` (an abort frame pending for
 * poll). O(1). Returns CO_OK, or CO_ERR_ARG when c is NULL or no transfer
 * runs. */
int co_sdo_abort(co_sdo_client_t *c, uint32_t code);

/* ---------------------------------------------------------------- co_pdo.c */

/* One mapped object: bits long (1..64), its value at byte `offset` of the
 * caller's value struct, stored as uint8/16/32/64_t (the smallest that
 * holds `bits`; int*_t alike with is_signed, sign-extended on unpack). */
typedef struct {
    uint16_t index;
    uint8_t subindex;
    uint8_t bits;
    uint8_t is_signed;
    size_t offset;
} co_pdo_entry_t;

/* A PDO's mapping (objects 0x1600.. / 0x1A00..), entries in frame order,
 * packed LSB first from bit 0 of byte 0 (CiA 301 7.4.7.1). */
typedef struct {
    const co_pdo_entry_t *entries;
    size_t count;
} co_pdo_map_t;

/* Check a mapping: every entry 1..64 bits, in total at most 64 bits.
 * O(count). Returns the PDO's length in bytes (0..8), CO_ERR_PDO_OVERFLOW,
 * or CO_ERR_ARG (map NULL, entries NULL with count > 0). */
int co_pdo_check(const co_pdo_map_t *map);

/* Pack the values at `values` into a frame's data (out->len = the length;
 * out->id untouched, unused bytes 0). O(total bits). Returns the length in
 * bytes, CO_ERR_PDO_OVERFLOW or CO_ERR_ARG. */
int co_pdo_pack(const co_pdo_map_t *map, const void *values, co_frame_t *out);

/* Unpack a received PDO's data into the values at `values` (extra bytes
 * ignored). O(total bits). Returns the number of bytes used, CO_ERR_PDO_LENGTH
 * (f->len shorter than the mapping; nothing written; CiA 301 EMCY 0x8210),
 * CO_ERR_PDO_OVERFLOW or CO_ERR_ARG. */
int co_pdo_unpack(const co_pdo_map_t *map, const co_frame_t *f, void *values);

/* --------------------------------------------------------------- co_sync.c */

#define CO_SYNC_COB_ID 0x080u

/* SYNC producer (CiA 301 7.2.5, objects 0x1005/0x1006/0x1019). */
typedef struct {
    uint32_t period_us;          /* 0: only co_sync_frame (the caller's cycle paces it) */
    uint8_t counter_overflow;    /* 0: no counter (len 0); 2..240: counter 1..overflow (len 1) */
    uint8_t counter;             /* the next frame's counter */
    int started;
    uint64_t next_us;
    uint32_t late;               /* periods skipped because poll came too late */
} co_sync_t;

/* O(1). Returns CO_OK or CO_ERR_ARG (s NULL, counter_overflow 1 or > 240). */
int co_sync_init(co_sync_t *s, uint32_t period_us, uint8_t counter_overflow);

/* The next SYNC frame now, unconditionally (advances the counter). O(1).
 * s and out must not be NULL. */
void co_sync_frame(co_sync_t *s, co_frame_t *out);

/* Periodic: 1 with *out filled when a SYNC is due at now_us (the first at the
 * first call), else 0; more than one period late: one frame, the missed ones
 * counted in `late`. O(1). Returns CO_ERR_ARG on NULL or period_us 0. */
int co_sync_poll(co_sync_t *s, uint64_t now_us, co_frame_t *out);

/* --------------------------------------------------------------- co_emcy.c */

/* A decoded emergency message (CiA 301 7.2.7). */
typedef struct {
    uint8_t node_id;
    uint16_t error_code;         /* 0x0000: error reset / no error */
    uint8_t error_register;      /* object 0x1001 */
    uint8_t vendor[5];           /* manufacturer-specific error field */
} co_emcy_t;

/* Decode a frame if it is an EMCY (COB-ID 0x081..0x0FF). O(1). Returns 1
 * with *out filled, 0 when the frame is no EMCY (SYNC 0x080 included),
 * CO_ERR_FRAME for an EMCY COB-ID with len != 8, CO_ERR_ARG on NULL. */
int co_emcy_decode(const co_frame_t *f, co_emcy_t *out);

/* ------------------------------------------------------------- co_cia402.c */

/* CiA 402 power states (statusword 0x6041, bits 0-3, 5, 6). */
typedef enum {
    CO_402_UNKNOWN = 0,          /* a statusword matching no state */
    CO_402_NOT_READY_TO_SWITCH_ON,
    CO_402_SWITCH_ON_DISABLED,
    CO_402_READY_TO_SWITCH_ON,
    CO_402_SWITCHED_ON,
    CO_402_OPERATION_ENABLED,
    CO_402_QUICK_STOP_ACTIVE,
    CO_402_FAULT_REACTION_ACTIVE,
    CO_402_FAULT
} co_402_state_t;

/* Controlword 0x6040 commands (bits 0-3 and 7; the caller ORs in the
 * operation mode's bits 4-6, 8, 9). */
#define CO_402_CW_DISABLE_VOLTAGE 0x0000u
#define CO_402_CW_QUICK_STOP 0x0002u
#define CO_402_CW_SHUTDOWN 0x0006u
#define CO_402_CW_SWITCH_ON 0x0007u
#define CO_402_CW_DISABLE_OPERATION 0x0007u
#define CO_402_CW_ENABLE_OPERATION 0x000Fu
#define CO_402_CW_FAULT_RESET 0x0080u   /* acts on the rising edge */

/* The state a statusword shows. O(1). */
co_402_state_t co_402_state(uint16_t statusword);

/* A state's name (static string, "unknown" for others). O(1). */
const char *co_402_state_name(co_402_state_t s);

/* The power state machine stepper of one drive. Read-only for the caller
 * but for step_timeout_us. */
typedef struct {
    uint32_t step_timeout_us;    /* a step's longest wait for the drive's new state */
    uint16_t controlword;        /* the last returned */
    int step_active;
    co_402_state_t step_from;    /* the state the running step left from */
    uint8_t step_transition;     /* its transition number (CiA 402 fig. 6; 15 fault reset, 0 waiting) */
    uint64_t step_start_us;
    uint8_t failed_transition;   /* after CO_402_STEP_TIMEOUT */
    co_402_state_t failed_from;
} co_402_t;

/* What co_402_step returns. */
enum {
    CO_402_REACHED = 0,          /* the drive is in the wanted state; *controlword holds it there */
    CO_402_STEPPING = 1,         /* send *controlword and step again with the next statusword */
    CO_402_STEP_TIMEOUT = 2      /* the step failed_transition from failed_from did not complete in
                                    step_timeout_us; *controlword still the step's (the caller decides) */
};

/* O(1). Returns CO_OK or CO_ERR_ARG (d NULL, step_timeout_us 0). */
int co_402_init(co_402_t *d, uint32_t step_timeout_us);

/* Given the wanted state (switch on disabled, ready to switch on, switched
 * on, operation enabled or quick stop active) and the drive's statusword,
 * the next controlword, one standard transition at a time: 2, 3, 4 up; 5,
 * 6, 7, 8, 9, 10, 12 down; 11 to quick stop; 16 quick stop -> operation
 * enabled; 15 fault reset as a rising edge of bit 7 (0x00, then 0x80,
 * repeated). Not ready to switch on and fault reaction active are waited
 * out (disable voltage). The step's clock restarts whenever the state or
 * the wanted state changes. O(1). Returns CO_402_REACHED, CO_402_STEPPING,
 * CO_402_STEP_TIMEOUT, or CO_ERR_ARG (NULL, a wanted state not listed). */
int co_402_step(co_402_t *d, co_402_state_t wanted, uint16_t statusword, uint64_t now_us,
                uint16_t *controlword);

/* A transition's name, e.g. "2 shutdown (switch on disabled -> ready to
 * switch on)" (static string). O(1). */
const char *co_402_transition_name(uint8_t transition);

#ifdef __cplusplus
}
#endif

#endif
