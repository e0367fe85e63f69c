/* The scenario's program and its sequencer (svsdp_hosted/program.h). */
#include "svsdp_hosted/program.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "override.h"
#include "svsdp/supervisor.h"
#include "svsdp_hosted/config_reader.h"

/* ------------------------------------------------------------------------
 * The sequencer
 * ---------------------------------------------------------------------- */

void svsdp_program_init(svsdp_program_t *p) {
    p->index = -1;
    p->reserved = 0;
    p->wait_until_s = -1.0;
}

void svsdp_program_start(svsdp_program_t *p, int from) {
    p->index = from;
    p->wait_until_s = -1.0;
}

int svsdp_program_first_move(const svsdp_scenario_t *s) {
    for (int i = 0; i < s->length; ++i) {
        if (s->steps[i].kind == SVSDP_STEP_REQUEST && s->steps[i].request == SVSDP_REQUEST_MOVE) {
            return i;
        }
    }
    return 0;
}

void svsdp_program_again(svsdp_program_t *p) {
    if (p->index > 0) {
        p->index--;
    }
}

int svsdp_program_running(const svsdp_program_t *p, const svsdp_scenario_t *s) {
    return p->index >= 0 && p->index < s->length;
}

int svsdp_program_next(svsdp_program_t *p, const svsdp_scenario_t *s, double t_s, int state, double *target_m) {
    *target_m = NAN;
    while (svsdp_program_running(p, s)) {
        const svsdp_program_step_t *step = &s->steps[p->index];
        if (step->kind == SVSDP_STEP_REQUEST) {
            p->index++;
            *target_m = step->target_m;
            return step->request;
        }
        if (step->kind == SVSDP_STEP_WAIT_STATE) {
            if (state != step->state) {
                return SVSDP_REQUEST_NONE;
            }
        } else {
            if (p->wait_until_s < 0.0) {
                p->wait_until_s = step->kind == SVSDP_STEP_WAIT ? t_s + step->seconds : step->seconds;
            }
            if (t_s + 1e-12 < p->wait_until_s) {
                return SVSDP_REQUEST_NONE;
            }
            p->wait_until_s = -1.0;
        }
        p->index++;
    }
    return SVSDP_REQUEST_NONE;
}

double svsdp_program_force_N(const svsdp_program_t *p, const svsdp_scenario_t *s) {
    const int last = p->index - 1;
    if (last < 0 || last >= s->length || s->steps[last].kind != SVSDP_STEP_REQUEST ||
        s->steps[last].request != SVSDP_REQUEST_FORCE) {
        return NAN;
    }
    return s->steps[last].force_N;
}

/* ------------------------------------------------------------------------
 * The scenario document
 * ---------------------------------------------------------------------- */

#define SCENARIO_ROW(key, unit, lo, hi, flags, field) \
    {key, unit, lo, hi, flags, SVSDP_STORE_DOUBLE, offsetof(svsdp_scenario_t, field), 1, NULL, 0}
#define STEP_ROW(key, unit, lo, hi) {key, unit, lo, hi, 0, SVSDP_STORE_NONE, 0, 1, NULL, 0}

static const svsdp_config_key_t scenario_table[] = {
    SCENARIO_ROW("duration", "s", 0.0, 1e6, SVSDP_KEY_MIN_OPEN, duration_s),
    SCENARIO_ROW("log_period", "s", 0.0, 10.0, SVSDP_KEY_MIN_OPEN, log_period_s),
    SCENARIO_ROW("control_period", "s", 0.0, 0.1, SVSDP_KEY_MIN_OPEN, control_period_s),
    SCENARIO_ROW("initial.position", "m", 0.0, 10.0, 0, x0_m),
    SCENARIO_ROW("initial.pressure_a", "Pa", -1.2e5, 1e8, 0, pA0_Pa),
    SCENARIO_ROW("initial.pressure_b", "Pa", -1.2e5, 1e8, 0, pB0_Pa),
    STEP_ROW("sequence[].target", "m", 0.0, 10.0),
    STEP_ROW("sequence[].force", "N", -1e6, 1e6),
    STEP_ROW("sequence[].wait", "s", 0.0, 1e6),
    STEP_ROW("sequence[].wait_until", "s", 0.0, 1e6),
};
#define SCENARIO_ROWS (sizeof scenario_table / sizeof scenario_table[0])
#define OPTIONAL_FROM 1 /* log_period, control_period: optional (1e-3 s when absent) */

const svsdp_config_key_t *svsdp_scenario_table(size_t *count) {
    if (count != NULL) {
        *count = SCENARIO_ROWS;
    }
    return scenario_table;
}

typedef struct {
    int *request;
    svsdp_cfg_quantity_t *target;
    svsdp_cfg_quantity_t *force;
    int *wait_state;
    svsdp_cfg_quantity_t *wait, *wait_until;
} step_doc_t;

typedef struct {
    svsdp_cfg_quantity_t *position, *pressure_a, *pressure_b;
} initial_doc_t;

typedef struct {
    char *scenario, *description;
    int *mode;
    svsdp_cfg_quantity_t *duration, *log_period, *control_period;
    initial_doc_t *initial;
    step_doc_t *sequence;
    unsigned sequence_count;
} scenario_doc_t;

static const cyaml_strval_t mode_strings[] = {
    {"open-loop", SVSDP_MODE_OPEN_LOOP}, {"closed-loop", SVSDP_MODE_CLOSED_LOOP}, {"level-only", SVSDP_MODE_LEVEL_ONLY}};

const char *svsdp_scenario_mode_name(int mode) {
    return mode >= 0 && mode < SVSDP_MODE_COUNT ? mode_strings[mode].str : NULL;
}

static const cyaml_schema_field_t initial_fields[] = {
    SVSDP_CFG_NUMBER(CYAML_FLAG_DEFAULT, initial_doc_t, position),
    SVSDP_CFG_NUMBER(CYAML_FLAG_DEFAULT, initial_doc_t, pressure_a),
    SVSDP_CFG_NUMBER(CYAML_FLAG_DEFAULT, initial_doc_t, pressure_b), CYAML_FIELD_END};

/* Check the quantity at key (NULL: absent, allowed when optional) into *out. */
static int quantity(const svsdp_cfg_reader_t *rd, const char *key, const char *rule_key, const svsdp_cfg_quantity_t *q,
                    const svsdp_config_override_t *overrides, size_t n_overrides, double *out) {
    svsdp_config_key_t rule;
    svsdp_cfg_quantity_t replaced;
    double given[SVSDP_CFG_VALUES_MAX], v[SVSDP_CFG_VALUES_MAX];
    const svsdp_config_override_t *o = svsdp_override_find(overrides, n_overrides, key);
    if (!svsdp_cfg_rule_for(rd->kind, rule_key, &rule)) {
        return svsdp_cfg_fail(rd, key, "internal error: no rule");
    }
    if (o != NULL) {
        const svsdp_cfg_quantity_t none = {NULL, NULL, 0, (char *)rule.unit, NULL, NULL, NULL};
        if (svsdp_override_quantity(rd, o, q != NULL ? q : &none, &rule, &replaced, given) != 0) {
            return -1;
        }
        q = &replaced;
    }
    if (q == NULL) {
        return 0;
    }
    if (svsdp_cfg_check_quantity(rd, key, q, &rule, v) != 0) {
        return -1;
    }
    *out = v[0];
    return 0;
}

static int steps_from_doc(const svsdp_cfg_reader_t *rd, const scenario_doc_t *doc, svsdp_scenario_t *s) {
    if (doc->sequence_count > SVSDP_PROGRAM_MAX) {
        return svsdp_cfg_fail(rd, "sequence", "%u steps: expected at most %d", doc->sequence_count, SVSDP_PROGRAM_MAX);
    }
    if (doc->sequence_count > 0 && s->mode != SVSDP_MODE_CLOSED_LOOP) {
        return svsdp_cfg_fail(rd, "sequence", "given in mode %s: expected a sequence only in closed-loop mode",
                              mode_strings[s->mode].str);
    }
    for (unsigned i = 0; i < doc->sequence_count; ++i) {
        const step_doc_t *d = &doc->sequence[i];
        svsdp_program_step_t *out = &s->steps[i];
        const int actions = (d->request != NULL) + (d->wait_state != NULL) + (d->wait != NULL) + (d->wait_until != NULL);
        char key[SVSDP_CFG_KEY_MAX], target_key[SVSDP_CFG_KEY_MAX], wait_key[SVSDP_CFG_KEY_MAX];
        snprintf(key, sizeof key, "sequence[%u]", i);
        char force_key[SVSDP_CFG_KEY_MAX];
        snprintf(target_key, sizeof target_key, "sequence[%u].target", i);
        snprintf(force_key, sizeof force_key, "sequence[%u].force", i);
        memset(out, 0, sizeof *out);
        out->target_m = NAN;
        out->force_N = NAN;
        const int forcing = d->request != NULL && *d->request == SVSDP_REQUEST_FORCE;
        if (forcing && d->force == NULL) {
            return svsdp_cfg_fail(rd, force_key, "missing for request 'force': expected force: {value, unit: 'N'}");
        }
        if (!forcing && d->force != NULL) {
            return svsdp_cfg_fail(rd, force_key, "given %s: expected a force only with request 'force'",
                                  d->request != NULL ? "with another request" : "without a request");
        }
        if (d->force != NULL && quantity(rd, force_key, "sequence[].force", d->force, NULL, 0, &out->force_N) != 0) {
            return -1;
        }
        if (actions != 1) {
            return svsdp_cfg_fail(rd, key, "%s: expected exactly one of request, wait_state, wait, wait_until",
                                  actions == 0 ? "a step without an action" : "a step with more than one action");
        }
        if (d->request != NULL) {
            out->kind = SVSDP_STEP_REQUEST;
            out->request = *d->request;
            if (*d->request == SVSDP_REQUEST_MOVE && d->target == NULL) {
                return svsdp_cfg_fail(rd, target_key, "missing for request 'move': expected target: {value, unit: 'm'}");
            }
            if (*d->request != SVSDP_REQUEST_MOVE && d->target != NULL) {
                return svsdp_cfg_fail(rd, target_key, "given with request '%s': expected a target only with request "
                                      "'move'", svsdp_request_name(*d->request));
            }
        } else if (d->target != NULL) {
            return svsdp_cfg_fail(rd, target_key, "given without a request: expected a target only with request 'move'");
        }
        if (d->target != NULL && quantity(rd, target_key, "sequence[].target", d->target, NULL, 0, &out->target_m) != 0) {
            return -1;
        }
        if (d->wait_state != NULL) {
            out->kind = SVSDP_STEP_WAIT_STATE;
            out->state = *d->wait_state;
        }
        if (d->wait != NULL || d->wait_until != NULL) {
            const int until = d->wait_until != NULL;
            snprintf(wait_key, sizeof wait_key, "sequence[%u].%s", i, until ? "wait_until" : "wait");
            out->kind = until ? SVSDP_STEP_WAIT_UNTIL : SVSDP_STEP_WAIT;
            if (quantity(rd, wait_key, until ? "sequence[].wait_until" : "sequence[].wait",
                         until ? d->wait_until : d->wait, NULL, 0, &out->seconds) != 0) {
                return -1;
            }
        }
    }
    s->length = (int32_t)doc->sequence_count;
    return 0;
}

int svsdp_scenario_load(const char *path, const svsdp_config_override_t *overrides, size_t n_overrides,
                        svsdp_scenario_t *s, svsdp_config_error_t *err) {
    /* the request and state words are the library's names */
    cyaml_strval_t requests[SVSDP_REQUEST_COUNT - 1], states[SVSDP_STATE_COUNT];
    for (int i = 1; i < SVSDP_REQUEST_COUNT; ++i) {
        requests[i - 1].str = svsdp_request_name(i);
        requests[i - 1].val = i;
    }
    for (int i = 0; i < SVSDP_STATE_COUNT; ++i) {
        states[i].str = svsdp_state_name(i);
        states[i].val = i;
    }
    const cyaml_schema_field_t step_fields[] = {
        CYAML_FIELD_ENUM_PTR("request", CYAML_FLAG_OPTIONAL | CYAML_FLAG_STRICT, step_doc_t, request, requests,
                             SVSDP_REQUEST_COUNT - 1),
        SVSDP_CFG_NUMBER(CYAML_FLAG_OPTIONAL, step_doc_t, target),
        SVSDP_CFG_NUMBER(CYAML_FLAG_OPTIONAL, step_doc_t, force),
        CYAML_FIELD_ENUM_PTR("wait_state", CYAML_FLAG_OPTIONAL | CYAML_FLAG_STRICT, step_doc_t, wait_state, states,
                             SVSDP_STATE_COUNT),
        SVSDP_CFG_NUMBER(CYAML_FLAG_OPTIONAL, step_doc_t, wait),
        SVSDP_CFG_NUMBER(CYAML_FLAG_OPTIONAL, step_doc_t, wait_until),
        CYAML_FIELD_END};
    const cyaml_schema_value_t step_schema = {CYAML_VALUE_MAPPING(CYAML_FLAG_DEFAULT, step_doc_t, step_fields)};
    const cyaml_schema_field_t fields[] = {
        SVSDP_CFG_TEXT(CYAML_FLAG_DEFAULT, scenario_doc_t, scenario),
        SVSDP_CFG_TEXT(CYAML_FLAG_OPTIONAL, scenario_doc_t, description),
        CYAML_FIELD_ENUM_PTR("mode", CYAML_FLAG_OPTIONAL | CYAML_FLAG_STRICT, scenario_doc_t, mode, mode_strings,
                             CYAML_ARRAY_LEN(mode_strings)),
        SVSDP_CFG_NUMBER(CYAML_FLAG_DEFAULT, scenario_doc_t, duration),
        SVSDP_CFG_NUMBER(CYAML_FLAG_OPTIONAL, scenario_doc_t, log_period),
        SVSDP_CFG_NUMBER(CYAML_FLAG_OPTIONAL, scenario_doc_t, control_period),
        SVSDP_CFG_SECTION(CYAML_FLAG_DEFAULT, scenario_doc_t, initial, initial_fields),
        CYAML_FIELD_IGNORE("inputs", CYAML_FLAG_DEFAULT),
        CYAML_FIELD_IGNORE("plant", CYAML_FLAG_OPTIONAL),
        CYAML_FIELD_SEQUENCE("sequence", CYAML_FLAG_POINTER | CYAML_FLAG_OPTIONAL, scenario_doc_t, sequence,
                             &step_schema, 0, CYAML_UNLIMITED),
        CYAML_FIELD_END};
    const cyaml_schema_value_t schema = {CYAML_VALUE_MAPPING(CYAML_FLAG_POINTER, scenario_doc_t, fields)};
    const svsdp_cfg_doc_kind_t kind = {&schema, scenario_table, SCENARIO_ROWS, 0};
    const svsdp_cfg_reader_t rd = {&kind, path, err};
    cyaml_config_t cc;
    scenario_doc_t *doc = NULL;
    int rc;
    memset(err, 0, sizeof *err);
    memset(s, 0, sizeof *s);
    s->log_period_s = s->control_period_s = 1e-3;
    rc = svsdp_cfg_load_doc(&rd, &cc, CYAML_CFG_DEFAULT, (void **)&doc);
    if (rc == 0) {
        rc = svsdp_override_check_keys(&rd, overrides, n_overrides, NULL, 0);
    }
    if (rc == 0) {
        const svsdp_cfg_quantity_t *given[] = {doc->duration, doc->log_period, doc->control_period,
                                               doc->initial->position, doc->initial->pressure_a,
                                               doc->initial->pressure_b};
        snprintf(s->name, sizeof s->name, "%s", doc->scenario);
        s->mode = doc->mode != NULL ? *doc->mode : SVSDP_MODE_OPEN_LOOP;
        for (size_t r = 0; rc == 0 && r < sizeof given / sizeof given[0]; ++r) {
            const svsdp_config_key_t *row = &scenario_table[r];
            rc = quantity(&rd, row->key, row->key, given[r], overrides, n_overrides,
                          (double *)(void *)((char *)s + row->offset));
        }
    }
    if (rc == 0) {
        rc = steps_from_doc(&rd, doc, s);
    }
    svsdp_cfg_free_doc(&rd, &cc, doc);
    if (rc != 0) {
        memset(s, 0, sizeof *s);
    }
    return rc;
}
