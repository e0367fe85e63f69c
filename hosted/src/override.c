/* --set overrides (override.h). */
#include "override.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const svsdp_config_override_t *svsdp_override_find(const svsdp_config_override_t *overrides, size_t n,
                                                   const char *key) {
    const svsdp_config_override_t *found = NULL;
    for (size_t i = 0; overrides != NULL && i < n; ++i) {
        if (overrides[i].key != NULL && strcmp(overrides[i].key, key) == 0) {
            found = &overrides[i];
        }
    }
    return found;
}

int svsdp_override_check_keys(const svsdp_cfg_reader_t *rd, const svsdp_config_override_t *overrides, size_t n,
                              const char *const *words, size_t n_words) {
    for (size_t i = 0; overrides != NULL && i < n; ++i) {
        const char *key = overrides[i].key != NULL ? overrides[i].key : "";
        int known = 0;
        if (overrides[i].value == NULL) {
            return svsdp_cfg_fail(rd, key, "--set without a value: expected KEY=VALUE");
        }
        for (size_t r = 0; !known && r < rd->kind->n_rules; ++r) {
            known = rd->kind->rules[r].store != SVSDP_STORE_NONE && strcmp(rd->kind->rules[r].key, key) == 0;
        }
        for (size_t w = 0; !known && w < n_words; ++w) {
            known = strcmp(words[w], key) == 0;
        }
        if (!known) {
            return svsdp_cfg_fail(rd, key, "--set: no such key in this file: expected the dotted key of one of "
                                           "its values, e.g. %s",
                                  rd->kind->n_rules > 0 ? rd->kind->rules[0].key : "section.key");
        }
    }
    return 0;
}

/* One number of text at *s (advanced past it); 0 when there is none. */
static int number_at(const char **s, double *v) {
    char *end;
    while (isspace((unsigned char)**s)) {
        ++*s;
    }
    *v = strtod(*s, &end);
    if (end == *s) {
        return 0;
    }
    *s = end;
    while (isspace((unsigned char)**s)) {
        ++*s;
    }
    return 1;
}

int svsdp_override_quantity(const svsdp_cfg_reader_t *rd, const svsdp_config_override_t *o,
                            const svsdp_cfg_quantity_t *q, const svsdp_config_key_t *rule,
                            svsdp_cfg_quantity_t *replaced, double given[SVSDP_CFG_VALUES_MAX]) {
    const char *s = o->value;
    unsigned count = 0;
    *replaced = *q;
    while (isspace((unsigned char)*s)) {
        ++s;
    }
    if (*s == '[') {
        ++s;
        while (count < SVSDP_CFG_VALUES_MAX && number_at(&s, &given[count])) {
            ++count;
            if (*s != ',') {
                break;
            }
            ++s;
        }
        if (*s != ']' || s[1 + strspn(s + 1, " \t")] != '\0') {
            return svsdp_cfg_fail(rd, o->key, "--set value '%s': expected a list of numbers [a, b, ...] in %s",
                                  o->value, svsdp_cfg_expected_range(rule).s);
        }
        replaced->value = NULL;
        replaced->values = given;
        replaced->values_count = count;
        return 0;
    }
    if (!number_at(&s, &given[0]) || *s != '\0') {
        return svsdp_cfg_fail(rd, o->key, "--set value '%s': expected a number in %s", o->value,
                              svsdp_cfg_expected_range(rule).s);
    }
    replaced->value = given;
    replaced->values = rule->count > 1 ? given : NULL; /* a table given one number: counted as 1 value */
    replaced->values_count = 1;
    return 0;
}

int svsdp_override_choice(const svsdp_cfg_reader_t *rd, const svsdp_config_override_t *o,
                          const cyaml_strval_t *strings, size_t n, int *value) {
    svsdp_cfg_text_t words = {""};
    for (size_t i = 0; i < n; ++i) {
        if (strcmp(strings[i].str, o->value) == 0) {
            *value = (int)strings[i].val;
            return 0;
        }
        snprintf(words.s + strlen(words.s), sizeof words.s - strlen(words.s), "%s%s", i ? ", " : "",
                 strings[i].str);
    }
    return svsdp_cfg_fail(rd, o->key, "--set value '%s': expected one of %s", o->value, words.s);
}
