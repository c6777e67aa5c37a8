<?xml version="1.0" encoding="UTF-8" ?>
<!-- ship-bridge's Fast DDS profile (ship_msgs.rosenv.configure points FASTRTPS_DEFAULT_PROFILES_FILE here unless the user
     names a profile of their own). Only the writers' heartbeat period: Fast DDS's default is 3 s, and a reliable writer
     whose last samples went out without a piggybacked heartbeat waits for the next periodic one before its readers
     acknowledge them (measured here: one message, wait_for_all_acked 2.0-3.0 s; with 50 ms, 0.056 s). A node's exit
     waits for those acknowledgements, and a lost sample waits for a heartbeat before it is sent again. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="ship_bridge_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
