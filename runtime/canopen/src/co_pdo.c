/* co_pdo.c - PDO mapping: pack and unpack a PDO's data, LSB first. */
#include <string.h>

#include "co/co.h"

int co_pdo_check(const co_pdo_map_t *map)
{
    if (map == NULL || (map->entries == NULL && map->count > 0u))
        return CO_ERR_ARG;
    unsigned total_bits = 0u;
    for (size_t i = 0; i < map->count; i++) {
        unsigned b = map->entries[i].bits;
        if (b == 0u || b > 64u)
            return CO_ERR_PDO_OVERFLOW;
        total_bits += b;
        if (total_bits > 64u)
            return CO_ERR_PDO_OVERFLOW;
    }
    return (int)((total_bits + 7u) / 8u);
}

/* The value of an entry, read from its storage (by width). */
static uint64_t load(const co_pdo_entry_t *e, const void *values)
{
    const unsigned char *p = (const unsigned char *)values + e->offset;
    if (e->bits <= 8u) {
        uint8_t v;
        memcpy(&v, p, sizeof v);
        return v;
    }
    if (e->bits <= 16u) {
        uint16_t v;
        memcpy(&v, p, sizeof v);
        return v;
    }
    if (e->bits <= 32u) {
        uint32_t v;
        memcpy(&v, p, sizeof v);
        return v;
    }
    uint64_t v;
    memcpy(&v, p, sizeof v);
    return v;
}

static void store(const co_pdo_entry_t *e, void *values, uint64_t v)
{
    unsigned char *p = (unsigned char *)values + e->offset;
    if (e->is_signed && e->bits < 64u && (v >> (e->bits - 1u)) & 1u)
        v |= ~(uint64_t)0 << e->bits;  /* sign-extend */
    if (e->bits <= 8u) {
        uint8_t w = (uint8_t)v;
        memcpy(p, &w, sizeof w);
    } else if (e->bits <= 16u) {
        uint16_t w = (uint16_t)v;
        memcpy(p, &w, sizeof w);
    } else if (e->bits <= 32u) {
        uint32_t w = (uint32_t)v;
        memcpy(p, &w, sizeof w);
    } else {
        memcpy(p, &v, sizeof v);
    }
}

int co_pdo_pack(const co_pdo_map_t *map, const void *values, co_frame_t *out)
{
    if (values == NULL || out == NULL)
        return CO_ERR_ARG;
    int len = co_pdo_check(map);
    if (len < 0)
        return len;
    uint64_t word = 0u;
    unsigned pos = 0u;
    for (size_t i = 0; i < map->count; i++) {
        const co_pdo_entry_t *e = &map->entries[i];
        uint64_t v = load(e, values);
        if (e->bits < 64u)
            v &= ((uint64_t)1 << e->bits) - 1u;
        word |= v << pos;  /* pos + bits <= 64, pos < 64 while bits > 0 */
        pos += e->bits;
    }
    memset(out->data, 0, sizeof out->data);
    for (int i = 0; i < len; i++)
        out->data[i] = (uint8_t)(word >> (8 * i));
    out->len = (uint8_t)len;
    return len;
}

int co_pdo_unpack(const co_pdo_map_t *map, const co_frame_t *f, void *values)
{
    if (f == NULL || values == NULL)
        return CO_ERR_ARG;
    int len = co_pdo_check(map);
    if (len < 0)
        return len;
    if (f->len < (unsigned)len)
        return CO_ERR_PDO_LENGTH;
    uint64_t word = 0u;
    for (int i = 0; i < len; i++)
        word |= (uint64_t)f->data[i] << (8 * i);
    unsigned pos = 0u;
    for (size_t i = 0; i < map->count; i++) {
        const co_pdo_entry_t *e = &map->entries[i];
        uint64_t v = word >> pos;
        if (e->bits < 64u)
            v &= ((uint64_t)1 << e->bits) - 1u;
        store(e, values, v);
        pos += e->bits;
    }
    return len;
}
