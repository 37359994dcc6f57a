# Defaults of opening_node: the model inputs (the paper's validation case, Tables 1 and 2)
# and the node settings, in ROS 2 params-file format. `/**/parafoil_opening` matches the node
# in any namespace:
#   opening_node --ros-args -r __ns:=/parafoil --params-file config/opening_node.yaml
# An integer is taken as a double (250 is 250.0). test/test_node_session.py keeps this file equal
# to the model's INPUT_SPECS.
/**/parafoil_opening:
  ros__parameters:
    load_mass_kg: 200.0  # kg, [1, 20000]
    parafoil_mass_kg: 0.0  # kg, [0, 2000]
    canopy_area_m2: 60.0  # m^2, [0.5, 2000]
    deploy_speed_mps: 40.0  # m/s, [10, 300]
    deploy_altitude_m: 530.0  # m, [0, 20000]
    deploy_angle_deg: 3.0  # deg, [-60, 90]
    drag_area_initial_ratio: 0.0033333333333333335  # 1, (0, 0.1]
    drag_area_spread_ratio: 0.8  # 1, (0, 2]
    drag_area_full_ratio: 0.21  # 1, [0.05, 2]
    lift_area_full_ratio: 0.58  # 1, [0, 1.5]
    lambda_initial: 5.0  # 1, [0.5, 50]
    lambda_filling: 1.8  # 1, [0.1, 50]
    inflation_exponent: 1.0  # 1, [0.25, 8]
    # The guided descent (docs/steering.md): typical of a cargo ram-air canopy, not of a
    # given one; fit them from one flight.
    max_bank_deg: 20.0  # deg, [0, 45]
    bank_time_constant_s: 1.0  # s, [0.05, 10]
    brake_drag_gain: 1.0  # 1, [0, 5]
    brake_lift_gain: 0.4  # 1, [0, 3]
    ground_altitude_m: 0.0  # m, [0, 9000], not above deploy_altitude_m
    update_rate_hz: 100.0  # Hz, [1, 1000]
    real_time_factor: 1.0  # 1, [0.01, 100]
    glide_duration_s: 10.0  # s, [0.1, 3600]
    publish_clock: false
    frame_id: map
    # Telemetry for a GNC stack (imu, riser_force, static_pressure, fix): deploy point (PX4
    # SITL home), heading through the air, constant wind (moves the ground position only)
    # and seeded sensor noise (off by default; standard deviations below).
    deploy_latitude_deg: 47.397742  # deg, (-90, 90)
    deploy_longitude_deg: 8.545594  # deg, [-180, 180]
    track_heading_deg: 0.0  # deg clockwise from north, [0, 360)
    wind_east_mps: 0.0  # m/s, towards east
    wind_north_mps: 0.0  # m/s, towards north
    imu_accel_noise_mps2: 0.05  # m/s^2, [0, inf)
    imu_gyro_noise_radps: 0.005  # rad/s, [0, inf)
    pressure_noise_pa: 10.0  # Pa, [0, inf)
    gnss_horizontal_noise_m: 2.5  # m, [0, inf)
    gnss_vertical_noise_m: 5.0  # m, [0, inf)
    sensor_noise: false
    noise_seed: 0
