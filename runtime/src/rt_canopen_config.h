/*
 * rt_canopen_config.h - configs/canopen.yaml: the CANopen bus the
 * `--io canopen:...` driver will run (bitrate, SYNC period, the CiA 402
 * drive, the CiA 406 position encoder, the CiA 401 analog I/O module with
 * the pressures, valves and optional load-hold valves), loaded once at
 * start-up with the project's document reader (hosted/), and the bus load
 * of its PDO set, SYNC and heartbeats.
 *
 * The PDO maps are co_pdo_map_t-ready tables (runtime/canopen/include/co/co.h):
 * each entry's offset points into rt_co_values_t, the raw process values the
 * driver packs and unpacks with co_pdo_pack / co_pdo_unpack.
 */
#ifndef SVSDP_RT_CANOPEN_CONFIG_H
#define SVSDP_RT_CANOPEN_CONFIG_H

#include <stddef.h>
#include <stdint.h>

#include "co/co.h"
#include "svsdp_hosted/config.h"

#define RT_CO_PDOS_MAX 4         /* per node and direction (CiA 301's default PDO count) */
#define RT_CO_MAP_ENTRIES_MAX 8  /* per PDO (64 bits of at least 8 each) */

/* How the start-up treats a node's PDO mapping (nodes.NAME.pdo_mapping):
 * write it over SDO (CiA 301's sequence; a refused mapping write falls back
 * to the read-back), or only read it back, its map being fixed. Either way
 * the mapping read back must equal the configured one. */
typedef enum { RT_CO_PDO_MAPPING_WRITE = 0, RT_CO_PDO_MAPPING_FIXED = 1 } rt_co_pdo_mapping_t;

#define RT_CO_TT_DEFAULT 1u      /* transmission type when a PDO gives none: synchronous, every SYNC */

/* The CiA 402 modes of operation the driver may ask for (0x6060). */
typedef enum { RT_CO_MODE_PV = 3, RT_CO_MODE_CSV = 9 } rt_co_mode_t;

/* The raw values the PDOs carry (the offsets of the map entries). */
typedef struct {
    /* drive RPDO */
    uint16_t controlword;        /* 0x6040 */
    int32_t target_velocity;     /* 0x60FF, drive velocity units */
    int8_t modes_of_operation;   /* 0x6060 */
    /* drive TPDO */
    uint16_t statusword;         /* 0x6041 */
    int32_t velocity_actual;     /* 0x606C, drive velocity units */
    int16_t torque_actual;       /* 0x6077, torque units */
    int8_t modes_display;        /* 0x6061 */
    /* position TPDO */
    uint32_t position;           /* 0x6004, counts */
    /* io TPDO: 0x6401 at pressures.channel_a / _b */
    int16_t pressure_a, pressure_b;
    /* io RPDO: 0x6411 at valves.channel_a / _b and pvlh.channel_a / _b */
    int16_t valve_a, valve_b;
    int16_t hold_valve_a, hold_valve_b;
} rt_co_values_t;

/* The process values (bits of rt_co_pdo_t.carries and of the "required"
 * check): each must be mapped exactly once. */
enum {
    RT_CO_PV_CONTROLWORD = 1u << 0,
    RT_CO_PV_TARGET_VELOCITY = 1u << 1,
    RT_CO_PV_MODES = 1u << 2,
    RT_CO_PV_STATUSWORD = 1u << 3,
    RT_CO_PV_VELOCITY = 1u << 4,
    RT_CO_PV_TORQUE = 1u << 5,
    RT_CO_PV_MODES_DISPLAY = 1u << 6,
    RT_CO_PV_POSITION = 1u << 7,
    RT_CO_PV_PRESSURE_A = 1u << 8,
    RT_CO_PV_PRESSURE_B = 1u << 9,
    RT_CO_PV_VALVE_A = 1u << 10,
    RT_CO_PV_VALVE_B = 1u << 11,
    RT_CO_PV_HOLD_VALVE_A = 1u << 12,
    RT_CO_PV_HOLD_VALVE_B = 1u << 13
};

/* One PDO: its COB-ID and its mapping (co_pdo_map_t{entries, count}). */
typedef struct {
    uint32_t cob_id;             /* 0x181..0x57F */
    uint8_t transmission_type;   /* sub 2 of 0x1400+n / 0x1800+n: TPDO 1; RPDO 0..240, 254, 255 */
    co_pdo_entry_t entries[RT_CO_MAP_ENTRIES_MAX];
    size_t count;
    unsigned bits;               /* sum of the entries' bits, <= 64 */
    unsigned carries;            /* RT_CO_PV_* */
} rt_co_pdo_t;

typedef enum { RT_CO_DRIVE = 0, RT_CO_POSITION = 1, RT_CO_IO = 2, RT_CO_NODES = 3 } rt_co_role_t;

/* One node: identity, heartbeats and PDOs (rpdo: master -> node). */
typedef struct {
    const char *name;            /* "drive", "position", "io" (the YAML key under nodes) */
    int profile;                 /* 402, 406, 401 */
    int node_id;                 /* 1..127, distinct */
    double hb_producer_s;        /* the node's 0x1017 */
    double hb_consumer_s;        /* the master's consumer time for it, > hb_producer_s */
    rt_co_pdo_mapping_t pdo_mapping; /* write (default) or fixed */
    rt_co_pdo_t rpdo[RT_CO_PDOS_MAX], tpdo[RT_CO_PDOS_MAX]; /* [n] is RPDO/TPDO n+1: 0x1400+n/0x1800+n */
    size_t n_rpdo, n_tpdo;
} rt_co_node_t;

typedef struct {
    char source_path[SVSDP_CONFIG_PATH_MAX];

    /* bus */
    int bitrate_bps;
    int sync_period_cycles;      /* SYNC every this many cycle periods, >= 1 */
    double bus_load_max;         /* (0, 1] */

    rt_co_node_t node[RT_CO_NODES]; /* indexed by rt_co_role_t */

    /* drive (CiA 402) */
    rt_co_mode_t mode, mode_fallback;
    double velocity_unit_radps;  /* rad/s per unit of 0x606C / 0x60FF, non-zero */
    double torque_unit_Nm;       /* N*m per unit of 0x6077, non-zero */
    double cia402_step_timeout_s;

    /* position (CiA 406) */
    double position_unit_m;      /* m per count of 0x6004, non-zero */

    /* io (CiA 401): pressures p_Pa = gain * raw + offset; outputs raw = gain * cmd + offset */
    int pressure_channel[2];     /* 0x6401 subindices of A, B */
    double pressure_gain_Pa, pressure_offset_Pa;
    int valve_channel[2];        /* 0x6411 subindices of A, B */
    double valve_gain, valve_offset;
    int has_pvlh;                /* nodes.io.pvlh given */
    int pvlh_channel[2];
    double pvlh_gain, pvlh_offset;
} rt_canopen_config_t;

/* The bus load of the configured PDO set, SYNC and heartbeats. */
typedef struct {
    double cycle_period_s;       /* the runtime's cycle.period it was computed for */
    double sync_period_s;        /* sync_period_cycles * cycle_period_s */
    double bits_per_sync;        /* SYNC + every PDO once (worst-case stuffing) */
    double pdo_bps, sync_bps, heartbeat_bps; /* bit/s */
    double load;                 /* (pdo + sync + heartbeat) / bitrate */
} rt_co_bus_load_t;

/* Bits on the bus of a classic CAN data frame with an 11-bit identifier
 * and n (0..8) data bytes, worst-case bit stuffing and the 3-bit
 * interframe space included. */
unsigned rt_co_frame_bits(unsigned n_bytes);

/* The bus load of cfg at the runtime's cycle period: every PDO once per
 * SYNC period (synchronous PDOs), the SYNC (no counter), each node's
 * heartbeat every hb_producer_s. */
rt_co_bus_load_t rt_canopen_bus_load(const rt_canopen_config_t *cfg, double cycle_period_s);

/* Load path (NULL: configs/canopen.yaml) and check it, the bus load at
 * cycle_period_s included. 0, or -1 with "FILE: KEY: found: expected" in
 * err. */
int rt_canopen_config_load(const char *path, double cycle_period_s, rt_canopen_config_t *cfg, char *err,
                           size_t err_size);

#endif
