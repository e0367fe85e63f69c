/* The plant's parameter table and checks (svsdp_hosted/plant_params.h). */
#include "svsdp_hosted/plant_params.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>

#include "plant_keys.h"

#define PLANT_ROW(section, key, unit, lo, hi, field, count, kind) \
    {#section "." #key, unit, lo, hi, 0, SVSDP_STORE_DOUBLE, offsetof(svsdp_plant_params_t, field), count, NULL, 0},
#define PLANT_SECTION_ROWS(section, list) list(PLANT_ROW)

static const svsdp_config_key_t table[] = {PLANT_SECTIONS(PLANT_SECTION_ROWS)};

#define TABLE_ROWS (sizeof table / sizeof table[0])

const svsdp_config_key_t *svsdp_plant_params_table(size_t *count) {
    if (count != NULL) {
        *count = TABLE_ROWS;
    }
    return table;
}

static int reject(char *err, size_t err_size, const char *fmt, ...) {
    if (err != NULL && err_size > 0) {
        va_list args;
        va_start(args, fmt);
        vsnprintf(err, err_size, fmt, args);
        va_end(args);
    }
    return -1;
}

int svsdp_plant_params_check(const svsdp_plant_params_t *p, char *err, size_t err_size) {
    if (err != NULL && err_size > 0) {
        err[0] = '\0';
    }
    if (p == NULL) {
        return reject(err, err_size, "plant parameters: NULL");
    }
    for (size_t r = 0; r < TABLE_ROWS; ++r) {
        const double *v = (const double *)(const void *)((const char *)p + table[r].offset);
        for (size_t k = 0; k < table[r].count; ++k) {
            if (!isfinite(v[k]) || v[k] < table[r].min || v[k] > table[r].max) {
                return reject(err, err_size, "plant parameter '%s' = %g is outside [%g, %g] %s", table[r].key, v[k],
                              table[r].min, table[r].max, table[r].unit);
            }
        }
    }
    if (p->rod_diameter_m >= p->piston_diameter_m) {
        return reject(err, err_size, "plant parameter '%s' = %g m must be below the piston diameter %g m",
                      "cylinder.rod_diameter", p->rod_diameter_m, p->piston_diameter_m);
    }
    if (p->stribeck_friction_N < p->coulomb_friction_N) {
        return reject(err, err_size, "plant parameter '%s' = %g N must be at least the coulomb friction %g N",
                      "mechanics.stribeck_friction", p->stribeck_friction_N, p->coulomb_friction_N);
    }
    if (p->check_full_open_pressure_Pa <= p->check_cracking_pressure_Pa) {
        return reject(err, err_size, "plant parameter '%s' = %g Pa must exceed the cracking pressure %g Pa",
                      "check_valves.full_open_pressure", p->check_full_open_pressure_Pa,
                      p->check_cracking_pressure_Pa);
    }
    const double *opening = p->valve_opening_at_command;
    if (opening[0] != 0.0 || opening[SVSDP_PLANT_VALVE_TABLE_POINTS - 1] != 1.0) {
        return reject(err, err_size, "plant parameter '%s' starts at %g and ends at %g (1), expected 0 and 1",
                      "valve.opening_at_command", opening[0], opening[SVSDP_PLANT_VALVE_TABLE_POINTS - 1]);
    }
    for (int i = 1; i < SVSDP_PLANT_VALVE_TABLE_POINTS; ++i) {
        if (opening[i] <= opening[i - 1]) {
            return reject(err, err_size,
                          "plant parameter '%s' = %g (1) at command %g is not above the previous point (must "
                          "increase strictly)",
                          "valve.opening_at_command", opening[i], 0.1 * i);
        }
    }
    if (p->load_hold_concept < SVSDP_PLANT_HOLD_NONE || p->load_hold_concept > SVSDP_PLANT_HOLD_PVLH) {
        return reject(err, err_size, "plant parameter '%s' = %d is not one of 0 (none), 1 (pocv), 2 (pvlh)",
                      "load_hold.concept", p->load_hold_concept);
    }
    return 0;
}
