/*
 * svsdp_config_load_plant: configs/plant.yaml with its include: fragments
 * and --set overrides (svsdp_hosted/config.h). The schema follows from
 * plant_keys.h, the checks from the plant's table (plant_params.c).
 */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "override.h"
#include "plant_keys.h"
#include "svsdp_hosted/config.h"
#include "svsdp_hosted/config_reader.h"

#define PLANT_FILES_MAX 16 /* the file and every fragment it includes */

/* One struct per section; load_hold also has the concept (a word). */
#define MEMBER(section, key, unit, lo, hi, field, count, kind) svsdp_cfg_quantity_t *key;
#define SECTION_STRUCT(section, list) \
    typedef struct { list(MEMBER) EXTRA_MEMBERS_##section } section##_doc_t;
#define EXTRA_MEMBERS_cylinder
#define EXTRA_MEMBERS_mechanics
#define EXTRA_MEMBERS_fluid
#define EXTRA_MEMBERS_pumps
#define EXTRA_MEMBERS_check_valves
#define EXTRA_MEMBERS_relief_valves
#define EXTRA_MEMBERS_valve
#define EXTRA_MEMBERS_drive
#define EXTRA_MEMBERS_load_hold int *concept;
#define EXTRA_MEMBERS_contact
#define EXTRA_MEMBERS_integration
PLANT_SECTIONS(SECTION_STRUCT)

static const cyaml_strval_t concept_strings[] = {
    {"none", SVSDP_PLANT_HOLD_NONE}, {"pocv", SVSDP_PLANT_HOLD_POCV}, {"pvlh", SVSDP_PLANT_HOLD_PVLH}};

const char *svsdp_config_hold_concept_name(int concept) {
    for (size_t i = 0; i < CYAML_ARRAY_LEN(concept_strings); ++i) {
        if (concept_strings[i].val == concept) {
            return concept_strings[i].str;
        }
    }
    return NULL;
}

/* Two schemas: the file itself (every key required) and a fragment (every
 * key optional, the same keys). */
#define FIELD_NUMBER(flags, type, key) SVSDP_CFG_NUMBER(flags, type, key)
#define FIELD_TABLE(flags, type, key) SVSDP_CFG_TABLE(flags, type, key)
#define FIELD_REQUIRED(section, key, unit, lo, hi, field, count, kind) \
    FIELD_##kind(CYAML_FLAG_DEFAULT, section##_doc_t, key),
#define FIELD_OPTIONAL(section, key, unit, lo, hi, field, count, kind) \
    FIELD_##kind(CYAML_FLAG_OPTIONAL, section##_doc_t, key),
#define CONCEPT_FIELD(flags) \
    CYAML_FIELD_ENUM_PTR("concept", (flags) | CYAML_FLAG_STRICT, load_hold_doc_t, concept, concept_strings, \
                         CYAML_ARRAY_LEN(concept_strings)),
#define EXTRA_FIELDS_cylinder(flags)
#define EXTRA_FIELDS_mechanics(flags)
#define EXTRA_FIELDS_fluid(flags)
#define EXTRA_FIELDS_pumps(flags)
#define EXTRA_FIELDS_check_valves(flags)
#define EXTRA_FIELDS_relief_valves(flags)
#define EXTRA_FIELDS_valve(flags)
#define EXTRA_FIELDS_drive(flags)
#define EXTRA_FIELDS_load_hold(flags) CONCEPT_FIELD(flags)
#define EXTRA_FIELDS_contact(flags)
#define EXTRA_FIELDS_integration(flags)
#define SECTION_FIELDS(section, list)                                                                            \
    static const cyaml_schema_field_t section##_required[] = {EXTRA_FIELDS_##section(CYAML_FLAG_DEFAULT)         \
                                                                  list(FIELD_REQUIRED) CYAML_FIELD_END};         \
    static const cyaml_schema_field_t section##_optional[] = {EXTRA_FIELDS_##section(CYAML_FLAG_OPTIONAL)        \
                                                                  list(FIELD_OPTIONAL) CYAML_FIELD_END};
PLANT_SECTIONS(SECTION_FIELDS)

#define TOP_MEMBER(section, list) section##_doc_t *section;
typedef struct {
    PLANT_SECTIONS(TOP_MEMBER)
    char **include;
    unsigned include_count;
} plant_doc_t;

static const cyaml_schema_value_t include_entry = {CYAML_VALUE_STRING(CYAML_FLAG_POINTER, char, 1, PATH_MAX)};

#define TOP_REQUIRED(section, list) \
    SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, plant_doc_t, section, section##_required),
#define TOP_OPTIONAL(section, list) \
    SVSDP_CFG_SECTION(CYAML_FLAG_OPTIONAL, plant_doc_t, section, section##_optional),
#define INCLUDE_FIELD                                                                                          \
    CYAML_FIELD_SEQUENCE("include", CYAML_FLAG_POINTER | CYAML_FLAG_OPTIONAL, plant_doc_t, include,            \
                         &include_entry, 0, PLANT_FILES_MAX)

static const cyaml_schema_field_t plant_required_fields[] = {INCLUDE_FIELD, PLANT_SECTIONS(TOP_REQUIRED)
                                                                 CYAML_FIELD_END};
static const cyaml_schema_field_t plant_optional_fields[] = {INCLUDE_FIELD, PLANT_SECTIONS(TOP_OPTIONAL)
                                                                 CYAML_FIELD_END};
static const cyaml_schema_value_t plant_schema = {
    CYAML_VALUE_MAPPING(CYAML_FLAG_POINTER, plant_doc_t, plant_required_fields)};
static const cyaml_schema_value_t fragment_schema = {
    CYAML_VALUE_MAPPING(CYAML_FLAG_POINTER, plant_doc_t, plant_optional_fields)};

/* The loaded files, in the order their values apply (later ones win). */
typedef struct {
    char path[PLANT_FILES_MAX][SVSDP_CONFIG_PATH_MAX];
    char real[PLANT_FILES_MAX][PATH_MAX];
    plant_doc_t *doc[PLANT_FILES_MAX];
    svsdp_cfg_doc_kind_t kind[PLANT_FILES_MAX];
    int count;
    cyaml_config_t cc;
} plant_files_t;

static svsdp_cfg_doc_kind_t plant_kind(int fragment) {
    size_t n;
    const svsdp_config_key_t *rules = svsdp_plant_params_table(&n);
    const svsdp_cfg_doc_kind_t kind = {fragment ? &fragment_schema : &plant_schema, rules, n, 1};
    return kind;
}

/* Load path and, depth first, the fragments it includes. chain: the files
 * including this one (a cycle check), depth entries. */
static int load_files(plant_files_t *files, const char *path, int fragment, const int *chain, int depth,
                      svsdp_config_error_t *err) {
    const int i = files->count;
    svsdp_cfg_reader_t rd;
    int chain_here[PLANT_FILES_MAX];
    if (i >= PLANT_FILES_MAX) {
        const svsdp_cfg_doc_kind_t kind = plant_kind(1);
        const svsdp_cfg_reader_t at = {&kind, path, err};
        return svsdp_cfg_fail(&at, "include", "more than %d files: expected at most %d fragments in all",
                              PLANT_FILES_MAX - 1, PLANT_FILES_MAX - 1);
    }
    snprintf(files->path[i], sizeof files->path[i], "%s", path);
    files->kind[i] = plant_kind(fragment);
    files->doc[i] = NULL;
    files->count++;
    rd.kind = &files->kind[i];
    rd.file = files->path[i];
    rd.err = err;
    if (svsdp_cfg_load_doc(&rd, &files->cc, CYAML_CFG_DEFAULT, (void **)&files->doc[i]) != 0) {
        return -1;
    }
    if (realpath(path, files->real[i]) == NULL) {
        snprintf(files->real[i], sizeof files->real[i], "%s", path);
    }
    for (int k = 0; k < depth; ++k) {
        chain_here[k] = chain[k];
    }
    chain_here[depth] = i;
    for (unsigned k = 0; k < files->doc[i]->include_count; ++k) {
        char fragment_path[SVSDP_CONFIG_PATH_MAX], real[PATH_MAX];
        char key[SVSDP_CFG_KEY_MAX];
        snprintf(key, sizeof key, "include[%u]", k);
        if (svsdp_cfg_resolve_path(&rd, key, files->doc[i]->include[k], 0, fragment_path) != 0) {
            return -1;
        }
        for (int c = 0; c <= depth && realpath(fragment_path, real) != NULL; ++c) {
            if (strcmp(files->real[chain_here[c]], real) == 0) {
                return svsdp_cfg_fail(&rd, key, "value '%s': include cycle (%s includes itself through this "
                                      "file): expected fragments that do not include their includers",
                                      files->doc[i]->include[k], real);
            }
        }
        if (load_files(files, fragment_path, 1, chain_here, depth + 1, err) != 0) {
            return -1;
        }
    }
    return 0;
}

static void free_files(plant_files_t *files) {
    for (int i = 0; i < files->count; ++i) {
        const svsdp_cfg_reader_t rd = {&files->kind[i], files->path[i], NULL};
        svsdp_cfg_free_doc(&rd, &files->cc, files->doc[i]);
    }
}

/* The quantity of key that applies (the last file giving it) and the
 * index of that file; the root file gives every key. */
static const svsdp_cfg_quantity_t *winning(const plant_files_t *files, const char *key, int *at) {
    for (int i = files->count - 1; i >= 0; --i) {
        const svsdp_cfg_quantity_t *q = svsdp_cfg_lookup(files->kind[i].schema, files->doc[i], key);
        if (q != NULL) {
            *at = i;
            return q;
        }
    }
    *at = 0;
    return NULL;
}

static int store_all(const plant_files_t *files, const svsdp_config_override_t *overrides, size_t n_overrides,
                     svsdp_plant_params_t *params, svsdp_config_error_t *err) {
    size_t n;
    const svsdp_config_key_t *rules = svsdp_plant_params_table(&n);
    for (size_t r = 0; r < n; ++r) {
        int at;
        const svsdp_cfg_quantity_t *q = winning(files, rules[r].key, &at);
        const svsdp_cfg_reader_t rd = {&files->kind[at], files->path[at], err};
        svsdp_cfg_quantity_t replaced;
        double given[SVSDP_CFG_VALUES_MAX], v[SVSDP_CFG_VALUES_MAX];
        const svsdp_config_override_t *o = svsdp_override_find(overrides, n_overrides, rules[r].key);
        if (q == NULL) {
            return svsdp_cfg_fail(&rd, rules[r].key, "internal error: the plant schema has no such key");
        }
        if (o != NULL) {
            if (svsdp_override_quantity(&rd, o, q, &rules[r], &replaced, given) != 0) {
                return -1;
            }
            q = &replaced;
        }
        if (svsdp_cfg_check_quantity(&rd, rules[r].key, q, &rules[r], v) != 0) {
            return -1;
        }
        svsdp_cfg_store(&rules[r], params, v);
    }
    params->load_hold_concept = SVSDP_PLANT_HOLD_NONE;
    for (int i = 0; i < files->count; ++i) {
        if (files->doc[i]->load_hold != NULL && files->doc[i]->load_hold->concept != NULL) {
            params->load_hold_concept = *files->doc[i]->load_hold->concept;
        }
    }
    const svsdp_config_override_t *o = svsdp_override_find(overrides, n_overrides, "load_hold.concept");
    if (o != NULL) {
        const svsdp_cfg_reader_t rd = {&files->kind[0], files->path[0], err};
        if (svsdp_override_choice(&rd, o, concept_strings, CYAML_ARRAY_LEN(concept_strings),
                                  &params->load_hold_concept) != 0) {
            return -1;
        }
    }
    return 0;
}

int svsdp_config_load_plant(const char *path, const svsdp_config_override_t *overrides, size_t n_overrides,
                            svsdp_plant_params_t *params, svsdp_config_error_t *err) {
    static const char *const words[] = {"load_hold.concept"};
    plant_files_t *files;
    int rc;
    memset(err, 0, sizeof *err);
    memset(params, 0, sizeof *params);
    files = calloc(1, sizeof *files);
    if (files == NULL) {
        const svsdp_cfg_doc_kind_t kind = plant_kind(0);
        const svsdp_cfg_reader_t rd = {&kind, path, err};
        return svsdp_cfg_fail(&rd, NULL, "out of memory");
    }
    rc = load_files(files, path, 0, NULL, 0, err);
    if (rc == 0) {
        const svsdp_cfg_reader_t rd = {&files->kind[0], path, err};
        rc = svsdp_override_check_keys(&rd, overrides, n_overrides, words, 1);
    }
    if (rc == 0) {
        rc = store_all(files, overrides, n_overrides, params, err);
    }
    free_files(files);
    free(files);
    if (rc == 0) {
        char msg[sizeof err->reason];
        if (svsdp_plant_params_check(params, msg, sizeof msg) != 0) {
            const svsdp_cfg_doc_kind_t kind = plant_kind(0);
            const svsdp_cfg_reader_t rd = {&kind, path, err};
            rc = svsdp_cfg_fail(&rd, NULL, "%s", msg);
        }
    }
    if (rc != 0) {
        memset(params, 0, sizeof *params);
    }
    return rc;
}
