/* --set overrides of a document's values (svsdp_config_override_t). */
#ifndef SVSDP_HOSTED_OVERRIDE_H
#define SVSDP_HOSTED_OVERRIDE_H

#include "svsdp_hosted/config_reader.h"

/* The last override of key, or NULL. */
const svsdp_config_override_t *svsdp_override_find(const svsdp_config_override_t *overrides, size_t n,
                                                   const char *key);
/* Every override names a quantity of rd's rules or one of words. */
int svsdp_override_check_keys(const svsdp_cfg_reader_t *rd, const svsdp_config_override_t *overrides, size_t n,
                              const char *const *words, size_t n_words);
/* q with its value replaced by o's (a number or a list "[a, b]") into
 * *replaced, the numbers in given. */
int svsdp_override_quantity(const svsdp_cfg_reader_t *rd, const svsdp_config_override_t *o,
                            const svsdp_cfg_quantity_t *q, const svsdp_config_key_t *rule,
                            svsdp_cfg_quantity_t *replaced, double given[SVSDP_CFG_VALUES_MAX]);
/* o's word as one of strings. */
int svsdp_override_choice(const svsdp_cfg_reader_t *rd, const svsdp_config_override_t *o,
                          const cyaml_strval_t *strings, size_t n, int *value);

#endif
