/*
 * config_key.h - one row of a configuration document's table: a quantity's
 * dotted key, unit, range and where its checked value is stored.
 */
#ifndef SVSDP_HOSTED_CONFIG_KEY_H
#define SVSDP_HOSTED_CONFIG_KEY_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Flags of a key. */
enum {
    SVSDP_KEY_MIN_OPEN = 1, /* min itself is not allowed */
    SVSDP_KEY_INTEGER = 2,  /* a whole number */
    SVSDP_KEY_ONE_OF = 4    /* one of the values one_of[0 .. one_of_count) */
};

/* How a checked value is stored. */
enum {
    SVSDP_STORE_NONE = 0, /* checked, stored by the loader itself */
    SVSDP_STORE_DOUBLE,   /* double[count] at offset */
    SVSDP_STORE_INT,      /* int at offset (SVSDP_KEY_INTEGER) */
    SVSDP_STORE_REAL      /* svsdp_real at offset */
};

/* One quantity of a document. */
typedef struct {
    const char *key;     /* dotted YAML key; "program[]." applies to every step */
    const char *unit;    /* exactly as written in the YAML */
    double min, max;     /* inclusive range (see SVSDP_KEY_MIN_OPEN) */
    unsigned flags;      /* SVSDP_KEY_* */
    unsigned store;      /* SVSDP_STORE_* */
    size_t offset;       /* into the document's destination struct */
    size_t count;        /* 1, or the length of a table quantity */
    const double *one_of; /* SVSDP_KEY_ONE_OF: the allowed values */
    size_t one_of_count;
} svsdp_config_key_t;

#ifdef __cplusplus
}
#endif
#endif
