/*
 * design_model.h - the controller designed from the configuration: the
 * design model from the nominal plant's parameters (the plant-to-design
 * mapping) with the controller's estimates applied, the checks across the
 * plant and controller documents, then svsdp_design. The runtime and the
 * harness both design through here.
 */
#ifndef SVSDP_HOSTED_DESIGN_MODEL_H
#define SVSDP_HOSTED_DESIGN_MODEL_H

#include "svsdp/design.h"
#include "svsdp_hosted/config.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The design model of plant p as the controller believes it: friction and
 * mass scaled by the estimates of c. O(1). */
void svsdp_design_model_from_plant(const svsdp_plant_params_t *p, const svsdp_controller_config_t *c,
                                   svsdp_design_model_t *model);

/* Design from the two documents (their file names for messages): the
 * model, limits.pressure_limit checked below the plant's relief setting and
 * supervisor.pressure_max, then svsdp_design into params and report (may be
 * NULL). 0, or -1 with err naming the controller file and key. */
int svsdp_design_from_config(const svsdp_plant_params_t *plant, const char *plant_file,
                             const svsdp_controller_config_t *c, const char *controller_file,
                             svsdp_design_model_t *model, svsdp_controller_params_t *params,
                             svsdp_design_report_t *report, svsdp_config_error_t *err);

#ifdef __cplusplus
}
#endif
#endif
