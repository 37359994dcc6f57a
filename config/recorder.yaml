# Parameter defaults of the recorder (`recorder --ros-args --params-file config/recorder.yaml`).
# Topic names are relative: with `-r __ns:=/parafoil` they resolve to /parafoil/velocity etc.
/**:
  ros__parameters:
    # topics and types are left out, so the recorder records its defaults: the node's topic
    # contract (parafoil_sim/topics.py), the five state topics and the GNC telemetry (imu,
    # riser_force, static_pressure, fix, /diagnostics). To record fewer, list them:
    #   topics: [odometry, imu]
    #   types: [nav_msgs/msg/Odometry, sensor_msgs/msg/Imu]
    output_dir: logs            # a new timestamped file per run; never overwrites one
    file_prefix: parafoil
    compression: zstd           # zstd, lz4 or none (chunk compression)
    flush_period_s: 0.5         # s; the most data a SIGKILL or power loss can cost
    fsync: true                 # fsync at every flush (power loss)
    chunk_size_bytes: 1048576   # bytes; a chunk also closes at every flush
    history_depth: 1000         # messages per topic queued between DDS and the executor
