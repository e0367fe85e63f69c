/* The document reader (svsdp_hosted/config_reader.h). */
#include "svsdp_hosted/config_reader.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define QUANTITY_TEXT_FIELDS                                                                                 \
    CYAML_FIELD_STRING_PTR("unit", CYAML_FLAG_OPTIONAL, svsdp_cfg_quantity_t, unit, 0, CYAML_UNLIMITED),     \
    CYAML_FIELD_STRING_PTR("status", CYAML_FLAG_OPTIONAL, svsdp_cfg_quantity_t, status, 0, CYAML_UNLIMITED), \
    CYAML_FIELD_STRING_PTR("ref", CYAML_FLAG_OPTIONAL, svsdp_cfg_quantity_t, ref, 0, CYAML_UNLIMITED),       \
    CYAML_FIELD_STRING_PTR("note", CYAML_FLAG_OPTIONAL, svsdp_cfg_quantity_t, note, 0, CYAML_UNLIMITED)

const cyaml_schema_field_t svsdp_cfg_number_fields[] = {
    CYAML_FIELD_FLOAT_PTR("value", CYAML_FLAG_OPTIONAL, svsdp_cfg_quantity_t, value),
    QUANTITY_TEXT_FIELDS,
    CYAML_FIELD_END};

static const cyaml_schema_value_t number_schema = {CYAML_VALUE_FLOAT(CYAML_FLAG_DEFAULT, double)};

const cyaml_schema_field_t svsdp_cfg_table_fields[] = {
    CYAML_FIELD_SEQUENCE("value", CYAML_FLAG_POINTER | CYAML_FLAG_OPTIONAL, svsdp_cfg_quantity_t, values,
                         &number_schema, 0, CYAML_UNLIMITED),
    QUANTITY_TEXT_FIELDS,
    CYAML_FIELD_END};

const cyaml_strval_t svsdp_cfg_bool_strings[2] = {{"false", 0}, {"true", 1}};

static const char *const statuses[] = {"source", "derived", "inferred", "assumed", "design"};
#define STATUSES_TEXT "one of source, derived, inferred, assumed, design"

/* ------------------------------------------------------------------------
 * Messages
 * ---------------------------------------------------------------------- */

static svsdp_cfg_text_t text(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static svsdp_cfg_text_t text(const char *fmt, ...) {
    svsdp_cfg_text_t t;
    va_list args;
    va_start(args, fmt);
    vsnprintf(t.s, sizeof t.s, fmt, args);
    va_end(args);
    return t;
}

/* Appends to t (truncating). */
static void append(svsdp_cfg_text_t *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void append(svsdp_cfg_text_t *t, const char *fmt, ...) {
    size_t used = strlen(t->s);
    va_list args;
    va_start(args, fmt);
    vsnprintf(t->s + used, sizeof t->s - used, fmt, args);
    va_end(args);
}

/* "5 s"; dimensionless ("1") values without the unit. */
svsdp_cfg_text_t svsdp_cfg_value_text(double v, const char *unit) {
    return strcmp(unit, "1") == 0 ? text("%.10g", v) : text("%.10g %s", v, unit);
}

/* What a rule accepts, e.g. "(0, 0.1] s", "an integer in [0, 99]". */
svsdp_cfg_text_t svsdp_cfg_expected_range(const svsdp_config_key_t *r) {
    const char *unit = strcmp(r->unit, "1") == 0 ? "" : r->unit;
    const char *space = unit[0] != '\0' ? " " : "";
    svsdp_cfg_text_t t = text("%s", "");
    if (r->flags & SVSDP_KEY_ONE_OF) {
        append(&t, "one of");
        for (size_t i = 0; i < r->one_of_count; ++i) {
            append(&t, "%s %.10g", i ? "," : "", r->one_of[i]);
        }
        append(&t, "%s%s", space, unit);
        return t;
    }
    if (r->flags & SVSDP_KEY_INTEGER) {
        append(&t, "an integer in ");
    }
    append(&t, "%c%.10g, %.10g]%s%s", (r->flags & SVSDP_KEY_MIN_OPEN) ? '(' : '[', r->min, r->max, space, unit);
    return t;
}

/* The same after "value": "in (0, 0.1] s", "an integer in [0, 99]". */
static svsdp_cfg_text_t value_phrase(const svsdp_config_key_t *r) {
    return (r->flags & (SVSDP_KEY_INTEGER | SVSDP_KEY_ONE_OF)) ? svsdp_cfg_expected_range(r) : text("in %s", svsdp_cfg_expected_range(r).s);
}

/* "FILE: KEY: <message>" into the reader's err; returns -1. */
int svsdp_cfg_fail(const svsdp_cfg_reader_t *rd, const char *key, const char *fmt, ...) {
    svsdp_config_error_t *err = rd->err;
    va_list args;
    snprintf(err->file, sizeof err->file, "%s", rd->file);
    snprintf(err->key, sizeof err->key, "%s", key != NULL ? key : "");
    va_start(args, fmt);
    vsnprintf(err->reason, sizeof err->reason, fmt, args);
    va_end(args);
    if (key != NULL) {
        snprintf(err->text, sizeof err->text, "%s: %s: %s", err->file, err->key, err->reason);
    } else {
        snprintf(err->text, sizeof err->text, "%s: %s", err->file, err->reason);
    }
    return -1;
}

/* ------------------------------------------------------------------------
 * Finding keys: the schemas are the only description of the layout
 * ---------------------------------------------------------------------- */

static const cyaml_schema_field_t *find_field(const cyaml_schema_value_t *mapping, const char *key, size_t len) {
    if (mapping == NULL || mapping->type != CYAML_MAPPING) {
        return NULL;
    }
    for (const cyaml_schema_field_t *f = mapping->mapping.fields; f->key != NULL; ++f) {
        if (strlen(f->key) == len && strncmp(f->key, key, len) == 0) {
            return f;
        }
    }
    return NULL;
}

/* The loaded data at dotted key (every field on the way is a pointer
 * field); NULL when the schema has no such key or it is absent. */
const void *svsdp_cfg_lookup(const cyaml_schema_value_t *schema, const void *data, const char *key) {
    for (;;) {
        const size_t len = strcspn(key, ".");
        const cyaml_schema_field_t *f = find_field(schema, key, len);
        if (f == NULL || data == NULL || !(f->value.flags & CYAML_FLAG_POINTER)) {
            return NULL;
        }
        data = *(const void *const *)((const char *)data + f->data_offset);
        if (key[len] == '\0') {
            return data;
        }
        schema = &f->value;
        key += len + 1;
    }
}

/* The rule for a key ("program[3].wait" matches "program[].wait"). */
int svsdp_cfg_rule_for(const svsdp_cfg_doc_kind_t *kind, const char *key, svsdp_config_key_t *rule) {
    char general[SVSDP_CFG_KEY_MAX];
    size_t n = 0;
    for (const char *k = key; *k != '\0' && n + 1 < sizeof general; ++k) {
        general[n++] = *k;
        if (*k == '[') {
            k += strspn(k + 1, "0123456789");
        }
    }
    general[n] = '\0';
    for (size_t i = 0; i < kind->n_rules; ++i) {
        if (strcmp(kind->rules[i].key, general) == 0) {
            *rule = kind->rules[i];
            return 1;
        }
    }
    return 0;
}

/* ------------------------------------------------------------------------
 * Quantity checks
 * ---------------------------------------------------------------------- */

static int in_range(const svsdp_config_key_t *r, double v) {
    const int above_min = (r->flags & SVSDP_KEY_MIN_OPEN) ? v > r->min : v >= r->min;
    if (!(above_min && v <= r->max)) { /* also NaN */
        return 0;
    }
    if ((r->flags & SVSDP_KEY_INTEGER) && v != floor(v)) {
        return 0;
    }
    if (r->flags & SVSDP_KEY_ONE_OF) {
        for (size_t i = 0; i < r->one_of_count; ++i) {
            if (v == r->one_of[i]) {
                return 1;
            }
        }
        return 0;
    }
    return 1;
}

/* Check quantity q at key against rule; its rule->count values go to v. */
int svsdp_cfg_check_quantity(const svsdp_cfg_reader_t *rd, const char *key, const svsdp_cfg_quantity_t *q, const svsdp_config_key_t *rule,
                          double v[SVSDP_CFG_VALUES_MAX]) {
    const int table = rule->count > 1;
    const double *given = table ? q->values : q->value;
    const unsigned count = table ? q->values_count : 1;

    if (given == NULL) {
        return svsdp_cfg_fail(rd, key, "no value: expected {value: %s, unit: '%s'} with value %s",
                    table ? "[numbers]" : "number", rule->unit, value_phrase(rule).s);
    }
    svsdp_cfg_text_t shown = table ? text("%s", "[") : text("%.10g", given[0]); /* the number(s) only */
    for (unsigned i = 0; table && i < count; ++i) {
        append(&shown, "%s%.10g", i ? ", " : "", given[i]);
    }
    if (table) {
        append(&shown, "]");
    }
    if (q->unit == NULL) {
        return svsdp_cfg_fail(rd, key, "value %s without a unit: expected unit '%s'", shown.s, rule->unit);
    }
    if (strcmp(q->unit, rule->unit) != 0) {
        return svsdp_cfg_fail(rd, key, "value %s with unit '%s': expected unit '%s'", shown.s, q->unit, rule->unit);
    }
    if (strcmp(rule->unit, "1") != 0) {
        append(&shown, " %s", rule->unit);
    }
    if (q->status != NULL || rd->kind->require_status) {
        int known = 0;
        for (size_t i = 0; q->status != NULL && i < CYAML_ARRAY_LEN(statuses); ++i) {
            known |= strcmp(q->status, statuses[i]) == 0;
        }
        if (!known) {
            return q->status == NULL ? svsdp_cfg_fail(rd, key, "value %s without a status: expected status " STATUSES_TEXT,
                                            shown.s)
                                     : svsdp_cfg_fail(rd, key, "status '%s': expected " STATUSES_TEXT, q->status);
        }
    }
    if (count != rule->count) {
        return svsdp_cfg_fail(rd, key, "%u values %s: expected a list of %zu numbers in %s", count, shown.s, rule->count,
                    svsdp_cfg_expected_range(rule).s);
    }
    for (unsigned i = 0; i < count; ++i) {
        if (!in_range(rule, given[i])) {
            return table ? svsdp_cfg_fail(rd, key, "value %s: element %u is %.10g: expected %s", shown.s, i, given[i],
                                svsdp_cfg_expected_range(rule).s)
                         : svsdp_cfg_fail(rd, key, "value %s: expected %s", shown.s, svsdp_cfg_expected_range(rule).s);
        }
        v[i] = given[i];
    }
    return 0;
}

void svsdp_cfg_store(const svsdp_config_key_t *rule, void *base, const double *v) {
    char *at = (char *)base + rule->offset;
    switch (rule->store) {
    case SVSDP_STORE_DOUBLE:
        memcpy(at, v, rule->count * sizeof(double));
        break;
    case SVSDP_STORE_INT: {
        const int i = (int)v[0];
        memcpy(at, &i, sizeof i);
        break;
    }
    case SVSDP_STORE_REAL: {
        const svsdp_real r = (svsdp_real)v[0];
        memcpy(at, &r, sizeof r);
        break;
    }
    case SVSDP_STORE_NONE:
        break;
    }
}

/* Check and store every quantity of rules (those with a store). */
int svsdp_cfg_quantities(const svsdp_cfg_reader_t *rd, const void *doc, void *base) {
    const svsdp_config_key_t *rules = rd->kind->rules;
    const size_t n = rd->kind->n_rules;
    for (size_t i = 0; i < n; ++i) {
        const svsdp_cfg_quantity_t *q;
        double v[SVSDP_CFG_VALUES_MAX];
        if (rules[i].store == SVSDP_STORE_NONE) {
            continue;
        }
        q = svsdp_cfg_lookup(rd->kind->schema, doc, rules[i].key);
        if (q == NULL) { /* the schema requires every key: a schema/table mismatch */
            return svsdp_cfg_fail(rd, rules[i].key, "internal error: the document's schema has no such key");
        }
        if (svsdp_cfg_check_quantity(rd, rules[i].key, q, &rules[i], v) != 0) {
            return -1;
        }
        svsdp_cfg_store(&rules[i], base, v);
    }
    return 0;
}

/* ------------------------------------------------------------------------
 * Loading a file: libcyaml with its log captured into the message
 * ---------------------------------------------------------------------- */

#define CAPTURE_FRAMES 16

/* libcyaml's error log: the first message and the backtrace (innermost
 * first), e.g. "Load: Invalid ENUM value: jump" then
 * "  in mapping field 'request' (line: 4, column: 15)",
 * "  in sequence entry '2' (line: 4, column: 5)". */
typedef struct {
    char field[64]; /* "in mapping field 'NAME'", or "" */
    long entry;     /* "in sequence entry 'N'" (counted from 1), or 0 */
    unsigned line, column;
} cyaml_frame_t;

typedef struct {
    char message[256];
    cyaml_frame_t frame[CAPTURE_FRAMES];
    int frames;
} cyaml_capture_t;

static void capture_log(cyaml_log_t level, void *ctx, const char *fmt, va_list args) {
    cyaml_capture_t *c = ctx;
    char line[512];
    const char *s = line;
    (void)level;
    vsnprintf(line, sizeof line, fmt, args);
    line[strcspn(line, "\n")] = '\0';
    if (strncmp(s, "Load: ", 6) == 0) {
        s += 6;
    }
    if (strncmp(s, "  in ", 5) == 0) {
        if (c->frames < CAPTURE_FRAMES) {
            cyaml_frame_t *f = &c->frame[c->frames++];
            memset(f, 0, sizeof *f);
            if (sscanf(s, "  in mapping field '%63[^']' (line: %u, column: %u)", f->field, &f->line,
                       &f->column) < 1 &&
                sscanf(s, "  in sequence entry '%ld' (line: %u, column: %u)", &f->entry, &f->line, &f->column) < 1) {
                /* "  in mapping (...)": no name */
                f->field[0] = '\0';
                f->entry = 0;
                f->line = 0;
            }
        }
    } else if (strncmp(s, "Backtrace:", 10) != 0 && c->message[0] == '\0') {
        snprintf(c->message, sizeof c->message, "%.*s", (int)sizeof c->message - 1, s);
    }
}

/* "keys a, b, c" of a mapping schema. */
static svsdp_cfg_text_t keys_of(const cyaml_schema_value_t *mapping) {
    svsdp_cfg_text_t t = text("keys ");
    if (mapping == NULL || mapping->type != CYAML_MAPPING) {
        return text("a key of the schema");
    }
    for (const cyaml_schema_field_t *f = mapping->mapping.fields; f->key != NULL; ++f) {
        append(&t, "%s%s", f == mapping->mapping.fields ? "" : ", ", f->key);
    }
    return t;
}

/* A description of what the schema expects at key (node: its schema). */
static svsdp_cfg_text_t describe(const svsdp_cfg_doc_kind_t *kind, const char *key, const cyaml_schema_value_t *node) {
    svsdp_config_key_t rule;
    const char *leaf = strrchr(key, '.');
    if (svsdp_cfg_rule_for(kind, key, &rule)) {
        return text("a quantity {value, unit: '%s'} with value %s", rule.unit, value_phrase(&rule).s);
    }
    if (leaf != NULL) {
        char parent[SVSDP_CFG_KEY_MAX];
        snprintf(parent, sizeof parent, "%.*s", (int)(leaf - key), key);
        if (svsdp_cfg_rule_for(kind, parent, &rule)) {
            if (strcmp(leaf, ".value") == 0) {
                return rule.count > 1 ? text("a list of %zu numbers in %s", rule.count, svsdp_cfg_expected_range(&rule).s)
                                      : text("a number %s", value_phrase(&rule).s);
            }
            if (strcmp(leaf, ".unit") == 0) {
                return text("the unit '%s'", rule.unit);
            }
        }
    }
    if (node == NULL) {
        return text("what the schema allows");
    }
    switch (node->type) {
    case CYAML_MAPPING:
        return text("a mapping with %s", keys_of(node).s);
    case CYAML_ENUM: {
        svsdp_cfg_text_t t = text("one of ");
        for (uint32_t i = 0; i < node->enumeration.count; ++i) {
            append(&t, "%s%s", i ? ", " : "", node->enumeration.strings[i].str);
        }
        return t;
    }
    case CYAML_SEQUENCE:
        return node->sequence.entry->type == CYAML_MAPPING ? text("a list of mappings with %s", keys_of(node->sequence.entry).s)
                                                           : text("a list");
    case CYAML_FLOAT:
        return text("a number");
    case CYAML_STRING:
        return text("a string");
    default:
        return text("what the schema allows");
    }
}

static const char *event_name(const char *event) {
    if (strncmp(event, "SEQUENCE", 8) == 0) return "a list";
    if (strncmp(event, "MAPPING", 7) == 0) return "a mapping";
    if (strncmp(event, "SCALAR", 6) == 0) return "a single value";
    if (strncmp(event, "ALIAS", 5) == 0) return "an alias";
    return event;
}

/* Turn libcyaml's error (code e, log c) into our message. */
static int cyaml_failure(const svsdp_cfg_reader_t *rd, cyaml_err_t e, const cyaml_capture_t *c) {
    static const char unexpected[] = "Unexpected key: ";
    static const char missing[] = "Missing required mapping field: ";
    static const char invalid[] = "Invalid ";
    static const char expecting[] = "Expecting ";
    static const char twice[] = "Mapping field already seen: ";
    const char *m = c->message;
    const int is_missing = strncmp(m, missing, sizeof missing - 1) == 0;
    const cyaml_schema_value_t *node = rd->kind->schema;
    char key[SVSDP_CFG_KEY_MAX] = "";
    svsdp_cfg_text_t where = text("%s", "");
    int first = c->frames - 1, last = 0;

    if (m[0] == '\0') { /* nothing logged: e.g. the file could not be opened */
        return e == CYAML_ERR_FILE_OPEN ? svsdp_cfg_fail(rd, NULL, "cannot open: %s", strerror(errno))
                                        : svsdp_cfg_fail(rd, NULL, "cannot load: %s", cyaml_strerror(e));
    }
    /* For a missing field libcyaml's innermost frame is a sibling, not a parent. */
    if (is_missing && c->frames > 0 && c->frame[0].field[0] != '\0') {
        last = 1;
    }
    for (int i = first; i >= last; --i) {
        size_t used = strlen(key);
        if (c->frame[i].field[0] != '\0') {
            const cyaml_schema_field_t *f = find_field(node, c->frame[i].field, strlen(c->frame[i].field));
            snprintf(key + used, sizeof key - used, "%s%s", used ? "." : "", c->frame[i].field);
            node = f != NULL ? &f->value : NULL;
        } else if (c->frame[i].entry > 0) {
            snprintf(key + used, sizeof key - used, "[%ld]", c->frame[i].entry - 1);
            node = node != NULL && node->type == CYAML_SEQUENCE ? node->sequence.entry : NULL;
        }
    }
    if (c->frames > 0 && c->frame[0].line > 0 && !is_missing) {
        where = text(" (line %u, column %u)", c->frame[0].line, c->frame[0].column);
    }

    if (strncmp(m, unexpected, sizeof unexpected - 1) == 0 || is_missing) {
        const char *name = m + (is_missing ? sizeof missing : sizeof unexpected) - 1;
        size_t used = strlen(key);
        snprintf(key + used, sizeof key - used, "%s%.100s", used ? "." : "", name);
        if (!is_missing) {
            return svsdp_cfg_fail(rd, key, "unknown key '%s': expected %s", name, keys_of(node).s);
        }
        const cyaml_schema_field_t *f = find_field(node, name, strlen(name));
        return svsdp_cfg_fail(rd, key, "missing: expected %s", describe(rd->kind, key, f != NULL ? &f->value : NULL).s);
    }
    if (key[0] == '\0') {
        snprintf(key, sizeof key, "(top level)");
    }
    if (strncmp(m, invalid, sizeof invalid - 1) == 0 && strstr(m, " value: ") != NULL) {
        return svsdp_cfg_fail(rd, key, "value '%s'%s: expected %s", strstr(m, " value: ") + 8, where.s,
                    describe(rd->kind, key, node).s);
    }
    if (strncmp(m, expecting, sizeof expecting - 1) == 0 && strstr(m, "got event: ") != NULL) {
        return svsdp_cfg_fail(rd, key, "%s given%s: expected %s", event_name(strstr(m, "got event: ") + 11), where.s,
                    describe(rd->kind, key, node).s);
    }
    if (strncmp(m, twice, sizeof twice - 1) == 0) {
        return svsdp_cfg_fail(rd, key, "given twice%s: expected each key once", where.s);
    }
    if (strncmp(m, "libyaml: ", 9) == 0) {
        return svsdp_cfg_fail(rd, key, "not valid YAML%s: %s", where.s, m + 9);
    }
    return svsdp_cfg_fail(rd, key, "%s%s", m, where.s);
}

/* Load rd->file with rd's schema into *doc (free with svsdp_cfg_free_doc). */
int svsdp_cfg_load_doc(const svsdp_cfg_reader_t *rd, cyaml_config_t *cc, unsigned flags, void **doc) {
    cyaml_capture_t capture_storage, *capture = &capture_storage;
    struct stat st;
    cyaml_err_t e;
    memset(capture, 0, sizeof *capture);
    cc->log_fn = capture_log;
    cc->log_ctx = capture;
    cc->mem_fn = cyaml_mem;
    cc->mem_ctx = NULL;
    cc->log_level = CYAML_LOG_ERROR;
    cc->flags = (cyaml_cfg_flags_t)flags;
    *doc = NULL;
    if (stat(rd->file, &st) != 0) {
        return svsdp_cfg_fail(rd, NULL, "cannot open (%s): expected a readable YAML file", strerror(errno));
    }
    if (!S_ISREG(st.st_mode)) {
        return svsdp_cfg_fail(rd, NULL, "not a regular file: expected a YAML file");
    }
    e = cyaml_load_file(rd->file, cc, rd->kind->schema, (cyaml_data_t **)doc, NULL);
    if (e != CYAML_OK) {
        return cyaml_failure(rd, e, capture);
    }
    if (*doc == NULL) {
        return svsdp_cfg_fail(rd, NULL, "empty document: expected %s", describe(rd->kind, "", rd->kind->schema).s);
    }
    return 0;
}

void svsdp_cfg_free_doc(const svsdp_cfg_reader_t *rd, const cyaml_config_t *cc, void *doc) {
    if (doc != NULL) {
        cyaml_free(cc, rd->kind->schema, doc, 0);
    }
}

/* ------------------------------------------------------------------------
 * Paths
 * ---------------------------------------------------------------------- */

/* value (named by key in rd->file) resolved against rd->file's folder into
 * out; it must be a readable regular file. An empty value is allowed only
 * when optional (out is then empty). */
int svsdp_cfg_resolve_path(const svsdp_cfg_reader_t *rd, const char *key, const char *value, int optional,
                        char *out) {
    const char *slash = strrchr(rd->file, '/');
    const int dir_len = (value[0] == '/' || slash == NULL) ? 0 : (int)(slash - rd->file + 1);
    struct stat st;
    out[0] = '\0';
    if (value[0] == '\0') {
        return optional ? 0 : svsdp_cfg_fail(rd, key, "value '': expected a file name (relative to this file's folder)");
    }
    if (snprintf(out, SVSDP_CONFIG_PATH_MAX, "%.*s%s", dir_len, rd->file, value) >= SVSDP_CONFIG_PATH_MAX) {
        return svsdp_cfg_fail(rd, key, "value '%s': expected a path of less than %d characters once resolved", value,
                    SVSDP_CONFIG_PATH_MAX);
    }
    if (stat(out, &st) != 0 || access(out, R_OK) != 0) {
        return svsdp_cfg_fail(rd, key, "value '%s' (%s: %s): expected a readable file%s", value, out, strerror(errno),
                    optional ? " or '' for none" : "");
    }
    if (!S_ISREG(st.st_mode)) {
        return svsdp_cfg_fail(rd, key, "value '%s' (%s: not a regular file): expected a readable file%s", value, out,
                    optional ? " or '' for none" : "");
    }
    return 0;
}
