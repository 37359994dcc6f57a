# Parameter defaults of the recorder (`recorder --ros-args --params-file config/recorder.yaml`).
# Written from parafoil_sim/recorder/settings.py (SETTINGS); a test checks that they agree.
# Topic names are relative: with `-r __ns:=/parafoil` they resolve to /parafoil/velocity etc.
/**:
  ros__parameters:
    # topics, types, transient_local_topics: by default the node's topic contract
    # (parafoil_sim/topics.py): velocity, trajectory_angle, opening_force, odometry, phase, imu,
    # riser_force, static_pressure, fix, /diagnostics, brake_state, fix_velocity, mag, path,
    # landing; phase latched. To record fewer, list them, e.g.:
    # topics: [odometry, imu, phase]
    # types: [nav_msgs/msg/Odometry, sensor_msgs/msg/Imu, std_msgs/msg/String]
    # transient_local_topics: [phase]
    # directory of the recordings (~ is the home directory), created if missing; a new timestamped
    # file per run, never overwriting one
    output_dir: logs
    # file name prefix, before the UTC time stamp
    file_prefix: parafoil
    # zstd, lz4 or none: chunk compression
    compression: zstd
    # [0.01, 1] s: period of the flush to disk: the most data a SIGKILL, power loss or full disk
    # costs
    flush_period_s: 0.5
    # fsync at every flush, so flushed data survives a power loss
    fsync: true
    # [1024, 1073741824] bytes: uncompressed chunk size after which a chunk closes between flushes;
    # the free space needed at start
    chunk_size_bytes: 1048576
    # [1, 1000000] messages: subscription queue depth per topic, between DDS and the recorder
    history_depth: 1000
