# Paper fig. 9: motion control on the jerk-limited trajectory
# 0.05 -> 0.60 -> 0.15 -> 0.40 m with holds of 1 to 2 s (peak velocity
# 0.125 m/s, peak acceleration 0.5 m/s^2, configs/controller.yaml), no load.
# The chambers start below pset at rest (pA = alpha pB), so the run begins
# with the supervisor's PRESSURIZING phase.
scenario: fig9-tracking
description: "Motion control on the paper's fig. 9 trajectory"
mode: closed-loop
duration: {value: 17.5, unit: s}
control_period: {value: 1.0e-3, unit: s}
log_period: {value: 1.0e-3, unit: s}
initial:
  position: {value: 0.05, unit: m}
  pressure_a: {value: 17.3e5, unit: Pa}
  pressure_b: {value: 25.0e5, unit: Pa}
inputs:
  load_force: {unit: N, interpolation: step, points: [[0.0, 0.0]]}
sequence:
  - {request: enable}
  - {wait_state: READY}
  - {wait: {value: 0.5, unit: s}}
  - {request: move, target: {value: 0.60, unit: m}}
  - {wait_state: READY}
  - {wait: {value: 1.5, unit: s}}
  - {request: move, target: {value: 0.15, unit: m}}
  - {wait_state: READY}
  - {wait: {value: 1.0, unit: s}}
  - {request: move, target: {value: 0.40, unit: m}}
  - {wait_state: READY}
