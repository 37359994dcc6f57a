# The Sobol study of the maximum opening force (`sobol_study --config config/sobol.yaml`).
# Bounds and distributions of the paper's Table 4: five inputs, each uniform on its range.
# Any subset of the model inputs may be listed under `inputs` (names and units as in
# docs/model.md); every other input is held at its default or at the value under `fixed`.
inputs:
  load_mass_kg:       {distribution: uniform, lower: 1000.0, upper: 4000.0}   # kg
  canopy_area_m2:     {distribution: uniform, lower: 100.0,  upper: 400.0}    # m^2
  deploy_speed_mps:   {distribution: uniform, lower: 50.0,   upper: 80.0}     # m/s
  deploy_altitude_m:  {distribution: uniform, lower: 100.0,  upper: 7000.0}   # m
  deploy_angle_deg:   {distribution: uniform, lower: 30.0,   upper: 90.0}     # deg below horizon
# Inputs held at a value other than their default (docs/model.md), e.g. {inflation_exponent: 2}
fixed: {}
samples: 4096              # N, base samples (a power of two for SALib's Sobol' sequence)
seed: 1                    # sampling seed; the bootstrap uses seed + 1
num_resamples: 100         # bootstrap resamples for the confidence intervals
conf_level: 0.95           # confidence level of S1_conf, ST_conf
glide_duration_s: 10.0     # simulated time after full opening, s, as for the node
