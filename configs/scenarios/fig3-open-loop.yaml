# Paper fig. 3a: the model-verification input sequence, open loop, no load.
# Motor speed reference ramps to about 60 rad/s; the valve commands are
# stepped so that the return side builds 15-30 bar (paper fig. 3b).
# Tables are (time, value) points; `linear` interpolates, `step` holds the
# previous point's value.
scenario: fig3-open-loop
description: "Open-loop model verification sequence of paper fig. 3a"
duration: {value: 10.0, unit: s}
log_period: {value: 1.0e-3, unit: s}
initial:
  position: {value: 0.05, unit: m}
  pressure_a: {value: 1.0e5, unit: Pa}
  pressure_b: {value: 1.0e5, unit: Pa}
inputs:
  speed_ref:
    unit: rad/s
    interpolation: linear
    points: [[0.0, 0.0], [0.5, 0.0], [2.5, 60.0], [8.0, 60.0], [9.0, 0.0], [10.0, 0.0]]
  valve_a_cmd:
    unit: "1"
    interpolation: step
    points: [[0.0, 0.0], [5.0, 0.3], [7.0, 0.0]]
  valve_b_cmd:
    unit: "1"
    interpolation: step
    points: [[0.0, 0.5], [4.0, 0.35], [10.0, 0.35]]
  load_force:
    unit: N
    interpolation: step
    points: [[0.0, 0.0]]
