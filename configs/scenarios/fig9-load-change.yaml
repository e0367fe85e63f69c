# The fig. 9 program with a load that changes during the moves: none at the
# start, rising at 10 kN/s from 0 to 20 kN (against extension) during the
# first move, then swinging at 10 kN/s to -10 kN (aiding extension) during
# the second (issue 11: within the paper's 0.5 mm). The times follow the
# nominal run: READY at 2.7 s, moves from 3.2 to 7.9 s and 9.4 to 13.3 s.
# At 30 kN/s (the same changes in 1 s) the error is 1.0 mm.
scenario: fig9-load-change
description: "fig. 9 program, the load changing during the moves (0 -> 20 kN -> -10 kN)"
mode: closed-loop
duration: {value: 20.0, unit: s}
control_period: {value: 1.0e-3, unit: s}
log_period: {value: 1.0e-3, unit: s}
initial:
  position: {value: 0.05, unit: m}
  pressure_a: {value: 17.3e5, unit: Pa}
  pressure_b: {value: 25.0e5, unit: Pa}
inputs:
  load_force: {unit: N, interpolation: linear, points: [[0.0, 0.0], [4.0, 0.0], [6.0, 20.0e3], [9.7, 20.0e3], [12.7, -10.0e3]]}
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
