/*
 * config.h - the project's configuration documents, loaded and checked in
 * one place for the runtime and the harness (through cffi):
 *   configs/plant.yaml       svsdp_config_load_plant      (with include:)
 *   configs/controller.yaml  svsdp_config_load_controller
 * and the key table of each (svsdp_config_table): dotted key, unit, range,
 * where the value goes. The scenario document's program is program.h's.
 *
 * Errors: every loader returns 0, or -1 with err filled: the file, the
 * dotted key ("" when the message is about the whole file) and the reason,
 * and text = "FILE: KEY: REASON". Not for the cycle: loading allocates
 * (libcyaml, freed before returning) and reads files.
 */
#ifndef SVSDP_HOSTED_CONFIG_H
#define SVSDP_HOSTED_CONFIG_H

#include <stddef.h>

#include "svsdp/design.h"
#include "svsdp/supervisor.h"
#include "svsdp_hosted/config_key.h"
#include "svsdp_hosted/plant_params.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SVSDP_CONFIG_PATH_MAX 512

typedef struct {
    char file[SVSDP_CONFIG_PATH_MAX];
    char key[160];
    char reason[900];
    char text[1600]; /* "file: key: reason" */
} svsdp_config_error_t;

/* The documents. */
enum {
    SVSDP_DOC_PLANT = 0,      /* destination svsdp_plant_params_t */
    SVSDP_DOC_CONTROLLER = 1, /* destination svsdp_controller_config_t */
    SVSDP_DOC_SCENARIO = 2    /* destination svsdp_scenario_t (program.h) */
};

/* The quantities of document doc (SVSDP_DOC_*) and their number in *count;
 * NULL for an unknown doc. O(1). */
const svsdp_config_key_t *svsdp_config_table(int doc, size_t *count);

/* A --set override: the dotted key of a quantity (or of a word such as
 * load_hold.concept) and its new value as text: a number ("0.8"), a list
 * of numbers ("[0, 0.5, 1]") or a word ("pvlh"). The value replaces the
 * file's (after its includes), and is checked like it. */
typedef struct {
    const char *key;
    const char *value;
} svsdp_config_override_t;

/* configs/controller.yaml. */
typedef struct {
    svsdp_design_targets_t targets;      /* with stop1/stop2_faults from fault_reaction */
    double friction_scale, mass_scale;   /* estimates: estimate / nominal, 1 */
    double reaction[SVSDP_FAULT_COUNT];  /* stop category of each fault bit */
} svsdp_controller_config_t;

/* A plant YAML and its `include:` fragments (a list of file names relative
 * to the including file, which may include further fragments: their
 * quantities replace the including file's, later ones winning; a cycle or
 * a key the plant does not have is an error), then overrides, then
 * svsdp_plant_params_check. O(file size). */
int svsdp_config_load_plant(const char *path, const svsdp_config_override_t *overrides, size_t n_overrides,
                            svsdp_plant_params_t *params, svsdp_config_error_t *err);

/* The stop categories of config->reaction[] (each 0, 1 or 2, checked by
 * the loader) as config->targets.stop1_faults and stop2_faults; a fault
 * that leaves nothing to decelerate with (SVSDP_FAULTS_STOP0_ONLY) must be
 * STOP 0. 0, or -1 with err naming fault_reaction.<fault> (file: `file`). */
int svsdp_config_fault_reactions(svsdp_controller_config_t *config, const char *file, svsdp_config_error_t *err);

/* The word of load-hold concept c (SVSDP_PLANT_HOLD_*: "none", "pocv",
 * "pvlh"), as plant.yaml's load_hold.concept takes it; NULL beyond. O(1). */
const char *svsdp_config_hold_concept_name(int concept);

/* A controller YAML, then overrides; the fault reactions are checked (a
 * fault that leaves nothing to decelerate with must be STOP 0) and turned
 * into the targets' masks. */
int svsdp_config_load_controller(const char *path, const svsdp_config_override_t *overrides, size_t n_overrides,
                                 svsdp_controller_config_t *config, svsdp_config_error_t *err);

#ifdef __cplusplus
}
#endif
#endif
