/*
 * config_reader.h - what every YAML document loader of the project is made
 * of (the plant, controller and scenario documents here, runtime.yaml in the
 * runtime): libcyaml loads a file against a static schema into a temporary
 * document of pointers, rejecting unknown keys, missing keys and values of
 * the wrong type; its log is captured (on the stack) and turned into our
 * message; then a table of rules checks every quantity {value, unit, status,
 * ref, note}: the unit exactly as written there, the value finite and in
 * range, the status, and stores it into the destination struct.
 *
 * A document's rules and its schema come from one X-macro list per section
 * (see plant_keys.h, controller_keys.h): a key is written once.
 *
 * Every message reads "FILE: KEY: what was found: expected what", e.g.
 *   configs/runtime.yaml: cycle.period: value 5 s: expected (0, 0.1] s
 * Relative paths are resolved against the folder of the YAML naming them.
 * Not for the cycle: loading allocates (libcyaml) and reads files.
 */
#ifndef SVSDP_HOSTED_CONFIG_READER_H
#define SVSDP_HOSTED_CONFIG_READER_H

#include <stddef.h>

#include <cyaml/cyaml.h>

#include "svsdp_hosted/config.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SVSDP_CFG_KEY_MAX 128
#define SVSDP_CFG_VALUES_MAX 16 /* longest table quantity */

/* A quantity as libcyaml loads it. */
typedef struct {
    double *value;          /* a number (NULL: not given) */
    double *values;         /* a list of numbers, table quantities only */
    unsigned values_count;
    char *unit, *status, *ref, *note;
} svsdp_cfg_quantity_t;

/* Everything inside a quantity is optional for libcyaml: the checks report
 * a missing value or unit with the key and the expected unit. */
extern const cyaml_schema_field_t svsdp_cfg_number_fields[];
extern const cyaml_schema_field_t svsdp_cfg_table_fields[];
extern const cyaml_strval_t svsdp_cfg_bool_strings[2];

/* Field helpers: the C member's name is the YAML key. */
#define SVSDP_CFG_NUMBER(flags, type, name) \
    CYAML_FIELD_MAPPING_PTR(#name, flags, type, name, svsdp_cfg_number_fields)
#define SVSDP_CFG_TABLE(flags, type, name) \
    CYAML_FIELD_MAPPING_PTR(#name, flags, type, name, svsdp_cfg_table_fields)
#define SVSDP_CFG_SECTION(flags, type, name, fields) CYAML_FIELD_MAPPING_PTR(#name, flags, type, name, fields)
#define SVSDP_CFG_TEXT(flags, type, name) CYAML_FIELD_STRING_PTR(#name, flags, type, name, 0, CYAML_UNLIMITED)
#define SVSDP_CFG_CHOICE(flags, type, name, strings) \
    CYAML_FIELD_ENUM(#name, (flags) | CYAML_FLAG_STRICT, type, name, strings, CYAML_ARRAY_LEN(strings))
/* libcyaml's own booleans take any word but "false"/"no"/"off"/"0" as true,
 * so booleans are an enum of the two YAML words. */
#define SVSDP_CFG_BOOLEAN(flags, type, name) \
    CYAML_FIELD_ENUM(#name, (flags) | CYAML_FLAG_STRICT, type, name, svsdp_cfg_bool_strings, 2)

/* One kind of YAML file: its schema and its rules. */
typedef struct {
    const cyaml_schema_value_t *schema;
    const svsdp_config_key_t *rules;
    size_t n_rules;
    int require_status; /* every quantity needs a valid status */
} svsdp_cfg_doc_kind_t;

/* The file being read and where its messages go. */
typedef struct {
    const svsdp_cfg_doc_kind_t *kind;
    const char *file;
    svsdp_config_error_t *err;
} svsdp_cfg_reader_t;

/* A piece of message text. */
typedef struct {
    char s[400];
} svsdp_cfg_text_t;

/* "5 s"; dimensionless ("1") values without the unit. */
svsdp_cfg_text_t svsdp_cfg_value_text(double v, const char *unit);
/* What a rule accepts, e.g. "(0, 0.1] s", "an integer in [0, 99]". */
svsdp_cfg_text_t svsdp_cfg_expected_range(const svsdp_config_key_t *r);

/* The message "FILE: KEY: <printf>" into rd->err (key may be NULL);
 * returns -1. */
int svsdp_cfg_fail(const svsdp_cfg_reader_t *rd, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* The rule of a key ("program[3].wait" matches "program[].wait"); 1 when
 * found. */
int svsdp_cfg_rule_for(const svsdp_cfg_doc_kind_t *kind, const char *key, svsdp_config_key_t *rule);

/* The loaded data at dotted key (every field on the way is a pointer
 * field); NULL when the schema has no such key or it is absent. */
const void *svsdp_cfg_lookup(const cyaml_schema_value_t *schema, const void *data, const char *key);

/* Check quantity q at key against rule; its rule->count values go to v. */
int svsdp_cfg_check_quantity(const svsdp_cfg_reader_t *rd, const char *key, const svsdp_cfg_quantity_t *q,
                             const svsdp_config_key_t *rule, double v[SVSDP_CFG_VALUES_MAX]);
/* Store checked values v by rule->store at base + rule->offset. */
void svsdp_cfg_store(const svsdp_config_key_t *rule, void *base, const double *v);
/* Check and store every quantity of the kind's rules that has a store. */
int svsdp_cfg_quantities(const svsdp_cfg_reader_t *rd, const void *doc, void *base);

/* Load rd->file with rd's schema into *doc; flags CYAML_CFG_* (e.g. to
 * ignore unknown keys). Free with svsdp_cfg_free_doc (also after a
 * failure). */
int svsdp_cfg_load_doc(const svsdp_cfg_reader_t *rd, cyaml_config_t *cc, unsigned flags, void **doc);
void svsdp_cfg_free_doc(const svsdp_cfg_reader_t *rd, const cyaml_config_t *cc, void *doc);

/* value (named by key in rd->file) resolved against rd->file's folder into
 * out[SVSDP_CONFIG_PATH_MAX]; it must be a readable regular file. An empty
 * value is allowed only when optional (out is then empty). */
int svsdp_cfg_resolve_path(const svsdp_cfg_reader_t *rd, const char *key, const char *value, int optional,
                           char *out);

#ifdef __cplusplus
}
#endif
#endif
