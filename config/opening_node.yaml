# Defaults of opening_node: the model inputs (the paper's validation case, Tables 1 and 2)
# and the node settings, in ROS 2 params-file format. `/**/parafoil_opening` matches the node
# in any namespace:
#   opening_node --ros-args -r __ns:=/parafoil --params-file config/opening_node.yaml
# Values are doubles: write 200.0, not 200. test/test_node_session.py keeps this file equal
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
    update_rate_hz: 100.0  # Hz, [1, 1000]
    real_time_factor: 1.0  # 1, [0.01, 100]
    glide_duration_s: 10.0  # s, [0.1, 600]
    publish_clock: false
    frame_id: map
