# design_loads: the paper's validation case (200 kg, 60 m^2, 40 m/s, 530 m, 3 deg) with the
# scatter an airdrop of that system would plausibly see. Each varied input has one
# distribution, in the input's own unit (the schema of every study, config/sobol.yaml too):
#   uniform: [low, high]           normal: [mean, std]
#   truncnorm: [mean, std, low, high]  (a normal cut at low and high)
#   lognormal: [mu, sigma]         (of the natural log of the input)
#   triangular: [low, mode, high]
# A distribution with more than 1e-6 of its probability outside the input's allowed range is
# refused: truncate it instead. Inputs in neither list keep their defaults (the validation
# case ratios, lambdas and n = 1).
inputs:
  # Load mass: weighed, but rigging and ballast vary: +-2 % (1 sigma 4 kg).
  load_mass_kg: {normal: [200.0, 4.0]}
  # Airspeed at line stretch: release speed and the deployment sequence, 1 sigma 2 m/s,
  # cut at +-3 sigma (a release outside 34-46 m/s would be aborted).
  deploy_speed_mps: {truncnorm: [40.0, 2.0, 34.0, 46.0]}
  # Altitude at line stretch: anywhere within +-100 m of the planned 530 m.
  deploy_altitude_m: {uniform: [430.0, 630.0]}
  # Path angle at line stretch: from level to 10 deg below the horizon, most likely 3 deg.
  deploy_angle_deg: {triangular: [0.0, 3.0, 10.0]}
  # Alternatives (uncomment one at a time to see what drives the design load):
  # The inflation time is the least certain input of all: lambda_1 lognormal, median 5,
  # about +-15 % (sigma of the log 0.15):
  # lambda_initial: {lognormal: [1.6094379, 0.15]}
  # The shape of the drag-area law, between the paper's linear law and a quadratic one:
  # inflation_exponent: {uniform: [1.0, 2.0]}
  # A heavier payload class: 180 to 260 kg, most likely 200 kg:
  # load_mass_kg: {triangular: [180.0, 200.0, 260.0]}
fixed:
  # Held inputs (any model input may be listed; the rest keep their defaults).
  canopy_area_m2: 60.0
samples: 100000
seed: 0
# An example limit load, N: the loads report the probability of exceeding it.
limit_load_n: 10000.0
