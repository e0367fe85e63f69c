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
  pressurize_dither: {value: 3.0e-3, unit: m, status: design, ref: PM, note: "first amplitude of the pressurizing motion"}
  pressurize_dither_max: {value: 20.0e-3, unit: m, status: design, ref: PM, note: "the amplitude doubles each period the pressure deficit fell by less than half, up to this (100 mm/s at the period below): a 20 kN load with pump leakages x2 needs it"}
  pressurize_period: {value: 0.8, unit: s, status: design, ref: PM, note: "two strokes' time: the speed is 4 amplitude / period (15 mm/s first)"}
  safe_valve_a_cmd: {value: 0.0, unit: "1", status: design, ref: PM, note: "closed: keep the load where it is"}
  safe_valve_b_cmd: {value: 0.0, unit: "1", status: design, ref: PM}
  drive_enable_timeout: {value: 0.2, unit: s, status: design, ref: PM, note: "the power stage must report enabled (DriveFeedback.Status bit 0) this long after ENABLE"}
  speed_deviation: {value: 20.0, unit: rad/s, status: design, ref: PM, note: "|speed - first-order drive model| allowed; fig. 9/10/14 peak 31 rad/s for under 5 ms (at READY)"}
  speed_deviation_time: {value: 0.05, unit: s, status: design, ref: PM, note: "... for at most this long"}
  crosscheck_speed_min: {value: 20.0, unit: rad/s, status: design, ref: PM, note: "the position cross-check runs above this motor speed (moving, not just the level flow)"}
  crosscheck_displacement: {value: 1.0e-3, unit: m, status: design, ref: PM, note: "window of piston travel the pump flow implies (8 ms at 0.125 m/s)"}
  crosscheck_ratio_min: {value: 0.5, unit: "1", status: design, ref: PM, note: "measured / implied travel; fig. 9/10/14 stay in 0.8 .. 1.25"}
  crosscheck_ratio_max: {value: 2.0, unit: "1", status: design, ref: PM}
  crosscheck_pressure_min: {value: 5.0e5, unit: Pa, status: design, ref: PM, note: "a window in which pA fell below this is inconclusive: near tank pressure (1 bar) the anti-cavitation valve feeds A from tank and the air in the oil makes it soft; fig. 9 moves with pA >= 12 bar"}
  position_stuck_time: {value: 0.0, unit: s, status: design, ref: PM, note: "bit-identical position allowed this long; 0 = off (the simulated and the bench sensors have no noise; set it for a noisy sensor)"}
  pressure_stuck_time: {value: 0.0, unit: s, status: design, ref: PM, note: "the same for each pressure; 0 = off"}

limits:
  pressure_limit: {value: 220.0e5, unit: Pa, status: design, ref: PM, note: "the motion yields at this chamber pressure: below the 250 bar relief setting (plant.yaml relief_valves.setting)"}
  pressure_limit_time_constant: {value: 0.02, unit: s, status: design, ref: PM, note: "approach of a blocked piston's pressure to the limit"}
  quick_stop_deceleration: {value: 2.0, unit: m/s^2, status: design, ref: PM, note: "STOP 1 (QUICK_STOP, fault reactions): 4 x trajectory.a_max"}
  quick_stop_jerk: {value: 50.0, unit: m/s^3, status: design, ref: PM, note: "STOP 1 jerk limit"}
  force_rate_max: {value: 1.0e5, unit: N/s, status: design, ref: PM, note: "FORCE setpoint ramp (PLCopen MC_LoadControl's ramp): 15 kN in about 0.18 s with force.ramp_rise"}

# Force (load-pressure) control, svsdp/force.h; docs/control.md "Force
# control". The loop is designed from the plant (C_L(x) of the chambers,
# the drive's speed loop) like the others; `svsdp analyze margins` reports
# its margins over the stroke (acceptance: 45 deg / 6 dB).
force:
  crossover_ratio: {value: 0.1, unit: "1", status: design, ref: PM, note: "force loop crossover / drive natural frequency (75 rad/s): the drive's lag and the 1 ms sample delay cost 12 deg there"}
  corner_ratio: {value: 4.0, unit: "1", status: design, ref: PM, note: "crossover / PI corner"}
  contact_stiffness: {value: 5.0e7, unit: N/m, status: assumed, ref: PM, note: "the workpiece contact the loop is designed for (plant.yaml contact.stiffness in press-fit): adds Ap^2/k (17 % at mid stroke) to the oil's C_L"}
  ramp_rise: {value: 0.03, unit: s, status: design, ref: PM, note: "the setpoint ramp's rate rises to limits.force_rate_max in this time (and brakes as fast): it starts at 0, no step in the speed command at the switch"}
  window: {value: 2.0e-3, unit: m, status: design, ref: PM, note: "lost contact: travel from where force control started (15 kN on 5e7 N/m is 0.3 mm)"}
  speed_max: {value: 0.02, unit: m/s, status: design, ref: PM, note: "lost contact: piston speed in force control"}

# The stop category (IEC 60204-1) each fault reacts with, like CiA 402's
# fault reaction option code: 0 drive disabled at once, valves safe; 1
# quick-stop deceleration, then disabled; 2 normal deceleration, then FAULT
# holding the position with the drive enabled. Faults that leave nothing to
# decelerate with (a sensor or the drive gone or wrong) must be 0.
fault_reaction:
  sensor_invalid: {value: 0, unit: "1", status: design, ref: PM, note: "a NaN/inf measurement: 0 only"}
  position_range: {value: 0, unit: "1", status: design, ref: PM, note: "0 only"}
  pressure_range: {value: 0, unit: "1", status: design, ref: PM, note: "pressure outside [-1 bar, supervisor.pressure_max]: above the relief setting it is a broken sensor; 1 allowed"}
  speed_range: {value: 0, unit: "1", status: design, ref: PM, note: "0 only"}
  position_rate: {value: 0, unit: "1", status: design, ref: PM, note: "0 only"}
  pressure_rate: {value: 0, unit: "1", status: design, ref: PM, note: "0 only"}
  following_error: {value: 1, unit: "1", status: design, ref: PM}
  pressurize_timeout: {value: 0, unit: "1", status: design, ref: PM, note: "nothing moves while pressurizing"}
  external: {value: 1, unit: "1", status: design, ref: PM, note: "cycle overruns (runtime.yaml cycle.overrun_policy: fault)"}
  control_invalid: {value: 0, unit: "1", status: design, ref: PM, note: "0 only"}
  stale_input: {value: 0, unit: "1", status: design, ref: PM, note: "0 only"}
  drive_fault: {value: 0, unit: "1", status: design, ref: PM, note: "0 only"}
  drive_not_ready: {value: 0, unit: "1", status: design, ref: PM, note: "0 only"}
  position_frozen: {value: 0, unit: "1", status: design, ref: PM, note: "0 only"}
  speed_deviation: {value: 0, unit: "1", status: design, ref: PM, note: "0 only"}
  sensor_stuck: {value: 0, unit: "1", status: design, ref: PM, note: "0 only"}
