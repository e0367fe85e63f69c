/*
 * rt_canopen_config.c - rt_canopen_config_load: configs/canopen.yaml read
 * with the project's one document reader (hosted/). Its quantities are
 * written once, in the CANOPEN_* lists below, from which both the libcyaml
 * schema and the range checks follow; the PDO maps are sequences of
 * {index, subindex, bits} checked here against the objects the driver knows
 * for each node's profile. The document reader itself is under fuzz
 * (runtime/fuzz/fuzz_config.c); this file adds only checks on loaded data.
 *
 * Checks beyond the ranges: node IDs distinct; heartbeat consumer time >
 * producer time; scalings non-zero; I/O channels distinct; per PDO: a
 * COB-ID in 0x181..0x57F (clear of NMT, SYNC, EMCY, TIME, SDO and heartbeat
 * COB-IDs) used by no other PDO of either direction, the transmission type
 * (TPDO 1, RPDO 0..240, 254, 255; default 1), 1..64 bits, every object one
 * of the driver's with its size, each process value mapped once; the
 * required process values all mapped; the bus load at most bus_load_max.
 */
#include "rt_canopen_config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cyaml/cyaml.h>

#include "svsdp_hosted/config_reader.h"

#define DEFAULT_CANOPEN_CONFIG "configs/canopen.yaml"
#define COB_ID_MIN 0x181u /* TPDO1 of node 1 */
#define COB_ID_MAX 0x57Fu /* RPDO4 of node 127 */

/* The bitrates of the SLCAN "Sn" command (CiA 301's and 100k). */
static const double co_bitrates[] = {10e3, 20e3, 50e3, 100e3, 125e3, 250e3, 500e3, 800e3, 1e6};

/* canopen.yaml's quantities: X(doc type, key prefix, key, unit, min, max,
 * flags, store, field of rt_canopen_config_t, one_of, one_of_count). */
#define CANOPEN_BUS(X)                                                                                            \
    X(bus_doc_t, "bus", bitrate, "bit/s", 10e3, 1e6, SVSDP_KEY_INTEGER | SVSDP_KEY_ONE_OF, SVSDP_STORE_INT,       \
      bitrate_bps, co_bitrates, sizeof co_bitrates / sizeof co_bitrates[0])                                       \
    X(bus_doc_t, "bus", sync_period_cycles, "1", 1, 1000, SVSDP_KEY_INTEGER, SVSDP_STORE_INT, sync_period_cycles, \
      NULL, 0)                                                                                                    \
    X(bus_doc_t, "bus", bus_load_max, "1", 0.0, 1.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_DOUBLE, bus_load_max, NULL, 0)
/* Every node: T its doc type, P its key, S its rt_co_node_t. Heartbeat
 * times as 0x1016 / 0x1017 hold them (ms, 16 bits). */
#define CANOPEN_NODE(X, T, P, S)                                                                                  \
    X(T, P, node_id, "1", 1, 127, SVSDP_KEY_INTEGER, SVSDP_STORE_INT, S.node_id, NULL, 0)                         \
    X(T, P, heartbeat_producer_time, "s", 0.001, 65.535, 0, SVSDP_STORE_DOUBLE, S.hb_producer_s, NULL, 0)         \
    X(T, P, heartbeat_consumer_time, "s", 0.001, 65.535, 0, SVSDP_STORE_DOUBLE, S.hb_consumer_s, NULL, 0)
#define CANOPEN_DRIVE(X)                                                                                          \
    CANOPEN_NODE(X, drive_doc_t, "nodes.drive", node[RT_CO_DRIVE])                                                \
    X(drive_doc_t, "nodes.drive", velocity_unit, "rad/s", -1e6, 1e6, 0, SVSDP_STORE_DOUBLE, velocity_unit_radps,  \
      NULL, 0)                                                                                                    \
    X(drive_doc_t, "nodes.drive", torque_unit, "N*m", -1e6, 1e6, 0, SVSDP_STORE_DOUBLE, torque_unit_Nm, NULL, 0)  \
    X(drive_doc_t, "nodes.drive", cia402_step_timeout, "s", 0.0, 60.0, SVSDP_KEY_MIN_OPEN, SVSDP_STORE_DOUBLE,    \
      cia402_step_timeout_s, NULL, 0)
#define CANOPEN_POSITION(X)                                                                                       \
    CANOPEN_NODE(X, position_doc_t, "nodes.position", node[RT_CO_POSITION])                                       \
    X(position_doc_t, "nodes.position", position_unit, "m", -1.0, 1.0, 0, SVSDP_STORE_DOUBLE, position_unit_m,    \
      NULL, 0)
#define CANOPEN_IO(X) CANOPEN_NODE(X, io_doc_t, "nodes.io", node[RT_CO_IO])
#define CANOPEN_PRESSURES(X)                                                                                      \
    X(pressures_doc_t, "nodes.io.pressures", channel_a, "1", 1, 254, SVSDP_KEY_INTEGER, SVSDP_STORE_INT,          \
      pressure_channel[0], NULL, 0)                                                                               \
    X(pressures_doc_t, "nodes.io.pressures", channel_b, "1", 1, 254, SVSDP_KEY_INTEGER, SVSDP_STORE_INT,          \
      pressure_channel[1], NULL, 0)                                                                               \
    X(pressures_doc_t, "nodes.io.pressures", gain, "Pa", -1e9, 1e9, 0, SVSDP_STORE_DOUBLE, pressure_gain_Pa,      \
      NULL, 0)                                                                                                    \
    X(pressures_doc_t, "nodes.io.pressures", offset, "Pa", -1e9, 1e9, 0, SVSDP_STORE_DOUBLE, pressure_offset_Pa,  \
      NULL, 0)
/* Analog outputs: P the key, S the fields' prefix (valve, pvlh). */
#define CANOPEN_OUTPUTS(X, P, S)                                                                                  \
    X(outputs_doc_t, P, channel_a, "1", 1, 254, SVSDP_KEY_INTEGER, SVSDP_STORE_INT, S##_channel[0], NULL, 0)      \
    X(outputs_doc_t, P, channel_b, "1", 1, 254, SVSDP_KEY_INTEGER, SVSDP_STORE_INT, S##_channel[1], NULL, 0)      \
    X(outputs_doc_t, P, gain, "1", -1e6, 1e6, 0, SVSDP_STORE_DOUBLE, S##_gain, NULL, 0)                           \
    X(outputs_doc_t, P, offset, "1", -32768, 65535, 0, SVSDP_STORE_DOUBLE, S##_offset, NULL, 0)

#define ROW(T, P, key, unit, lo, hi, flags, store, field, one_of, n) \
    {P "." #key, unit, lo, hi, flags, store, offsetof(rt_canopen_config_t, field), 1, one_of, n},
/* the optional pvlh: described for messages, checked only when given */
#define ROW_LATER(T, P, key, unit, lo, hi, flags, store, field, one_of, n) \
    {P "." #key, unit, lo, hi, flags, SVSDP_STORE_NONE, offsetof(rt_canopen_config_t, field), 1, one_of, n},
static const svsdp_config_key_t canopen_quantities[] = {
    CANOPEN_BUS(ROW) CANOPEN_DRIVE(ROW) CANOPEN_POSITION(ROW) CANOPEN_IO(ROW) CANOPEN_PRESSURES(ROW)
    CANOPEN_OUTPUTS(ROW, "nodes.io.valves", valve) CANOPEN_OUTPUTS(ROW_LATER, "nodes.io.pvlh", pvlh)};
static const svsdp_config_key_t pvlh_quantities[] = {CANOPEN_OUTPUTS(ROW, "nodes.io.pvlh", pvlh)};
#define MEMBER(T, P, key, ...) svsdp_cfg_quantity_t *key;
#define FIELD(T, P, key, ...) SVSDP_CFG_NUMBER(CYAML_FLAG_DEFAULT, T, key),

/* PDOs: {cob_id, map: [{index, subindex, bits}]} */
typedef struct {
    unsigned index, subindex, bits;
} entry_doc_t;
static const cyaml_schema_field_t entry_fields[] = {
    CYAML_FIELD_UINT("index", CYAML_FLAG_DEFAULT, entry_doc_t, index),
    CYAML_FIELD_UINT("subindex", CYAML_FLAG_DEFAULT, entry_doc_t, subindex),
    CYAML_FIELD_UINT("bits", CYAML_FLAG_DEFAULT, entry_doc_t, bits), CYAML_FIELD_END};
static const cyaml_schema_value_t entry_schema = {CYAML_VALUE_MAPPING(CYAML_FLAG_DEFAULT, entry_doc_t, entry_fields)};

typedef struct {
    unsigned cob_id;
    unsigned *transmission_type; /* optional: NULL -> RT_CO_TT_DEFAULT */
    entry_doc_t *map;
    unsigned map_count;
} pdo_doc_t;
static const cyaml_schema_field_t pdo_fields[] = {
    CYAML_FIELD_UINT("cob_id", CYAML_FLAG_DEFAULT, pdo_doc_t, cob_id),
    CYAML_FIELD_UINT_PTR("transmission_type", CYAML_FLAG_POINTER | CYAML_FLAG_OPTIONAL, pdo_doc_t,
                         transmission_type),
    CYAML_FIELD_SEQUENCE("map", CYAML_FLAG_POINTER, pdo_doc_t, map, &entry_schema, 0, CYAML_UNLIMITED),
    CYAML_FIELD_END};
static const cyaml_schema_value_t pdo_schema = {CYAML_VALUE_MAPPING(CYAML_FLAG_DEFAULT, pdo_doc_t, pdo_fields)};
#define PDO_LIST(T, name) CYAML_FIELD_SEQUENCE(#name, CYAML_FLAG_POINTER, T, name, &pdo_schema, 0, CYAML_UNLIMITED)

typedef struct {
    CANOPEN_BUS(MEMBER)
} bus_doc_t;
static const cyaml_schema_field_t bus_fields[] = {CANOPEN_BUS(FIELD) CYAML_FIELD_END};

static const cyaml_strval_t mode_strings[] = {{"csv", RT_CO_MODE_CSV}, {"pv", RT_CO_MODE_PV}};
/* optional per node: absent is 0, "write" */
static const cyaml_strval_t pdo_mapping_strings[] = {{"write", RT_CO_PDO_MAPPING_WRITE},
                                                     {"fixed", RT_CO_PDO_MAPPING_FIXED}};
#define PDO_MAPPING(T) SVSDP_CFG_CHOICE(CYAML_FLAG_OPTIONAL, T, pdo_mapping, pdo_mapping_strings)
typedef struct {
    CANOPEN_DRIVE(MEMBER)
    int mode_of_operation, mode_fallback;
    int pdo_mapping;
    pdo_doc_t *rpdo, *tpdo;
    unsigned rpdo_count, tpdo_count;
} drive_doc_t;
static const cyaml_schema_field_t drive_fields[] = {
    CANOPEN_DRIVE(FIELD) SVSDP_CFG_CHOICE(CYAML_FLAG_DEFAULT, drive_doc_t, mode_of_operation, mode_strings),
    SVSDP_CFG_CHOICE(CYAML_FLAG_DEFAULT, drive_doc_t, mode_fallback, mode_strings), PDO_MAPPING(drive_doc_t),
    PDO_LIST(drive_doc_t, rpdo), PDO_LIST(drive_doc_t, tpdo), CYAML_FIELD_END};

typedef struct {
    CANOPEN_POSITION(MEMBER)
    int pdo_mapping;
    pdo_doc_t *tpdo;
    unsigned tpdo_count;
} position_doc_t;
static const cyaml_schema_field_t position_fields[] = {CANOPEN_POSITION(FIELD) PDO_MAPPING(position_doc_t),
                                                       PDO_LIST(position_doc_t, tpdo), CYAML_FIELD_END};

typedef struct {
    CANOPEN_PRESSURES(MEMBER)
} pressures_doc_t;
static const cyaml_schema_field_t pressures_fields[] = {CANOPEN_PRESSURES(FIELD) CYAML_FIELD_END};

typedef struct {
    CANOPEN_OUTPUTS(MEMBER, "", valve)
} outputs_doc_t;
static const cyaml_schema_field_t outputs_fields[] = {CANOPEN_OUTPUTS(FIELD, "", valve) CYAML_FIELD_END};

typedef struct {
    CANOPEN_IO(MEMBER)
    pressures_doc_t *pressures;
    outputs_doc_t *valves, *pvlh;
    int pdo_mapping;
    pdo_doc_t *rpdo, *tpdo;
    unsigned rpdo_count, tpdo_count;
} io_doc_t;
static const cyaml_schema_field_t io_fields[] = {
    CANOPEN_IO(FIELD) SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, io_doc_t, pressures, pressures_fields),
    SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, io_doc_t, valves, outputs_fields),
    SVSDP_CFG_SECTION(CYAML_FLAG_OPTIONAL, io_doc_t, pvlh, outputs_fields), PDO_MAPPING(io_doc_t),
    PDO_LIST(io_doc_t, rpdo), PDO_LIST(io_doc_t, tpdo), CYAML_FIELD_END};

typedef struct {
    drive_doc_t *drive;
    position_doc_t *position;
    io_doc_t *io;
} nodes_doc_t;
static const cyaml_schema_field_t nodes_fields[] = {
    SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, nodes_doc_t, drive, drive_fields),
    SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, nodes_doc_t, position, position_fields),
    SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, nodes_doc_t, io, io_fields), CYAML_FIELD_END};

typedef struct {
    bus_doc_t *bus;
    nodes_doc_t *nodes;
} canopen_doc_t;
static const cyaml_schema_field_t canopen_fields[] = {
    SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, canopen_doc_t, bus, bus_fields),
    SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, canopen_doc_t, nodes, nodes_fields), CYAML_FIELD_END};
static const cyaml_schema_value_t canopen_schema = {
    CYAML_VALUE_MAPPING(CYAML_FLAG_POINTER, canopen_doc_t, canopen_fields)};

static const svsdp_cfg_doc_kind_t canopen_kind = {&canopen_schema, canopen_quantities,
                                                  sizeof canopen_quantities / sizeof canopen_quantities[0], 0};
static const svsdp_cfg_doc_kind_t pvlh_kind = {&canopen_schema, pvlh_quantities,
                                               sizeof pvlh_quantities / sizeof pvlh_quantities[0], 0};

/* ------------------------------------------------------------------------
 * The objects the driver knows, per node and direction
 * ---------------------------------------------------------------------- */

typedef struct {
    uint16_t index;
    uint8_t subindex;
    uint8_t bits;
    uint8_t is_signed;
    size_t offset;    /* into rt_co_values_t */
    unsigned pv;      /* RT_CO_PV_* */
    const char *name;
} known_t;

#define KNOWN_MAX 8
#define V(member) offsetof(rt_co_values_t, member)

/* The objects of node `role`'s RPDOs (rx) or TPDOs; n of them. */
static size_t known_objects(const rt_canopen_config_t *c, rt_co_role_t role, int rx, known_t k[KNOWN_MAX]) {
    size_t n = 0;
    switch (role) {
    case RT_CO_DRIVE:
        if (rx) {
            k[n++] = (known_t){0x6040, 0, 16, 0, V(controlword), RT_CO_PV_CONTROLWORD, "controlword"};
            k[n++] = (known_t){0x60FF, 0, 32, 1, V(target_velocity), RT_CO_PV_TARGET_VELOCITY, "target velocity"};
            k[n++] = (known_t){0x6060, 0, 8, 1, V(modes_of_operation), RT_CO_PV_MODES, "modes of operation"};
        } else {
            k[n++] = (known_t){0x6041, 0, 16, 0, V(statusword), RT_CO_PV_STATUSWORD, "statusword"};
            k[n++] = (known_t){0x606C, 0, 32, 1, V(velocity_actual), RT_CO_PV_VELOCITY, "velocity actual value"};
            k[n++] = (known_t){0x6077, 0, 16, 1, V(torque_actual), RT_CO_PV_TORQUE, "torque actual value"};
            k[n++] = (known_t){0x6061, 0, 8, 1, V(modes_display), RT_CO_PV_MODES_DISPLAY,
                               "modes of operation display"};
        }
        break;
    case RT_CO_POSITION:
        if (!rx) {
            k[n++] = (known_t){0x6004, 0, 32, 0, V(position), RT_CO_PV_POSITION, "position value"};
        }
        break;
    case RT_CO_IO:
        if (rx) {
            k[n++] = (known_t){0x6411, (uint8_t)c->valve_channel[0], 16, 1, V(valve_a), RT_CO_PV_VALVE_A,
                               "valve A setpoint (valves.channel_a)"};
            k[n++] = (known_t){0x6411, (uint8_t)c->valve_channel[1], 16, 1, V(valve_b), RT_CO_PV_VALVE_B,
                               "valve B setpoint (valves.channel_b)"};
            if (c->has_pvlh) {
                k[n++] = (known_t){0x6411, (uint8_t)c->pvlh_channel[0], 16, 1, V(hold_valve_a),
                                   RT_CO_PV_HOLD_VALVE_A, "hold valve A setpoint (pvlh.channel_a)"};
                k[n++] = (known_t){0x6411, (uint8_t)c->pvlh_channel[1], 16, 1, V(hold_valve_b),
                                   RT_CO_PV_HOLD_VALVE_B, "hold valve B setpoint (pvlh.channel_b)"};
            }
        } else {
            k[n++] = (known_t){0x6401, (uint8_t)c->pressure_channel[0], 16, 1, V(pressure_a), RT_CO_PV_PRESSURE_A,
                               "pressure A (pressures.channel_a)"};
            k[n++] = (known_t){0x6401, (uint8_t)c->pressure_channel[1], 16, 1, V(pressure_b), RT_CO_PV_PRESSURE_B,
                               "pressure B (pressures.channel_b)"};
        }
        break;
    default:
        break;
    }
    return n;
}

static svsdp_cfg_text_t known_list(const known_t *k, size_t n) {
    svsdp_cfg_text_t t;
    size_t used = 0;
    t.s[0] = '\0';
    for (size_t i = 0; i < n && used < sizeof t.s; ++i) {
        used += (size_t)snprintf(t.s + used, sizeof t.s - used, "%s0x%04X:%u %u bits (%s)", i ? ", " : "",
                                 (unsigned)k[i].index, (unsigned)k[i].subindex, (unsigned)k[i].bits, k[i].name);
    }
    if (n == 0) {
        snprintf(t.s, sizeof t.s, "none");
    }
    return t;
}

static const char *const node_names[RT_CO_NODES] = {"drive", "position", "io"};

/* What CiA 301's pre-defined connection set uses a COB-ID outside the PDO
 * range for (" (SYNC)", ...), or "" when nothing. */
static svsdp_cfg_text_t reserved_use(unsigned id) {
    svsdp_cfg_text_t t;
    t.s[0] = '\0';
    if (id == 0x000u) {
        snprintf(t.s, sizeof t.s, " (the NMT command)");
    } else if (id == 0x080u) {
        snprintf(t.s, sizeof t.s, " (SYNC)");
    } else if (id > 0x080u && id <= 0x0FFu) {
        snprintf(t.s, sizeof t.s, " (the EMCY of node %u)", id - 0x080u);
    } else if (id == 0x100u) {
        snprintf(t.s, sizeof t.s, " (TIME)");
    } else if (id > 0x580u && id <= 0x5FFu) {
        snprintf(t.s, sizeof t.s, " (the SDO response of node %u)", id - 0x580u);
    } else if (id > 0x600u && id <= 0x67Fu) {
        snprintf(t.s, sizeof t.s, " (the SDO request to node %u)", id - 0x600u);
    } else if (id > 0x700u && id <= 0x77Fu) {
        snprintf(t.s, sizeof t.s, " (the heartbeat of node %u)", id - 0x700u);
    }
    return t;
}
static const int node_profiles[RT_CO_NODES] = {402, 406, 401};

/* Where each process value is mapped (for "mapped twice" and the required check). */
typedef struct {
    char key[14][SVSDP_CFG_KEY_MAX + 16];
} mapped_t;

static int pv_bit(unsigned pv) {
    int b = 0;
    while (pv > 1u) {
        pv >>= 1;
        ++b;
    }
    return b;
}

static int load_pdos(const svsdp_cfg_reader_t *rd, rt_canopen_config_t *c, rt_co_role_t role, int rx,
                     const pdo_doc_t *docs, unsigned n_docs, mapped_t *mapped) {
    rt_co_node_t *node = &c->node[role];
    rt_co_pdo_t *pdos = rx ? node->rpdo : node->tpdo;
    const char *dir = rx ? "rpdo" : "tpdo";
    known_t known[KNOWN_MAX];
    const size_t n_known = known_objects(c, role, rx, known);
    char key[SVSDP_CFG_KEY_MAX];

    if (n_docs > RT_CO_PDOS_MAX) {
        snprintf(key, sizeof key, "nodes.%s.%s", node_names[role], dir);
        return svsdp_cfg_fail(rd, key, "%u PDOs: expected at most %d", n_docs, RT_CO_PDOS_MAX);
    }
    for (unsigned p = 0; p < n_docs; ++p) {
        const pdo_doc_t *d = &docs[p];
        rt_co_pdo_t *pdo = &pdos[p];
        unsigned bits = 0;
        snprintf(key, sizeof key, "nodes.%s.%s[%u].cob_id", node_names[role], dir, p);
        if (d->cob_id < COB_ID_MIN || d->cob_id > COB_ID_MAX) {
            return svsdp_cfg_fail(rd, key, "value 0x%X%s: expected a PDO COB-ID in [0x%X, 0x%X] (CiA 301: "
                                  "TPDO1..4 0x181.., RPDO1..4 ..0x57F; NMT, SYNC, EMCY, TIME, SDO and heartbeat "
                                  "lie outside)", d->cob_id, reserved_use(d->cob_id).s, COB_ID_MIN, COB_ID_MAX);
        }
        pdo->cob_id = d->cob_id;
        snprintf(key, sizeof key, "nodes.%s.%s[%u].transmission_type", node_names[role], dir, p);
        const unsigned tt = d->transmission_type ? *d->transmission_type : RT_CO_TT_DEFAULT;
        if (rx && !(tt <= 240u || tt == 254u || tt == 255u)) {
            return svsdp_cfg_fail(rd, key, "value %u: expected 0..240 (synchronous: applied at the next SYNC) or "
                                  "254, 255 (event-driven: applied on reception) for an RPDO (CiA 301)", tt);
        }
        if (!rx && tt != 1u) {
            return svsdp_cfg_fail(rd, key, "value %u: expected 1 for a TPDO (synchronous, every SYNC: the driver's "
                                  "input freshness and the bus load count every TPDO once per SYNC)", tt);
        }
        pdo->transmission_type = (uint8_t)tt;
        snprintf(key, sizeof key, "nodes.%s.%s[%u].map", node_names[role], dir, p);
        if (d->map_count == 0) {
            return svsdp_cfg_fail(rd, key, "no objects: expected 1 to %d objects of %s", RT_CO_MAP_ENTRIES_MAX,
                                  known_list(known, n_known).s);
        }
        for (unsigned e = 0; e < d->map_count; ++e) {
            bits += d->map[e].bits;
        }
        if (bits > 64u) {
            return svsdp_cfg_fail(rd, key, "%u bits: expected at most 64 bits (8 bytes) in one PDO", bits);
        }
        for (unsigned e = 0; e < d->map_count; ++e) {
            const entry_doc_t *m = &d->map[e];
            const known_t *k = NULL;
            char ekey[SVSDP_CFG_KEY_MAX + 16];
            snprintf(ekey, sizeof ekey, "%s[%u]", key, e);
            for (size_t i = 0; i < n_known; ++i) {
                if (known[i].index == m->index && known[i].subindex == m->subindex) {
                    k = &known[i];
                }
            }
            if (k == NULL) {
                return svsdp_cfg_fail(rd, ekey, "object 0x%04X:%u: expected one the driver knows in a %s of "
                                      "nodes.%s (CiA %d): %s", m->index, m->subindex, rx ? "RPDO" : "TPDO",
                                      node_names[role], node_profiles[role], known_list(known, n_known).s);
            }
            if (m->bits != k->bits) {
                return svsdp_cfg_fail(rd, ekey, "object 0x%04X:%u (%s) with %u bits: expected %u bits",
                                      m->index, m->subindex, k->name, m->bits, (unsigned)k->bits);
            }
            char *where = mapped->key[pv_bit(k->pv)];
            if (where[0] != '\0') {
                return svsdp_cfg_fail(rd, ekey, "object 0x%04X:%u (%s) mapped a second time: expected it once "
                                      "(%s has it)", m->index, m->subindex, k->name, where);
            }
            snprintf(where, sizeof mapped->key[0], "%s", ekey);
            pdo->entries[e] = (co_pdo_entry_t){k->index, k->subindex, k->bits, k->is_signed, k->offset};
            pdo->carries |= k->pv;
        }
        pdo->count = d->map_count;
        pdo->bits = bits;
    }
    if (rx) {
        node->n_rpdo = n_docs;
    } else {
        node->n_tpdo = n_docs;
    }
    return 0;
}

/* ------------------------------------------------------------------------
 * Checks
 * ---------------------------------------------------------------------- */

static int check_nodes(const svsdp_cfg_reader_t *rd, const rt_canopen_config_t *c) {
    char key[SVSDP_CFG_KEY_MAX];
    for (int i = 0; i < RT_CO_NODES; ++i) {
        const rt_co_node_t *n = &c->node[i];
        for (int j = 0; j < i; ++j) {
            if (c->node[j].node_id == n->node_id) {
                snprintf(key, sizeof key, "nodes.%s.node_id", n->name);
                return svsdp_cfg_fail(rd, key, "value %d: expected a node ID no other node has (nodes.%s.node_id "
                                      "is %d)", n->node_id, c->node[j].name, c->node[j].node_id);
            }
        }
        if (!(n->hb_consumer_s > n->hb_producer_s)) {
            snprintf(key, sizeof key, "nodes.%s.heartbeat_consumer_time", n->name);
            return svsdp_cfg_fail(rd, key, "value %.10g s: expected more than nodes.%s.heartbeat_producer_time "
                                  "%.10g s (else a healthy node times out)", n->hb_consumer_s, n->name,
                                  n->hb_producer_s);
        }
    }
    return 0;
}

static int check_scalings(const svsdp_cfg_reader_t *rd, const rt_canopen_config_t *c) {
    const struct {
        const char *key, *unit;
        double v;
        int present;
    } s[] = {{"nodes.drive.velocity_unit", "rad/s", c->velocity_unit_radps, 1},
             {"nodes.drive.torque_unit", "N*m", c->torque_unit_Nm, 1},
             {"nodes.position.position_unit", "m", c->position_unit_m, 1},
             {"nodes.io.pressures.gain", "Pa", c->pressure_gain_Pa, 1},
             {"nodes.io.valves.gain", "1", c->valve_gain, 1},
             {"nodes.io.pvlh.gain", "1", c->pvlh_gain, c->has_pvlh}};
    for (size_t i = 0; i < sizeof s / sizeof s[0]; ++i) {
        if (s[i].present && !(isfinite(s[i].v) && s[i].v != 0.0)) {
            return svsdp_cfg_fail(rd, s[i].key, "value %s: expected a finite, non-zero factor",
                                  svsdp_cfg_value_text(s[i].v, s[i].unit).s);
        }
    }
    if (c->pressure_channel[0] == c->pressure_channel[1]) {
        return svsdp_cfg_fail(rd, "nodes.io.pressures.channel_b", "value %d: expected another input than "
                              "pressures.channel_a", c->pressure_channel[1]);
    }
    const int out[4] = {c->valve_channel[0], c->valve_channel[1], c->pvlh_channel[0], c->pvlh_channel[1]};
    static const char *const out_keys[4] = {"nodes.io.valves.channel_a", "nodes.io.valves.channel_b",
                                            "nodes.io.pvlh.channel_a", "nodes.io.pvlh.channel_b"};
    for (int i = 1; i < (c->has_pvlh ? 4 : 2); ++i) {
        for (int j = 0; j < i; ++j) {
            if (out[i] == out[j]) {
                return svsdp_cfg_fail(rd, out_keys[i], "value %d: expected another output than %s", out[i],
                                      out_keys[j]);
            }
        }
    }
    return 0;
}

static int check_cob_ids(const svsdp_cfg_reader_t *rd, const rt_canopen_config_t *c) {
    /* every PDO in order: node, rpdo then tpdo */
    struct {
        uint32_t id;
        char key[SVSDP_CFG_KEY_MAX];
    } seen[RT_CO_NODES * 2 * RT_CO_PDOS_MAX];
    size_t n = 0;
    for (int i = 0; i < RT_CO_NODES; ++i) {
        for (int rx = 1; rx >= 0; --rx) {
            const rt_co_node_t *node = &c->node[i];
            const size_t count = rx ? node->n_rpdo : node->n_tpdo;
            for (size_t p = 0; p < count; ++p) {
                const uint32_t id = rx ? node->rpdo[p].cob_id : node->tpdo[p].cob_id;
                char key[SVSDP_CFG_KEY_MAX];
                snprintf(key, sizeof key, "nodes.%s.%s[%zu].cob_id", node->name, rx ? "rpdo" : "tpdo", p);
                for (size_t j = 0; j < n; ++j) {
                    if (seen[j].id == id) {
                        return svsdp_cfg_fail(rd, key, "value 0x%X: expected a COB-ID no other PDO uses (%s is "
                                              "0x%X)", id, seen[j].key, id);
                    }
                }
                seen[n].id = id;
                snprintf(seen[n].key, sizeof seen[n].key, "%s", key);
                ++n;
            }
        }
    }
    return 0;
}

static int check_required(const svsdp_cfg_reader_t *rd, const rt_canopen_config_t *c, const mapped_t *mapped) {
    static const struct {
        unsigned pv;
        rt_co_role_t role;
        int rx;
        const char *what;
    } req[] = {{RT_CO_PV_STATUSWORD, RT_CO_DRIVE, 0, "statusword 0x6041:0"},
               {RT_CO_PV_VELOCITY, RT_CO_DRIVE, 0, "velocity actual value 0x606C:0"},
               {RT_CO_PV_CONTROLWORD, RT_CO_DRIVE, 1, "controlword 0x6040:0"},
               {RT_CO_PV_TARGET_VELOCITY, RT_CO_DRIVE, 1, "target velocity 0x60FF:0"},
               {RT_CO_PV_POSITION, RT_CO_POSITION, 0, "position value 0x6004:0"},
               {RT_CO_PV_PRESSURE_A, RT_CO_IO, 0, "pressure A 0x6401:pressures.channel_a"},
               {RT_CO_PV_PRESSURE_B, RT_CO_IO, 0, "pressure B 0x6401:pressures.channel_b"},
               {RT_CO_PV_VALVE_A, RT_CO_IO, 1, "valve A setpoint 0x6411:valves.channel_a"},
               {RT_CO_PV_VALVE_B, RT_CO_IO, 1, "valve B setpoint 0x6411:valves.channel_b"},
               {RT_CO_PV_HOLD_VALVE_A, RT_CO_IO, 1, "hold valve A setpoint 0x6411:pvlh.channel_a"},
               {RT_CO_PV_HOLD_VALVE_B, RT_CO_IO, 1, "hold valve B setpoint 0x6411:pvlh.channel_b"}};
    for (size_t i = 0; i < sizeof req / sizeof req[0]; ++i) {
        const int needed = !(req[i].pv & (RT_CO_PV_HOLD_VALVE_A | RT_CO_PV_HOLD_VALVE_B)) || c->has_pvlh;
        if (needed && mapped->key[pv_bit(req[i].pv)][0] == '\0') {
            char key[SVSDP_CFG_KEY_MAX];
            snprintf(key, sizeof key, "nodes.%s.%s", node_names[req[i].role], req[i].rx ? "rpdo" : "tpdo");
            return svsdp_cfg_fail(rd, key, "%s not mapped: expected it in one %s of nodes.%s (the driver needs it "
                                  "every cycle)", req[i].what, req[i].rx ? "RPDO" : "TPDO", node_names[req[i].role]);
        }
    }
    return 0;
}

/* ------------------------------------------------------------------------
 * Bus load
 * ---------------------------------------------------------------------- */

/* A classic (CAN 2.0A) data frame with an 11-bit identifier and n data
 * bytes is 47 + 8n bits (SOF 1, identifier 11, RTR 1, IDE 1, r0 1, DLC 4,
 * data 8n, CRC 15, CRC delimiter 1, ACK 2, EOF 7, interframe space 3);
 * of them the 34 + 8n bits from SOF to the CRC are stuffed, at worst one
 * stuff bit per 4 after the first: floor((34 + 8n - 1) / 4). In all
 * 47 + 8n + floor((34 + 8n - 1) / 4): 55 bits for n = 0, 135 for n = 8
 * (R. I. Davis, A. Burns, R. J. Bril, J. J. Lukkien, "Controller Area
 * Network (CAN) schedulability analysis: Refuted, revisited and revised",
 * Real-Time Systems 35(3), 2007, eq. (3), with g = 34). */
unsigned rt_co_frame_bits(unsigned n_bytes) {
    return 47u + 8u * n_bytes + (34u + 8u * n_bytes - 1u) / 4u;
}

rt_co_bus_load_t rt_canopen_bus_load(const rt_canopen_config_t *c, double cycle_period_s) {
    rt_co_bus_load_t b;
    double pdo_bits = 0.0;
    memset(&b, 0, sizeof b);
    b.cycle_period_s = cycle_period_s;
    b.sync_period_s = c->sync_period_cycles * cycle_period_s;
    for (int i = 0; i < RT_CO_NODES; ++i) {
        const rt_co_node_t *n = &c->node[i];
        for (size_t p = 0; p < n->n_rpdo; ++p) {
            pdo_bits += rt_co_frame_bits((n->rpdo[p].bits + 7u) / 8u);
        }
        for (size_t p = 0; p < n->n_tpdo; ++p) {
            pdo_bits += rt_co_frame_bits((n->tpdo[p].bits + 7u) / 8u);
        }
        if (n->hb_producer_s > 0.0) {
            b.heartbeat_bps += rt_co_frame_bits(1) / n->hb_producer_s; /* 0x700 + node, 1 byte */
        }
    }
    b.bits_per_sync = pdo_bits + rt_co_frame_bits(0);
    if (b.sync_period_s > 0.0) {
        b.pdo_bps = pdo_bits / b.sync_period_s;
        b.sync_bps = rt_co_frame_bits(0) / b.sync_period_s;
    }
    if (c->bitrate_bps > 0) {
        b.load = (b.pdo_bps + b.sync_bps + b.heartbeat_bps) / c->bitrate_bps;
    }
    return b;
}

static int check_bus_load(const svsdp_cfg_reader_t *rd, const rt_canopen_config_t *c, double cycle_period_s) {
    const rt_co_bus_load_t b = rt_canopen_bus_load(c, cycle_period_s);
    if (!(b.load <= c->bus_load_max)) {
        return svsdp_cfg_fail(rd, "bus.bus_load_max", "value %.10g: the bus load is %.4f (PDOs %.0f bit/s, SYNC "
                              "%.0f bit/s every %d x %.10g s, heartbeats %.0f bit/s, worst-case stuffing, at "
                              "bus.bitrate %d bit/s): expected the load at most bus_load_max (a higher "
                              "bus.bitrate, a larger bus.sync_period_cycles or fewer PDOs)",
                              c->bus_load_max, b.load, b.pdo_bps, b.sync_bps, c->sync_period_cycles,
                              cycle_period_s, b.heartbeat_bps, c->bitrate_bps);
    }
    return 0;
}

/* ------------------------------------------------------------------------
 * Loading
 * ---------------------------------------------------------------------- */

static int from_doc(const svsdp_cfg_reader_t *rd, const canopen_doc_t *doc, double cycle_period_s,
                    rt_canopen_config_t *c) {
    const nodes_doc_t *nodes = doc->nodes;
    static mapped_t mapped; /* loading is single-threaded (start-up) */
    memset(&mapped, 0, sizeof mapped);
    for (int i = 0; i < RT_CO_NODES; ++i) {
        c->node[i].name = node_names[i];
        c->node[i].profile = node_profiles[i];
    }
    if (svsdp_cfg_quantities(rd, doc, c) != 0) {
        return -1;
    }
    if (nodes->io->pvlh != NULL) {
        const svsdp_cfg_reader_t pvlh = {&pvlh_kind, rd->file, rd->err};
        if (svsdp_cfg_quantities(&pvlh, doc, c) != 0) {
            return -1;
        }
        c->has_pvlh = 1;
    }
    c->mode = (rt_co_mode_t)nodes->drive->mode_of_operation;
    c->mode_fallback = (rt_co_mode_t)nodes->drive->mode_fallback;
    c->node[RT_CO_DRIVE].pdo_mapping = (rt_co_pdo_mapping_t)nodes->drive->pdo_mapping;
    c->node[RT_CO_POSITION].pdo_mapping = (rt_co_pdo_mapping_t)nodes->position->pdo_mapping;
    c->node[RT_CO_IO].pdo_mapping = (rt_co_pdo_mapping_t)nodes->io->pdo_mapping;
    if (check_nodes(rd, c) != 0 || check_scalings(rd, c) != 0 ||
        load_pdos(rd, c, RT_CO_DRIVE, 1, nodes->drive->rpdo, nodes->drive->rpdo_count, &mapped) != 0 ||
        load_pdos(rd, c, RT_CO_DRIVE, 0, nodes->drive->tpdo, nodes->drive->tpdo_count, &mapped) != 0 ||
        load_pdos(rd, c, RT_CO_POSITION, 0, nodes->position->tpdo, nodes->position->tpdo_count, &mapped) != 0 ||
        load_pdos(rd, c, RT_CO_IO, 1, nodes->io->rpdo, nodes->io->rpdo_count, &mapped) != 0 ||
        load_pdos(rd, c, RT_CO_IO, 0, nodes->io->tpdo, nodes->io->tpdo_count, &mapped) != 0 ||
        check_cob_ids(rd, c) != 0 || check_required(rd, c, &mapped) != 0) {
        return -1;
    }
    return check_bus_load(rd, c, cycle_period_s);
}

int rt_canopen_config_load(const char *path, double cycle_period_s, rt_canopen_config_t *cfg, char *err,
                           size_t err_size) {
    svsdp_config_error_t *e;
    char none[1];
    int rc;
    if (err == NULL || err_size == 0) {
        err = none;
        err_size = sizeof none;
    }
    err[0] = '\0';
    if (cfg == NULL || !(cycle_period_s > 0.0)) {
        snprintf(err, err_size, "rt_canopen_config_load: cfg NULL or cycle period not > 0");
        return -1;
    }
    if (path == NULL) {
        path = DEFAULT_CANOPEN_CONFIG;
    }
    e = calloc(1, sizeof *e);
    if (e == NULL) {
        snprintf(err, err_size, "%s: out of memory", path);
        return -1;
    }
    memset(cfg, 0, sizeof *cfg);
    const svsdp_cfg_reader_t rd = {&canopen_kind, path, e};
    if (strlen(path) >= sizeof cfg->source_path) {
        rc = svsdp_cfg_fail(&rd, NULL, "path longer than %zu characters", sizeof cfg->source_path - 1);
    } else {
        cyaml_config_t cc;
        void *doc = NULL;
        snprintf(cfg->source_path, sizeof cfg->source_path, "%s", path);
        rc = svsdp_cfg_load_doc(&rd, &cc, CYAML_CFG_DEFAULT, &doc);
        if (rc == 0) {
            rc = from_doc(&rd, doc, cycle_period_s, cfg);
        }
        svsdp_cfg_free_doc(&rd, &cc, doc);
    }
    if (rc != 0) {
        snprintf(err, err_size, "%s", e->text);
        memset(cfg, 0, sizeof *cfg);
    }
    free(e);
    return rc;
}
