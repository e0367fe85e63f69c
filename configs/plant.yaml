# SvSDP bench plant parameters (docs/plant-model.md has the equations).
#
# Every entry: value, unit (SI, checked against the plant's parameter table),
# status, ref. Pressures are GAUGE pressures (p = p_abs - p_atm) throughout.
# status: source   taken from a reference
#         derived  computed from source values (the computation is in `note`)
#         inferred read off indirect evidence
#         assumed  a placeholder to be replaced by identification
#         design   a numerical or design choice of this project
# ref:    S1 = AAU parameter script for the SvSDP prototype (L. Schmidt, 2017)
#         R  = Bosch Rexroth external gear pumps AZPF, RE 10089
#         P  = the paper (Sloth-Odgaard et al., Aalborg University 2016), M = Rexroth MSK motor data sheet class
#         PM = docs/parameters.md (the set and its checks)

cylinder:
  piston_diameter: {value: 0.063, unit: m, status: source, ref: S1}
  rod_diameter: {value: 0.035, unit: m, status: source, ref: S1}
  stroke: {value: 0.700, unit: m, status: source, ref: S1, note: "x = 0 fully retracted"}
  dead_volume_a: {value: 0.36e-3, unit: m^3, status: source, ref: S1, note: "VA(x) = VA0 + x Ap"}
  dead_volume_b: {value: 0.54e-3, unit: m^3, status: source, ref: S1, note: "VB(x) = VB0 + (L - x) Ar"}
  leakage: {value: 0.0, unit: m^3/(s*Pa), status: assumed, ref: PM, note: "internal A->B leakage; none measured"}
  end_stop_stiffness: {value: 1.0e8, unit: N/m, status: design, ref: PM}
  end_stop_damping: {value: 2.56e5, unit: N*s/m, status: design, ref: PM, note: "about zeta 0.5 with the moving mass"}

mechanics:
  moving_mass: {value: 658.0, unit: kg, status: source, ref: S1, note: "piston + load"}
  coulomb_friction: {value: 1740.8, unit: N, status: source, ref: S1, note: "plausible 1.2-2.5 kN"}
  stribeck_friction: {value: 1790.8, unit: N, status: source, ref: S1, note: "peak F_S = F_C + 50 N"}
  stribeck_velocity: {value: 7.0e-3, unit: m/s, status: source, ref: S1}
  viscous_friction: {value: 6480.0, unit: N*s/m, status: source, ref: S1, note: "plausible 3-10 kN s/m"}
  friction_tanh_gain: {value: 1700.0, unit: s/m, status: source, ref: S1, note: "tanh(k v) smooths the Coulomb sign"}

fluid:
  bulk_modulus_oil: {value: 7.5e8, unit: Pa, status: source, ref: S1}
  air_fraction: {value: 0.007, unit: "1", status: source, ref: S1, note: "at p_atm; plausible 0.002-0.01"}
  polytropic_index: {value: 1.4, unit: "1", status: source, ref: S1}
  atmospheric_pressure: {value: 1.013e5, unit: Pa, status: source, ref: S1, note: "absolute"}
  tank_pressure: {value: 1.0e5, unit: Pa, status: source, ref: S1, note: "gauge"}
  min_absolute_pressure: {value: 2.0e3, unit: Pa, status: assumed, ref: PM, note: "vapour pressure floor, absolute"}

pumps:
  p1_displacement: {value: 2.546e-6, unit: m^3/rad, status: derived, ref: S1, note: "16 cm^3/rev / 2 pi; feeds A, always on"}
  p2_displacement: {value: 1.751e-6, unit: m^3/rad, status: derived, ref: PM, note: "11 cm^3/rev / 2 pi (inferred size); feeds A through CVAP21"}
  p3_displacement: {value: 2.228e-6, unit: m^3/rad, status: derived, ref: PM, note: "14 cm^3/rev / 2 pi (inferred size); connects B"}
  p1_leakage: {value: 1.0e-12, unit: m^3/(s*Pa), status: assumed, ref: R, note: "volumetric efficiency 0.95 at 200 bar, 1500 rpm"}
  p2_leakage: {value: 0.69e-12, unit: m^3/(s*Pa), status: assumed, ref: R}
  p3_leakage: {value: 0.88e-12, unit: m^3/(s*Pa), status: assumed, ref: R}
  manifold_volume_p2: {value: 0.05e-3, unit: m^3, status: assumed, ref: PM, note: "oil between P2, CVAP21 and CVT2"}

check_valves:
  cracking_pressure: {value: 0.5e5, unit: Pa, status: assumed, ref: PM, note: "0.2-1 bar"}
  full_open_pressure: {value: 2.0e5, unit: Pa, status: assumed, ref: PM}
  flow_coefficient: {value: 1.491e-6, unit: m^3/(s*Pa^0.5), status: assumed, ref: PM, note: "40 L/min at 2 bar"}

relief_valves:
  setting: {value: 250.0e5, unit: Pa, status: source, ref: R, note: "250 bar continuous rating"}
  flow_gain: {value: 1.333e-9, unit: m^3/(s*Pa), status: assumed, ref: PM, note: "80 L/min at 10 bar override"}

valve:
  flow_coefficient: {value: 1.44e-7, unit: m^3/(s*Pa^0.5), status: assumed, ref: PM, note: "15 L/min at 30 bar, fully open"}
  opening_at_command:
    value: [0.0, 0.02, 0.07, 0.14, 0.23, 0.33, 0.45, 0.58, 0.71, 0.85, 1.0]
    unit: "1"
    status: assumed
    ref: PM
    note: "data-sheet-like progressive characteristic at commands 0, 0.1, ..., 1"
  natural_frequency: {value: 133.3, unit: rad/s, status: source, ref: P, note: "eq. 9"}
  damping: {value: 1.0, unit: "1", status: source, ref: P, note: "eq. 9"}
  laminar_pressure: {value: 2.0e4, unit: Pa, status: design, ref: PM, note: "orifice law regularised below 0.2 bar"}

drive:
  speed_limit: {value: 314.2, unit: rad/s, status: source, ref: S1, note: "3000 rpm"}
  acceleration_limit: {value: 9948.0, unit: rad/s^2, status: source, ref: S1}
  natural_frequency: {value: 753.98, unit: rad/s, status: source, ref: S1, note: "2 pi 120 Hz, closed speed loop"}
  damping: {value: 0.5, unit: "1", status: source, ref: S1}
  inertia: {value: 2.9e-3, unit: kg*m^2, status: assumed, ref: M, note: "MSK071E class rotor; pumps not included"}
  torque_limit: {value: 84.0, unit: N*m, status: assumed, ref: M, note: "MSK071E class peak torque"}
  winding_resistance: {value: 0.79, unit: ohm, status: source, ref: P}
  torque_constant: {value: 1.772, unit: N*m/A, status: derived, ref: P, note: "28 Nm at 15.8 A"}

# Load-hold valves between the manifold block and each chamber (paper
# section 9, figs. 12-13; docs/plant-model.md "Load hold"). concept none:
# the chambers connect to the manifold directly (the bench as built); pocv:
# pilot-operated check valves, each piloted by the other line; pvlh:
# proportional load-hold valves commanded by the controller. The controller
# reads the concept from here; switch it with --set plant.load_hold.concept=pvlh.
load_hold:
  concept: none
  valve_flow_coefficient: {value: 1.491e-6, unit: m^3/(s*Pa^0.5), status: assumed, ref: P, note: "40 L/min at 2 bar: sized like the tubes, no restriction when open (paper section 9)"}
  valve_time_constant: {value: 0.03, unit: s, status: assumed, ref: PM, note: "seat-type proportional valve of this size, first-order spool lag"}
  valve_seat_overlap: {value: 0.05, unit: "1", status: assumed, ref: PM, note: "spool travel before the seat lifts: shut without leakage 3 time constants after a close command"}
  pilot_ratio: {value: 3.0, unit: "1", status: assumed, ref: PM, note: "POCV pilot-to-seat area ratio, 3:1 to 4:1 typical"}
  pilot_time_constant: {value: 0.01, unit: s, status: assumed, ref: PM, note: "POCV pilot piston behind its damping orifice, first-order lag"}

# A workpiece in the piston's path (a press-fit): a one-sided spring-damper
# the piston meets when extending past `position`; stiffness 0 = none (the
# bench as built). configs/scenarios/press-fit.yaml sets one.
contact:
  position: {value: 0.40, unit: m, status: design, ref: PM, note: "where the piston meets the workpiece"}
  stiffness: {value: 0.0, unit: N/m, status: design, ref: PM, note: "0: no workpiece; press-fit: 5e7 N/m (assumed: a C-frame press, fixture and bushing, 1e7..1e8 N/m)"}
  damping: {value: 0.0, unit: N*s/m, status: design, ref: PM, note: "press-fit: 7.3e4 N*s/m, damping ratio 0.2 with the moving mass on 5e7 N/m (assumed)"}

integration:
  step: {value: 2.5e-4, unit: s, status: design, ref: PM, note: "docs/plant-model.md, Integration: RK4 stable to 0.6 ms here"}
