# Parameter defaults of the recorder (`recorder --ros-args --params-file config/recorder.yaml`).
# Topic names are relative: with `-r __ns:=/parafoil` they resolve to /parafoil/velocity etc.
/**:
  ros__parameters:
    # topics, types, transient_local_topics: by default the node's topic contract
    # (parafoil_sim/topics.py): the five state topics and the GNC telemetry (imu, riser_force,
    # static_pressure, fix, /diagnostics), phase latched. To record fewer, list them, e.g.:
    # topics: [odometry, imu, phase]
    # types: [nav_msgs/msg/Odometry, sensor_msgs/msg/Imu, std_msgs/msg/String]
    # transient_local_topics: [phase]    # latched: subscribed transient local
    output_dir: logs            # a new timestamped file per run; never overwrites one
    file_prefix: parafoil
    compression: zstd           # zstd, lz4 or none (chunk compression)
    flush_period_s: 0.5         # s; the most data a SIGKILL, power loss or full disk costs
    fsync: true                 # fsync at every flush (power loss)
    chunk_size_bytes: 1048576   # bytes; a chunk also closes at every flush; free space needed
    history_depth: 1000         # messages per topic queued between DDS and the executor
