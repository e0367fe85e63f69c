# Paper fig. 10a: the power comparison trajectory with a 20 kN load
# (configs/plant.yaml, docs/parameters.md, S1) pushing against extension: lift
# 0.05 -> 0.65 m at up to 0.125 m/s, hold the load at standstill from the
# end of the lift (about 5.5 s) to 9 s (the hold window of the summary: from
# the hold request to the resume request), then lower to 0.15 m. The hold
# starts as the lift ends: at standstill the pumps cannot keep pB (paper
# section 7), and a load-hold valve can only keep the pressures it closes on. The load-hold concept comes from the plant
# (--set plant.load_hold.concept=none|pocv|pvlh); fig14-load-hold is this
# run with PVLH. The chambers start at rest carrying the load, parked at
# the level pressure by an earlier cycle (pA from the force balance): under
# 20 kN the pressurizing dither alone settles pB near 27 bar, below pset.
scenario: fig10-power
description: "Power and load hold: 20 kN, lift, hold 6-9 s, lower (paper fig. 10)"
mode: closed-loop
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
