<?xml version="1.0" encoding="UTF-8" ?>
<!-- The suite's Fast DDS 3.x profile (Kilted; FASTDDS_DEFAULT_PROFILES_FILE, test/conftest.py):
     the same setting as writers_fastdds2.xml in the 3.x schema (heartbeat_period). Reliable
     writers send a heartbeat every 50 ms instead of every 3 s, so a wait_for_all_acked takes
     milliseconds, not up to 3 s a sample. The ROS QoS of every writer is still rmw's. -->
<profiles xmlns="http://www.eprosima.com">
  <data_writer profile_name="parafoil_sim_suite_writer" is_default_profile="true">
    <times>
      <heartbeat_period><sec>0</sec><nanosec>50000000</nanosec></heartbeat_period>
    </times>
  </data_writer>
</profiles>
