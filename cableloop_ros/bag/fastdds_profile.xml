<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS participant profile of cableloop's own processes (the suite and its recorder),
     applied through FASTRTPS_DEFAULT_PROFILES_FILE only when the user has set no profile file
     (cableloop_ros/bag/transport.py). Fast DDS's defaults give each participant a 512 KiB
     shared-memory segment for what it publishes and 512 descriptors for what it receives. At
     10x the suite's rates (50 000 messages/s) that is 10-70 ms of slack: when the recorder
     process is descheduled longer on a busy 2-core machine, the publisher finds its segment
     full, the sample is lost for shared memory, and the publisher's keep-last history (depth
     10) no longer holds it when the reader asks for a resend. Measured (benchmarks/
     bench_recorder.py): 9-46 % of the messages lost at 10x without this profile (varying with
     the load), none with it.
     8 MiB and 16384 descriptors hold about half a second at 10x. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>cableloop_shm</transport_id>
      <type>SHM</type>
      <segment_size>8388608</segment_size>
      <port_queue_capacity>16384</port_queue_capacity>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>cableloop_udp</transport_id>
      <type>UDPv4</type>
      <!-- applied only with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: loopback only, as that
           range promises (transport.py) -->
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <receiveBufferSize>16777216</receiveBufferSize>
      <sendBufferSize>1048576</sendBufferSize>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="cableloop" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>cableloop_shm</transport_id>
        <transport_id>cableloop_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
