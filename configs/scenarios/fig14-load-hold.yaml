# Paper fig. 14: the fig10-power load and trajectory with the proportional
# load-hold valves (PVLH) fitted and used in the hold (docs/control.md
# "Load hold"). Same summary keys as fig10-power.
scenario: fig14-load-hold
description: "PVLH load hold: 20 kN, lift, hold with the load-hold valves, lower (paper fig. 14)"
mode: closed-loop
plant:
  load_hold.concept: pvlh
duration: {value: 15.0, unit: s}
control_period: {value: 1.0e-3, unit: s}
log_period: {value: 1.0e-3, unit: s}
initial:
  position: {value: 0.05, unit: m}
  pressure_a: {value: 85.25e5, unit: Pa}   # (20 kN + pB Ar) / Ap
  pressure_b: {value: 30.5e5, unit: Pa}
inputs:
  load_force: {unit: N, interpolation: step, points: [[0.0, 20.0e3]]}
sequence:
  - {request: enable}
  - {wait_state: READY}
  - {wait: {value: 0.3, unit: s}}
  - {request: move, target: {value: 0.65, unit: m}}
  - {wait_state: READY}
  - {request: hold}
  - {wait_until: {value: 9.0, unit: s}}
  - {request: resume}
  - {wait_state: READY}
  - {request: move, target: {value: 0.15, unit: m}}
  - {wait_state: READY}
