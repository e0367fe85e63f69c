# A press-fit (PLCopen Part 6 MC_LoadControl): approach a stiff workpiece in
# position control, switch to force control at 15 kN, hold 2 s, release back
# to position control at the actual position, retract. The workpiece is the
# plant's contact (plant.yaml `contact`): 5e7 N/m at 0.400 m (assumed: a
# C-frame press with its fixture and a steel bushing, 1e7..1e8 N/m), damping
# ratio 0.2 with the moving mass. The approach ends 20 um into the contact
# (about 1 kN of preload): the force loop starts in contact. The force is ramped down to 1 kN before the release (a press unloads
# before it retracts: released at 15 kN, the retract starts 5 mm behind its
# reference while the chamber decompresses). The summary's
# `force_control` holds the acceptance figures (docs/control.md "Force
# control"): force error 0.3 s after the switch, overshoot, the position and
# speed-command jumps at both switches.
scenario: press-fit
description: "approach a stiff contact, 15 kN force control for 2 s, release, retract"
mode: closed-loop
duration: {value: 12.5, unit: s}
control_period: {value: 1.0e-3, unit: s}
log_period: {value: 1.0e-3, unit: s}
initial:
  position: {value: 0.10, unit: m}
  pressure_a: {value: 17.3e5, unit: Pa}
  pressure_b: {value: 25.0e5, unit: Pa}
inputs:
  load_force: {unit: N, interpolation: step, points: [[0.0, 0.0]]}
plant:
  contact.position: 0.40
  contact.stiffness: 5.0e7
  contact.damping: 7.3e4
sequence:
  - {request: enable}
  - {wait_state: READY}
  - {wait: {value: 0.5, unit: s}}
  - {request: move, target: {value: 0.40002, unit: m}}
  - {wait_state: READY}
  - {wait: {value: 0.5, unit: s}}
  - {request: force, force: {value: 15.0e3, unit: N}}
  - {wait: {value: 2.0, unit: s}}
  - {request: force, force: {value: 1.0e3, unit: N}}
  - {wait: {value: 0.5, unit: s}}
  - {request: release}
  - {wait: {value: 0.5, unit: s}}
  - {request: move, target: {value: 0.20, unit: m}}
  - {wait_state: READY}
