<?xml version="1.0" encoding="UTF-8" ?>
<!-- The suite's Fast DDS 2.x profile (Jazzy; FASTRTPS_DEFAULT_PROFILES_FILE, test/conftest.py):
     reliable writers send a heartbeat every 50 ms instead of every 3 s (Fast DDS's default),
     so that a publisher's wait_for_all_acked, which waits for the reader's acknowledgement of
     a heartbeat, takes milliseconds, not up to 3 s a sample. Nothing else is changed: the ROS
     QoS of every writer (reliability, history, depth, durability) is still rmw's. -->
<profiles xmlns="http://www.eprosima.com">
  <data_writer profile_name="parafoil_sim_suite_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
