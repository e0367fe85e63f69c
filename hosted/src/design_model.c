/* The controller designed from the configuration (svsdp_hosted/design_model.h). */
#include "svsdp_hosted/design_model.h"

#include <string.h>

#include "svsdp_hosted/config_reader.h"

void svsdp_design_model_from_plant(const svsdp_plant_params_t *p, const svsdp_controller_config_t *c,
                                   svsdp_design_model_t *m) {
    memset(m, 0, sizeof *m);
    m->piston_diameter_m = (svsdp_real)p->piston_diameter_m;
    m->rod_diameter_m = (svsdp_real)p->rod_diameter_m;
    m->stroke_m = (svsdp_real)p->stroke_m;
    m->dead_volume_a_m3 = (svsdp_real)p->dead_volume_a_m3;
    m->dead_volume_b_m3 = (svsdp_real)p->dead_volume_b_m3;
    m->moving_mass_kg = (svsdp_real)(p->moving_mass_kg * c->mass_scale);
    m->viscous_friction_Nspm = (svsdp_real)(p->viscous_friction_Nspm * c->friction_scale);
    m->coulomb_friction_N = (svsdp_real)(p->coulomb_friction_N * c->friction_scale);
    m->bulk_modulus_oil_Pa = (svsdp_real)p->bulk_modulus_oil_Pa;
    m->air_fraction = (svsdp_real)p->air_fraction;
    m->polytropic_index = (svsdp_real)p->polytropic_index;
    m->atmospheric_pressure_Pa = (svsdp_real)p->atmospheric_pressure_Pa;
    m->tank_pressure_Pa = (svsdp_real)p->tank_pressure_Pa;
    m->p1_displacement_m3prad = (svsdp_real)p->p1_displacement_m3prad;
    m->p2_displacement_m3prad = (svsdp_real)p->p2_displacement_m3prad;
    m->p3_displacement_m3prad = (svsdp_real)p->p3_displacement_m3prad;
    m->p1_leakage_m3psPa = (svsdp_real)p->p1_leakage_m3psPa;
    m->p2_leakage_m3psPa = (svsdp_real)p->p2_leakage_m3psPa;
    m->valve_flow_coefficient = (svsdp_real)p->valve_flow_coefficient;
    for (int i = 0; i < SVSDP_VALVE_TABLE_POINTS; ++i) {
        m->valve_opening_at_command[i] = (svsdp_real)p->valve_opening_at_command[i];
    }
    m->valve_natural_frequency_radps = (svsdp_real)p->valve_natural_frequency_radps;
    m->valve_damping = (svsdp_real)p->valve_damping;
    m->drive_natural_frequency_radps = (svsdp_real)p->drive_natural_frequency_radps;
    m->drive_damping = (svsdp_real)p->drive_damping;
    m->drive_speed_limit_radps = (svsdp_real)p->drive_speed_limit_radps;
    m->load_hold_concept = p->load_hold_concept; /* SVSDP_PLANT_HOLD_* and SVSDP_HOLD_* share values */
    m->hold_valve_time_constant_s = (svsdp_real)p->hold_valve_time_constant_s;
}

int svsdp_design_from_config(const svsdp_plant_params_t *plant, const char *plant_file,
                             const svsdp_controller_config_t *c, const char *controller_file,
                             svsdp_design_model_t *model, svsdp_controller_params_t *params,
                             svsdp_design_report_t *report, svsdp_config_error_t *err) {
    const svsdp_cfg_doc_kind_t kind = {NULL, NULL, 0, 0};
    const svsdp_cfg_reader_t rd = {&kind, controller_file, err};
    const double limit = (double)c->targets.pressure_limit_Pa;
    int code;
    memset(err, 0, sizeof *err);
    svsdp_design_model_from_plant(plant, c, model);
    if (!(limit < plant->relief_setting_Pa)) {
        return svsdp_cfg_fail(&rd, "limits.pressure_limit", "value %s: expected below %.10g Pa (relief_valves.setting "
                              "of %s: the motion must yield before a relief valve opens)",
                              svsdp_cfg_value_text(limit, "Pa").s, plant->relief_setting_Pa, plant_file);
    }
    if (!(c->targets.pressure_limit_Pa < c->targets.pressure_max_Pa)) {
        return svsdp_cfg_fail(&rd, "limits.pressure_limit", "value %s: expected below supervisor.pressure_max "
                              "%.10g Pa (the limit acts before the plausibility check faults)",
                              svsdp_cfg_value_text(limit, "Pa").s, (double)c->targets.pressure_max_Pa);
    }
    code = svsdp_design(model, &c->targets, params, report);
    if (code != SVSDP_OK) {
        return svsdp_cfg_fail(&rd, NULL, "design refused the parameters (code %d) with the model of %s: expected "
                              "targets svsdp_design accepts (lib/include/svsdp/design.h)", code, plant_file);
    }
    return 0;
}
