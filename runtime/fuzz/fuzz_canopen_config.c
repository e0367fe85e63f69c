/*
 * fuzz_canopen_config.c - libFuzzer target: the CANopen bus configuration
 * loader (rt_canopen_config_load: libcyaml against its schema, the node,
 * COB-ID, mapping, heartbeat and bus-load checks) on arbitrary YAML. The
 * first byte picks the runtime's cycle period (1, 2, 5 or 10 ms), the rest
 * is the file. Checks: a refusal leaves a message naming the file; success
 * leaves a configuration inside what the loader promises (node ids 1..127
 * and distinct, consumer time above the producer's, at most 4 PDOs of at
 * most 8 entries and 64 bits each, every process value mapped once, the bus
 * load within the limit); nothing leaks (LeakSanitizer).
 */
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "rt_canopen_config.h"

static char g_path[PATH_MAX]; /* the scratch file (a fuzzer's globals are its own) */

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc;
    (void)argv;
    const char *tmp = getenv("TMPDIR");
    snprintf(g_path, sizeof g_path, "%s/svsdp-fuzz-canopen-XXXXXX", tmp != NULL && tmp[0] != '\0' ? tmp : "/tmp");
    const int fd = mkstemp(g_path); /* replaces the six X with a unique name */
    if (fd < 0) {
        abort();
    }
    close(fd);
    return 0;
}

static void check_pdo(const rt_co_pdo_t *pdo, unsigned *carried) {
    if (pdo->count > RT_CO_MAP_ENTRIES_MAX || pdo->bits > 64u || pdo->cob_id < 0x181u || pdo->cob_id > 0x57Fu) {
        abort();
    }
    unsigned bits = 0u;
    for (size_t e = 0; e < pdo->count; ++e) {
        bits += pdo->entries[e].bits;
    }
    if (bits != pdo->bits || (*carried & pdo->carries) != 0u) {
        abort(); /* a process value mapped twice */
    }
    *carried |= pdo->carries;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static const double periods_s[] = {1.0e-3, 2.0e-3, 5.0e-3, 10.0e-3};
    if (size < 1) {
        return 0;
    }
    const double period_s = periods_s[data[0] % 4u];
    FILE *f = fopen(g_path, "wb");
    if (f == NULL) {
        abort();
    }
    fwrite(data + 1, 1, size - 1, f);
    fclose(f);

    rt_canopen_config_t cfg;
    char err[1024] = "";
    if (rt_canopen_config_load(g_path, period_s, &cfg, err, sizeof err) != 0) {
        if (strncmp(err, g_path, strlen(g_path)) != 0) {
            abort(); /* every refusal names the file */
        }
        return 0;
    }
    unsigned carried = 0u;
    for (int r = 0; r < RT_CO_NODES; ++r) {
        const rt_co_node_t *n = &cfg.node[r];
        if (n->node_id < 1 || n->node_id > 127 || !(n->hb_consumer_s > n->hb_producer_s) ||
            n->n_rpdo > RT_CO_PDOS_MAX || n->n_tpdo > RT_CO_PDOS_MAX) {
            abort();
        }
        for (int o = 0; o < r; ++o) {
            if (cfg.node[o].node_id == n->node_id) {
                abort();
            }
        }
        for (size_t i = 0; i < n->n_rpdo; ++i) {
            check_pdo(&n->rpdo[i], &carried);
        }
        for (size_t i = 0; i < n->n_tpdo; ++i) {
            check_pdo(&n->tpdo[i], &carried);
        }
    }
    const unsigned required = RT_CO_PV_CONTROLWORD | RT_CO_PV_TARGET_VELOCITY | RT_CO_PV_STATUSWORD |
                              RT_CO_PV_VELOCITY | RT_CO_PV_POSITION | RT_CO_PV_PRESSURE_A | RT_CO_PV_PRESSURE_B |
                              RT_CO_PV_VALVE_A | RT_CO_PV_VALVE_B |
                              (cfg.has_pvlh ? (unsigned)(RT_CO_PV_HOLD_VALVE_A | RT_CO_PV_HOLD_VALVE_B) : 0u);
    const rt_co_bus_load_t load = rt_canopen_bus_load(&cfg, period_s);
    if ((carried & required) != required || cfg.sync_period_cycles < 1 || !(cfg.bus_load_max > 0.0) ||
        cfg.bus_load_max > 1.0 || !(load.load <= cfg.bus_load_max) || !isfinite(cfg.velocity_unit_radps) ||
        cfg.velocity_unit_radps == 0.0 || !isfinite(cfg.position_unit_m) || cfg.position_unit_m == 0.0) {
        abort();
    }
    return 0;
}
