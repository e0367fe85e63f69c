# The fig. 9 program (configs/scenarios/fig9-tracking.yaml) under a static
# load of -20.0e3 N (aiding extension: a pulling load), starting from tank pressure
# in both chambers: PRESSURIZING has to reach pset under the load before the
# moves (issue 11: within the paper's 0.5 mm). The program takes longer
# than fig. 9's 17.5 s because pressurizing from tank under load does.
scenario: fig9-load-pull
description: "fig. 9 program under a -20.0e3 N static load, from tank pressure"
mode: closed-loop
duration: {value: 24.0, unit: s}
control_period: {value: 1.0e-3, unit: s}
log_period: {value: 1.0e-3, unit: s}
initial:
  position: {value: 0.05, unit: m}
  pressure_a: {value: 1.0e5, unit: Pa}   # tank pressure (plant.yaml fluid.tank_pressure)
  pressure_b: {value: 1.0e5, unit: Pa}
inputs:
  load_force: {unit: N, interpolation: step, points: [[0.0, -20.0e3]]}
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
