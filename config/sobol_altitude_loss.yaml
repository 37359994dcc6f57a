# The Sobol study of the altitude a drop costs (`sobol_study --config
# config/sobol_altitude_loss.yaml --output altitude_loss_opening_m,altitude_loss_to_glide_m`):
# the paper's Table 4 (config/sobol.yaml) with the deploy altitudes raised to 1000 m and a
# 60 s glide window. Sobol indices need a value for every drop: in the Table 4 box a heavy,
# steep drop takes up to 35 s and 640 m to settle in its glide, so from 100 m some land first
# and a 10 s window leaves most unsettled (docs/outputs.md).
inputs:
  load_mass_kg:       {uniform: [1000.0, 4000.0]}   # kg
  canopy_area_m2:     {uniform: [100.0, 400.0]}     # m^2
  deploy_speed_mps:   {uniform: [50.0, 80.0]}       # m/s
  deploy_altitude_m:  {uniform: [1000.0, 7000.0]}   # m (Table 4: from 100 m)
  deploy_angle_deg:   {uniform: [30.0, 90.0]}       # deg below horizon
# Inputs held at a value other than their default (docs/model.md), e.g. {inflation_exponent: 2}
fixed: {}
samples: 4096              # N, base samples (a power of two for SALib's Sobol' sequence)
seed: 1                    # sampling seed; the bootstrap uses seed + 1
num_resamples: 100         # bootstrap resamples for the confidence intervals
conf_level: 0.95           # confidence level of S1_conf, ST_conf
glide_duration_s: 60.0     # simulated time after full opening, s (Table 4 study: 10 s)
