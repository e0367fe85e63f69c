# Paper fig. 7: the pressure level control alone. The load flow QL is
# stepped between +20 and -20 L/min (3.333e-4 m^3/s) instead of coming from
# the motion controller; the level loop must bring the lower chamber to pset
# (configs/controller.yaml) and keep it there apart from the transients at
# the steps. Starts at rest near mid stroke with both chambers low.
scenario: fig7-level-control
description: "Pressure level control with load-flow steps (paper fig. 7)"
mode: level-only
duration: {value: 2.5, unit: s}
control_period: {value: 1.0e-3, unit: s}
log_period: {value: 1.0e-3, unit: s}
initial:
  position: {value: 0.30, unit: m}
  pressure_a: {value: 6.9e5, unit: Pa}
  pressure_b: {value: 10.0e5, unit: Pa}
inputs:
  load_flow:
    unit: m^3/s
    interpolation: step
    points: [[0.0, 0.0], [0.2, 3.333e-4], [0.8, -3.333e-4], [1.4, 3.333e-4], [2.0, -3.333e-4], [2.5, -3.333e-4]]
  load_force: {unit: N, interpolation: step, points: [[0.0, 0.0]]}
