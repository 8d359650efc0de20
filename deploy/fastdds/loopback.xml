<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS 2.x on the loopback interface only, the counterpart of deploy/cyclonedds/loopback.xml: a Fast DDS
     program (or ROS 2's rmw_fastrtps) beside coop on one host. Load it with
     FASTRTPS_DEFAULT_PROFILES_FILE=<this file> (Fast DDS 2.9 reads only that name; 3.x: FASTDDS_DEFAULT_PROFILES_FILE).
     Without it Fast DDS multicasts discovery on every interface and adds shared memory (docs/interop.md). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>coop_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
        <!-- the initial peers reach participants 0..100 on 127.0.0.1, as Cyclone's MaxAutoParticipantIndex
             (the default, 4, left a coop participant with a higher index undiscovered for a second) -->
        <maxInitialPeersRange>100</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="coop_loopback" is_default_profile="true">
      <rtps>
        <!-- no shared memory, no UDP on every interface: only the transport above -->
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports><transport_id>coop_udp_loopback</transport_id></userTransports>
        <builtin>
          <metatrafficUnicastLocatorList><locator><udpv4><address>127.0.0.1</address></udpv4></locator></metatrafficUnicastLocatorList>
          <initialPeersList><locator><udpv4><address>127.0.0.1</address></udpv4></locator></initialPeersList>
        </builtin>
        <defaultUnicastLocatorList><locator><udpv4><address>127.0.0.1</address></udpv4></locator></defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
