# The Sobol study of the maximum opening force (`sobol_study --config config/sobol.yaml`).
# Bounds and distributions of the paper's Table 4: five inputs, each uniform on its range.
# Any subset of the model inputs may be listed under `inputs` (names and units as in
# docs/model.md), each with one distribution in the input's own unit, the schema of
# config/design_loads.yaml: uniform: [low, high], normal: [mean, std],
# truncnorm: [mean, std, low, high], lognormal: [mu, sigma] (of the log),
# triangular: [low, mode, high]. Every other input is held at its default or at the value
# under `fixed`.
inputs:
  load_mass_kg:       {uniform: [1000.0, 4000.0]}   # kg
  canopy_area_m2:     {uniform: [100.0, 400.0]}     # m^2
  deploy_speed_mps:   {uniform: [50.0, 80.0]}       # m/s
  deploy_altitude_m:  {uniform: [100.0, 7000.0]}    # m
  deploy_angle_deg:   {uniform: [30.0, 90.0]}       # deg below horizon
# Inputs held at a value other than their default (docs/model.md), e.g. {inflation_exponent: 2}
fixed: {}
samples: 4096              # N, base samples (a power of two for SALib's Sobol' sequence)
seed: 1                    # sampling seed; the bootstrap uses seed + 1
num_resamples: 100         # bootstrap resamples for the confidence intervals
conf_level: 0.95           # confidence level of S1_conf, ST_conf
glide_duration_s: 10.0     # simulated time after full opening, s, as for the node
