// svsdp_plant_create: the checked parameters (svsdp_plant_params_check,
// hosted/) plus the derived constants.
#include <cmath>
#include <cstddef>

#include "svsdp_plant.h"

extern "C" int svsdp_plant_create(svsdp_plant_model_t *model,
                                  const svsdp_plant_params_t *params, char *err,
                                  size_t err_size) {
    if (!model || !params) return SVSDP_PLANT_E_NULL;
    if (svsdp_plant_params_check(params, err, err_size) != 0) return SVSDP_PLANT_E_PARAM;
    const svsdp_plant_params_t &p = *params;
    model->p = p;
    const double pi = 3.14159265358979323846;
    model->area_a_m2 = pi / 4.0 * p.piston_diameter_m * p.piston_diameter_m;
    model->area_b_m2 = model->area_a_m2 - pi / 4.0 * p.rod_diameter_m * p.rod_diameter_m;
    model->area_ratio = model->area_b_m2 / model->area_a_m2;
    model->oil_air_ratio = (1.0 - p.air_fraction) / p.air_fraction;
    model->inv_polytropic_index = 1.0 / p.polytropic_index;
    return SVSDP_PLANT_OK;
}
