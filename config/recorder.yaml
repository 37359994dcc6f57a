# Parameter defaults of the recorder (`recorder --ros-args --params-file config/recorder.yaml`).
# Topic names are relative: with `-r __ns:=/parafoil` they resolve to /parafoil/velocity etc.
/**:
  ros__parameters:
    topics: [velocity, trajectory_angle, opening_force, odometry, phase]
    types:
      - std_msgs/msg/Float64
      - std_msgs/msg/Float64
      - std_msgs/msg/Float64
      - nav_msgs/msg/Odometry
      - std_msgs/msg/String
    output_dir: logs            # a new timestamped file per run; never overwrites one
    file_prefix: parafoil
    compression: zstd           # zstd, lz4 or none (chunk compression)
    flush_period_s: 0.5         # s; the most data a SIGKILL or power loss can cost
    fsync: true                 # fsync at every flush (power loss)
    chunk_size_bytes: 1048576   # bytes; a chunk also closes at every flush
    history_depth: 1000         # messages per topic queued between DDS and the executor
