# Valve-controlled drive (VCD) baseline (paper fig. 10): constant-pressure
# supply and a critically centred proportional 4/3 valve with its own
# position controller, on the SvSDP cylinder and load (the cylinder, fluid
# and mechanics are configs/plant.yaml; harness/plant/include/svsdp_vcd.h has
# the equations, harness/svsdp/sim/vcd.py the controller).
#
# Every entry: value, unit (SI, checked against the VCD's parameter table),
# status, ref, note; statuses as in configs/plant.yaml. Nothing here is
# measured: the paper gives neither the VCD's supply pressure nor its valve,
# so the values are sized from the fig. 10 duty (20 kN, 125 mm/s) and say so.
# ref: P = the paper (Sloth-Odgaard et al., Aalborg University 2016), PM = docs/parameters.md class values,
#      D = derived here (the computation is in the note).
# Derived numbers use Ap = 3.117e-3 m^2, Ar = 2.155e-3 m^2, pT = 1 bar,
# friction at 125 mm/s 1741 N + 6480 N*s/m * 0.125 m/s = 2551 N.

supply:
  pressure: {value: 140.0e5, unit: Pa, status: assumed, ref: D, note: "ideal pressure-compensated supply (no pump, motor or relief loss: favours the VCD). Holding 20 kN needs pA = (20 kN + pT Ar)/Ap = 65 bar; extending at 125 mm/s needs 22.6 kN and then pA = 90 bar, pB = 25 bar with the valve below: 140 bar leaves 50 bar over the meter-in edge"}

valve:
  flow_coefficient: {value: 2.5e-7, unit: m^3/(s*Pa^0.5), status: assumed, ref: D, note: "per metering edge, fully open. Sized so that 125 mm/s at 20 kN takes 70 % opening: steady extension gives (v/(K u))^2 = (ps Ap - pT Ar - F)/(Ap^3 + Ar^3) = 5.18e11, so K = 0.125/(0.7 * 7.20e5) = 2.48e-7, rounded up. 28 L/min per edge at 35 bar (70 bar across the valve): an NG6 proportional valve class"}
  laminar_pressure: {value: 2.0e4, unit: Pa, status: design, ref: PM, note: "orifice law laminar below 0.2 bar, as the plant's valves"}
  leakage: {value: 2.0e-13, unit: m^3/(s*Pa), status: assumed, ref: PM, note: "P->T internal leakage of a zero-lap spool: 0.17 L/min at 139 bar (about 39 W from the supply), no data sheet behind it"}
  natural_frequency: {value: 502.65, unit: rad/s, status: assumed, ref: PM, note: "2 pi 80 Hz: the -90 degree frequency of an NG6 proportional valve with electrical position feedback is typically 60-100 Hz"}
  damping: {value: 0.7, unit: "1", status: assumed, ref: PM, note: "spool position loop"}

integration:
  step: {value: 2.5e-4, unit: s, status: design, ref: D, note: "RK4, stable to about 600 us here (fastest modes: friction at standstill 4600 1/s, laminar edge 3700 1/s); see harness/plant/src/vcd.cpp"}

controller:
  crossover_ratio: {value: 0.1, unit: "1", status: design, ref: D, note: "position gain Kx = ratio * min(valve bandwidth, lowest hydraulic natural frequency over the stroke) = 0.1 * 104 rad/s = 10.4 1/s; a limit cycle starts at 0.21 on fig9-tracking at 20 kN (gain margin 2); see harness/svsdp/sim/vcd.py"}
  load_filter_ratio: {value: 0.25, unit: "1", status: design, ref: D, note: "corner of the low-pass on the measured load force in the flow linearisation / lowest hydraulic natural frequency: unfiltered, the linearisation undamps the hydraulic mode"}
  dp_min: {value: 5.0e5, unit: Pa, status: design, ref: D, note: "floor of the A-side edge pressure drop in the flow linearisation: bounds its gain when the load nears what the supply can move"}
