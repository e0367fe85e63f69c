# Open-loop excitation for plant identification (svsdp identify plant):
# informative for the three pump leakages, the air fraction and the viscous
# and Coulomb friction. Every table is `step`, so the 1 ms record of the run
# replays exactly (the identification holds each logged input over its log
# period; a linear ramp would be replayed with up to 0.75 ms of lead).
# Phases (x from 0.10 m; pressures of the nominal plant):
#   0.0- 0.3  rest at tank pressure: the initial state of the replay
#   0.3- 1.8  extend, w 40 rad/s (0.055 m/s), BV 0.6: pA 9, pB 3 bar; the
#             pressure build-up from 1 bar, where the air dominates beta
#   2.3- 3.3  extend, w 100 rad/s (0.14 m/s): friction at a second speed
#   3.3- 4.3  +25 kN load while extending: pA 95 bar, P1 + P2 leakage slows x
#   4.3- 5.3  stop holding 25 kN, BV open: pA 75 bar, pB tank; the piston
#             sinks at K1p pA / Ap (P2 sits behind its check valve): P1 alone
#   5.3- 6.5  retract under the load, w -60 rad/s: P1 leakage, P2 idling
#   6.5- 7.5  load off, fast retraction w -150 rad/s: friction reversal
#   8.0- 9.5  extend, w 60 rad/s, BV throttled to 0.25: pB 50 bar, P3
#             leakage shifts the BV flow and so pB
#   9.5-11.0  retract, w -60 rad/s, BV 0.2: pB 50, pA 28 bar, P2 idling
#  11.5-12.7  pulling load -20 kN, BV closed, AV open: pB 85 bar holds it and
#             the piston creeps out at K3p pB / Ar: P3 alone; the load step
#             rings the B side (compressibility at high pressure)
#  13.5-15.3  fast extension w 200 rad/s (0.27 m/s), fast retraction -200
#  15.3-17.0  rest: pressure decay
# The speed steps ring the hydraulic mode (its frequency is set by beta);
# peak pressures stay below 170 bar (relief 250 bar).
scenario: identify-plant
description: "Open-loop excitation for plant identification: speeds, reversals, loads, throttled valves, holds"
duration: {value: 17.0, unit: s}
log_period: {value: 1.0e-3, unit: s}
initial:
  position: {value: 0.10, unit: m}
  pressure_a: {value: 1.0e5, unit: Pa}
  pressure_b: {value: 1.0e5, unit: Pa}
inputs:
  speed_ref:
    unit: rad/s
    interpolation: step
    points: [[0.0, 0.0], [0.3, 40.0], [1.8, 0.0], [2.3, 100.0], [4.3, 0.0], [5.3, -60.0], [6.5, -150.0],
             [7.5, 0.0], [8.0, 60.0], [9.5, -60.0], [11.0, 0.0], [13.5, 200.0], [14.3, -200.0], [15.3, 0.0]]
  valve_a_cmd:
    unit: "1"
    interpolation: step
    points: [[0.0, 0.0], [11.5, 0.6], [13.0, 0.0]]
  valve_b_cmd:
    unit: "1"
    interpolation: step
    points: [[0.0, 0.0], [0.3, 0.6], [7.5, 0.0], [8.0, 0.25], [9.5, 0.2], [11.0, 0.6], [11.5, 0.0],
             [13.0, 0.6]]
  load_force:
    unit: N
    interpolation: step
    points: [[0.0, 0.0], [3.3, 25000.0], [6.5, 0.0], [11.5, -20000.0], [12.7, 0.0]]
