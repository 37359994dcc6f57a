# Defaults of opening_node: the model inputs (the paper's validation case, Tables 1 and 2)
# and the node settings, in ROS 2 params-file format. `/**/parafoil_opening` matches the node
# in any namespace:
#   opening_node --ros-args -r __ns:=/parafoil --params-file config/opening_node.yaml
# An integer is taken as a double (250 is 250.0). test/node/test_node_session.py keeps this file equal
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
    # The snatch at line stretch (docs/model.md): 0 m/s is none; a snatch needs
    # parafoil_mass_kg > 0.
    snatch_speed_mps: 0.0  # m/s, [0, 50]
    line_stiffness_n_per_m: 1000000.0  # N/m, [10000, 1e+08]
    line_damping_ratio: 0.1  # 1, [0, 0.9]
    # The reefed stage (docs/model.md): r = t_r = 0 is none; one without the other is
    # refused, and r lies strictly between the initial and the spread drag area ratios.
    reefing_drag_area_ratio: 0.0  # 1, [0, 2)
    reefing_duration_s: 0.0  # s, [0, 120]
    lambda_disreef: 5.0  # 1, [0.5, 50]
    # The rigid-body descent (docs/rigid_body.md): used by descent_model rigid_body only.
    aspect_ratio: 2.35  # 1, [1, 5]
    line_length_ratio: 0.5319  # 1, [0.2, 2]
    payload_drag_area_ratio: 0.128  # 1, [0, 1]
    apparent_mass: 1.0  # 1, [0, 1]
    CL0: 0.24  # 1, [-0.5, 1]
    CLa: 2.14  # 1, [0.5, 6]
    CLds: 0.167  # 1, [-1, 1]
    CD0: 0.12  # 1, [0.03, 1]
    CDa2: 0.33  # 1, [0, 5]
    CDds: 0.043  # 1, [0, 1]
    CYb: -0.23  # 1, [-2, 0]
    Clp: -0.84  # 1, [-5, -0.01]
    Clda: -0.005  # 1, [-0.1, 0.1]
    Cm0: 0.1  # 1, [-0.5, 0.5]
    Cma: -0.72  # 1, [-5, 0]
    Cmq: -1.49  # 1, [-10, 0]
    Cnr: -0.27  # 1, [-2, -0.01]
    Cnda: 0.0115  # 1, [0, 0.1]
    update_rate_hz: 100.0  # Hz, [1, 1000]
    real_time_factor: 1.0  # 1, [0.01, 100]
    glide_duration_s: 10.0  # s, [0.1, 3600]
    publish_clock: false
    frame_id: map
    # The descent after full opening: point_mass or rigid_body (docs/node.md, "Rigid-body mode")
    descent_model: point_mass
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
    gnss_velocity_noise_mps: 0.1  # m/s, [0, inf), fix_velocity east, north, up each
    # The local magnetic field of `mag`: WMM2025 at PX4 SITL home, epoch 2026.0 (docs/node.md).
    magnetic_declination_deg: 3.5  # deg, east of true north, (-180, 180]
    magnetic_inclination_deg: 63.5  # deg, below the horizon, [-90, 90]
    magnetic_field_ut: 48.4  # uT, [20, 70]
    mag_noise_ut: 0.4  # uT, [0, inf)
    sensor_noise: false
    noise_seed: 0
    # Read once, at start: how long the node watches the graph for a live node of its own name
    # before it serves anything (one node per namespace); 0 skips the watch.
    twin_watch_s: 5.0  # s, [0, 60]
    # A wind profile by altitude instead of the constant wind (three double arrays of one
    # length, altitudes strictly increasing). Empty by default; a ROS params file cannot hold
    # an empty list, so the default is this comment:
    # wind_profile_altitudes_m: [0.0, 300.0, 600.0]  # m
    # wind_profile_east_mps: [2.0, 5.0, 8.0]  # m/s, towards east
    # wind_profile_north_mps: [0.0, -1.0, -3.0]  # m/s, towards north
    # The landing target: NaN (.nan) for none; with both set the landing summary has the miss
    # distance and its bearing from the target.
    target_latitude_deg: .nan  # deg, (-90, 90), or .nan
    target_longitude_deg: .nan  # deg, [-180, 180], or .nan
