# Controller design targets (lib/include/svsdp/design.h). The physical model
# the design uses is configs/plant.yaml (nominal values); `estimates` scales
# the values the controller believes, to study a wrong model (e.g. friction
# off by 20 %: --set controller.estimates.friction_scale=0.8).
# status: design = a choice of this project, source = from the paper (P).

estimates:
  friction_scale: {value: 1.0, unit: "1", status: design, ref: PM, note: "Coulomb and viscous friction estimate / nominal"}
  mass_scale: {value: 1.0, unit: "1", status: design, ref: PM}

design:
  pset: {value: 30.0e5, unit: Pa, status: source, ref: P, note: "minimum chamber pressure, sec. 7.1"}
  motion_damping: {value: 0.7, unit: "1", status: source, ref: P, note: "Kad for damping 0.7, sec. 7.2"}
  motion_crossover_ratio: {value: 0.35, unit: "1", status: design, ref: PM, note: "position loop crossover / lowest omega_h"}
  motion_corner_ratio: {value: 4.0, unit: "1", status: design, ref: PM, note: "crossover / PI corner"}
  level_crossover_ratio: {value: 0.08, unit: "1", status: design, ref: PM, note: "level crossover / valve bandwidth"}
  level_corner_ratio: {value: 5.0, unit: "1", status: design, ref: PM}
  level_filter_ratio: {value: 0.75, unit: "1", status: design, ref: PM, note: "second-order filter wn / valve bandwidth"}
  level_filter_damping: {value: 0.7, unit: "1", status: design, ref: PM}
  friction_velocity: {value: 0.5e-3, unit: m/s, status: design, ref: PM, note: "tanh smoothing of the friction feed-forward"}
  direction_hysteresis: {value: 1.0, unit: rad/s, status: design, ref: PM, note: "SCM band"}
  valve_dp_min: {value: 1.0e5, unit: Pa, status: design, ref: PM}
  valve_capacity_margin: {value: 0.9, unit: "1", status: design, ref: PM}

trajectory:
  v_max: {value: 0.125, unit: m/s, status: source, ref: P, note: "fig. 9/10 peak velocity"}
  a_max: {value: 0.5, unit: m/s^2, status: source, ref: P, note: "fig. 9 peak acceleration"}
  j_max: {value: 5.0, unit: m/s^3, status: design, ref: PM}
  end_margin: {value: 0.02, unit: m, status: design, ref: PM, note: "targets kept off the end stops"}

supervisor:
  following_error_max: {value: 0.01, unit: m, status: design, ref: PM}
  pressure_max: {value: 300.0e5, unit: Pa, status: design, ref: PM, note: "above the 250 bar relief setting"}
  pressure_rate_max: {value: 5.0e9, unit: Pa/s, status: design, ref: PM, note: "50 bar per ms: a broken sensor, not hydraulics"}
  position_rate_max: {value: 2.0, unit: m/s, status: design, ref: PM}
  pressurize_timeout: {value: 10.0, unit: s, status: design, ref: PM}
  pressurize_dither: {value: 3.0e-3, unit: m, status: design, ref: PM, note: "amplitude of the pressurizing motion"}
  pressurize_period: {value: 0.8, unit: s, status: design, ref: PM}
  safe_valve_a_cmd: {value: 0.0, unit: "1", status: design, ref: PM, note: "closed: keep the load where it is"}
  safe_valve_b_cmd: {value: 0.0, unit: "1", status: design, ref: PM}
