# The spread between machines of one build, for `svsdp sweep` (docs/sweep.md):
# the controller is designed on the nominal plant (configs/plant.yaml) and
# each sample runs on a plant drawn from these ranges.
#
# Every entry: distribution (uniform | log-uniform | normal | tied), its
# bounds low/high (normal: mean, std as well, truncated to low/high), unit
# (must be the key table's), ref, note. Bounds are absolute, in the unit;
# the note gives the nominal value and the factor they come from.
# ref:  SW = the robustness-sweep issue (the spread of parameters between machines)
#       PY = configs/plant.yaml (a relation stated there)

description: "Machine-to-machine spread of the SvSDP bench plant, and a static load"

plant:
  fluid.bulk_modulus_oil: {distribution: uniform, low: 5.25e8, high: 9.75e8, unit: Pa, ref: SW,
                           note: "7.5e8 Pa nominal, +-30 %"}
  fluid.air_fraction: {distribution: log-uniform, low: 0.0021, high: 0.021, unit: "1", ref: SW,
                       note: "0.007 nominal, x0.3 .. x3"}
  pumps.p1_leakage: {distribution: log-uniform, low: 0.5e-12, high: 2.0e-12, unit: m^3/(s*Pa), ref: SW,
                     note: "1.0e-12 nominal, x0.5 .. x2"}
  pumps.p2_leakage: {distribution: log-uniform, low: 0.345e-12, high: 1.38e-12, unit: m^3/(s*Pa), ref: SW,
                     note: "0.69e-12 nominal, x0.5 .. x2"}
  pumps.p3_leakage: {distribution: log-uniform, low: 0.44e-12, high: 1.76e-12, unit: m^3/(s*Pa), ref: SW,
                     note: "0.88e-12 nominal, x0.5 .. x2"}
  cylinder.leakage: {distribution: uniform, low: 0.0, high: 5.0e-13, unit: m^3/(s*Pa), ref: SW,
                     note: "0 nominal (none measured): a worn seal up to 5e-13"}
  mechanics.coulomb_friction: {distribution: uniform, low: 1218.56, high: 2263.04, unit: N, ref: SW,
                               note: "1740.8 N nominal, +-30 %"}
  mechanics.stribeck_friction: {distribution: tied, to: mechanics.coulomb_friction, offset: 50.0, unit: N, ref: PY,
                                note: "the Stribeck peak stays 50 N above the Coulomb friction (F_S = F_C + 50 N)"}
  mechanics.viscous_friction: {distribution: uniform, low: 4536.0, high: 8424.0, unit: N*s/m, ref: SW,
                               note: "6480 N*s/m nominal, +-30 %"}
  mechanics.moving_mass: {distribution: uniform, low: 526.4, high: 789.6, unit: kg, ref: SW,
                          note: "658 kg nominal, +-20 %"}
  drive.natural_frequency: {distribution: uniform, low: 527.786, high: 980.174, unit: rad/s, ref: SW,
                            note: "753.98 rad/s (120 Hz) nominal, +-30 %"}
  drive.damping: {distribution: uniform, low: 0.35, high: 0.7, unit: "1", ref: SW,
                  note: "0.5 nominal"}
  valve.natural_frequency: {distribution: uniform, low: 93.31, high: 173.29, unit: rad/s, ref: SW,
                            note: "133.3 rad/s nominal, +-30 %"}
  valve.flow_coefficient: {distribution: uniform, low: 1.152e-7, high: 1.728e-7, unit: m^3/(s*Pa^0.5), ref: SW,
                           note: "1.44e-7 nominal, +-20 %"}

scenario:
  load_force: {distribution: uniform, low: -2.0e4, high: 2.0e4, unit: N, ref: SW,
               note: "a static load for the whole run, -20 kN .. +20 kN (the scenario's own load table is replaced)"}
