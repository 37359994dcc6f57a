# design_loads: a reefed design and its failure case. The shipped case's scatter
# (config/design_loads.yaml) on the validation canopy held reefed at a tenth of its area for
# 3 s (docs/model.md, "The reefed stage"), and a reefing cutter that fires at line stretch
# in 1 % of the drops: such a drop opens unreefed (r = t_r = 0). docs/design_loads.md,
# "A failure study", shows the run with and without it.
inputs:
  load_mass_kg: {normal: [200.0, 4.0]}
  deploy_speed_mps: {truncnorm: [40.0, 2.0, 34.0, 46.0]}
  deploy_altitude_m: {uniform: [430.0, 630.0]}
  deploy_angle_deg: {triangular: [0.0, 3.0, 10.0]}
fixed:
  canopy_area_m2: 60.0
  reefing_drag_area_ratio: 0.1
  reefing_duration_s: 3.0
# The study's failures: each drop draws each one with its probability ({bernoulli: [p]},
# from a generator spawned from the seed's). reefing_skipped: the reefed stage skipped.
# Remove the section (or set p to 0) for the design without its failure case.
failures:
  reefing_skipped: {bernoulli: [0.01]}
samples: 100000
seed: 0
limit_load_n: 10000.0
