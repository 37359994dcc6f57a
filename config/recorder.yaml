# Parameter defaults of the recorder (`recorder --ros-args --params-file config/recorder.yaml`).
# Topic names are relative: with `-r __ns:=/parafoil` they resolve to /parafoil/velocity etc.
/**:
  ros__parameters:
    # topics, types, transient_local_topics: by default the node's topics, from the one table
    # in parafoil_sim/recorder/recorder_node.py (DEFAULT_TOPICS). To record others, e.g.:
    # topics: [velocity, phase]
    # types: [std_msgs/msg/Float64, std_msgs/msg/String]
    # transient_local_topics: [phase]    # latched: subscribed transient local
    output_dir: logs            # a new timestamped file per run; never overwrites one
    file_prefix: parafoil
    compression: zstd           # zstd, lz4 or none (chunk compression)
    flush_period_s: 0.5         # s; the most data a SIGKILL, power loss or full disk costs
    fsync: true                 # fsync at every flush (power loss)
    chunk_size_bytes: 1048576   # bytes; a chunk also closes at every flush; free space needed
    history_depth: 1000         # messages per topic queued between DDS and the executor
