# landing_dispersion: where the loads land around the target, guided and unguided, on the
# same draws (docs/dispersion.md). The distributions are those of every study (docs/sobol.md).
samples: 100
seed: 0
controller: parafoil_sim.guidance.controller:HomingController  # or your own module:Class
control_rate_hz: 10.0
glide_duration_s: 600.0
sensor_noise: true
descent_model: point_mass  # or rigid_body (docs/rigid_body.md); --descent-model overrides
# The nominal drop: the release point (the node's default, PX4 SITL home), the heading, the
# wind and the target, 420 m east and 430 m south of the release point.
telemetry:
  deploy_latitude_deg: 47.397742
  deploy_longitude_deg: 8.545594
  track_heading_deg: 0.0
  wind_east_mps: 2.0
  wind_north_mps: 1.0
  target_latitude_deg: 47.39387434908237
  target_longitude_deg: 8.551157669755634
# wind_profile: winds.csv  # optional: altitude_m, east_mps, north_mps (relative to this file)
scatter:
  wind_scale: {uniform: [0.5, 1.5]}         # the forecast wind's speed off by up to 50 %
  wind_rotation_deg: {normal: [0.0, 30.0]}  # and its direction by 30 deg (one sigma)
  release_east_error_m: {normal: [0.0, 150.0]}
  release_north_error_m: {normal: [0.0, 150.0]}
  heading_error_deg: {uniform: [-180.0, 180.0]}  # the load's heading at release is unknown
inputs:
  load_mass_kg: {normal: [200.0, 10.0]}
fixed:
  deploy_altitude_m: 1000.0
