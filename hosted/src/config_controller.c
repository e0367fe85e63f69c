/*
 * svsdp_config_load_controller: configs/controller.yaml and --set
 * overrides (svsdp_hosted/config.h); svsdp_config_table. The schema and
 * the table follow from controller_keys.h.
 */
#include <stdio.h>
#include <string.h>

#include "controller_keys.h"
#include "override.h"
#include "svsdp_hosted/config.h"
#include "svsdp_hosted/config_reader.h"
#include "svsdp_hosted/program.h"

#define MEMBER(section, key, unit, lo, hi, flags, store, dest) svsdp_cfg_quantity_t *key;
#define SECTION_STRUCT(section, list) typedef struct { list(MEMBER) } section##_doc_t;
CONTROLLER_SECTIONS(SECTION_STRUCT)

#define FIELD(section, key, unit, lo, hi, flags, store, dest) \
    SVSDP_CFG_NUMBER(CYAML_FLAG_DEFAULT, section##_doc_t, key),
#define SECTION_FIELDS(section, list) \
    static const cyaml_schema_field_t section##_fields[] = {list(FIELD) CYAML_FIELD_END};
CONTROLLER_SECTIONS(SECTION_FIELDS)

#define TOP_MEMBER(section, list) section##_doc_t *section;
typedef struct {
    CONTROLLER_SECTIONS(TOP_MEMBER)
} controller_doc_t;

#define TOP_FIELD(section, list) SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, controller_doc_t, section, section##_fields),
static const cyaml_schema_field_t controller_fields[] = {CONTROLLER_SECTIONS(TOP_FIELD) CYAML_FIELD_END};
static const cyaml_schema_value_t controller_schema = {
    CYAML_VALUE_MAPPING(CYAML_FLAG_POINTER, controller_doc_t, controller_fields)};

#define ROW(section, key, unit, lo, hi, flags, store, dest) \
    {#section "." #key, unit, lo, hi, flags, store, offsetof(svsdp_controller_config_t, dest), 1, NULL, 0},
#define SECTION_ROWS(section, list) list(ROW)
static const svsdp_config_key_t controller_table[] = {CONTROLLER_SECTIONS(SECTION_ROWS)};

static const svsdp_cfg_doc_kind_t controller_kind = {&controller_schema, controller_table,
                                                     sizeof controller_table / sizeof controller_table[0], 1};

const svsdp_config_key_t *svsdp_config_table(int doc, size_t *count) {
    size_t none = 0;
    count = count != NULL ? count : &none;
    switch (doc) {
    case SVSDP_DOC_PLANT:
        return svsdp_plant_params_table(count);
    case SVSDP_DOC_CONTROLLER:
        *count = controller_kind.n_rules;
        return controller_table;
    case SVSDP_DOC_SCENARIO:
        return svsdp_scenario_table(count);
    default:
        *count = 0;
        return NULL;
    }
}

int svsdp_config_fault_reactions(svsdp_controller_config_t *c, const char *file, svsdp_config_error_t *err) {
    const svsdp_cfg_reader_t at = {&controller_kind, file, err};
    const svsdp_cfg_reader_t *rd = &at;
    c->targets.stop1_faults = c->targets.stop2_faults = 0u;
    for (int bit = 0; bit < SVSDP_FAULT_COUNT; ++bit) {
        const int category = (int)c->reaction[bit];
        const unsigned mask = 1u << bit;
        if (category != SVSDP_STOP_0 && (mask & (unsigned)SVSDP_FAULTS_STOP0_ONLY) != 0u) {
            char key[SVSDP_CFG_KEY_MAX];
            const char *name = svsdp_fault_name(bit);
            size_t n = (size_t)snprintf(key, sizeof key, "fault_reaction.");
            for (size_t i = 0; name[i] != '\0' && n + 1 < sizeof key; ++i) {
                key[n++] = (char)(name[i] >= 'A' && name[i] <= 'Z' ? name[i] - 'A' + 'a' : name[i]);
            }
            key[n] = '\0';
            return svsdp_cfg_fail(rd, key, "value %d: expected 0 (STOP 0): without a valid measurement or drive "
                                  "there is nothing to decelerate with", category);
        }
        c->targets.stop1_faults |= category == SVSDP_STOP_1 ? mask : 0u;
        c->targets.stop2_faults |= category == SVSDP_STOP_2 ? mask : 0u;
    }
    return 0;
}

int svsdp_config_load_controller(const char *path, const svsdp_config_override_t *overrides, size_t n_overrides,
                                 svsdp_controller_config_t *config, svsdp_config_error_t *err) {
    const svsdp_cfg_reader_t rd = {&controller_kind, path, err};
    cyaml_config_t cc;
    void *doc = NULL;
    int rc;
    memset(err, 0, sizeof *err);
    memset(config, 0, sizeof *config);
    rc = svsdp_cfg_load_doc(&rd, &cc, CYAML_CFG_DEFAULT, &doc);
    if (rc == 0) {
        rc = svsdp_override_check_keys(&rd, overrides, n_overrides, NULL, 0);
    }
    for (size_t r = 0; rc == 0 && r < controller_kind.n_rules; ++r) {
        const svsdp_config_key_t *rule = &controller_table[r];
        const svsdp_cfg_quantity_t *q = svsdp_cfg_lookup(&controller_schema, doc, rule->key);
        const svsdp_config_override_t *o = svsdp_override_find(overrides, n_overrides, rule->key);
        svsdp_cfg_quantity_t replaced;
        double given[SVSDP_CFG_VALUES_MAX], v[SVSDP_CFG_VALUES_MAX];
        if (q == NULL) {
            rc = svsdp_cfg_fail(&rd, rule->key, "internal error: the controller schema has no such key");
        } else if (o != NULL && svsdp_override_quantity(&rd, o, q, rule, &replaced, given) != 0) {
            rc = -1;
        } else if (svsdp_cfg_check_quantity(&rd, rule->key, o != NULL ? &replaced : q, rule, v) != 0) {
            rc = -1;
        } else {
            svsdp_cfg_store(rule, config, v);
        }
    }
    svsdp_cfg_free_doc(&rd, &cc, doc);
    if (rc == 0) {
        rc = svsdp_config_fault_reactions(config, path, err);
    }
    if (rc != 0) {
        memset(config, 0, sizeof *config);
    }
    return rc;
}
