<?xml version="1.0" encoding="UTF-8"?>
<!-- Robots on WiFi, where multicast is unreliable: no multicast, a unicast peer list of every host of the
     team. Replace the interface and the addresses with the robots' and the host's. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="wlan0"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <SPDPInterval>1s</SPDPInterval>
      <LeaseDuration>3s</LeaseDuration>
      <Peers>
        <Peer Address="robot1.local"/>
        <Peer Address="robot2.local"/>
        <Peer Address="host.local"/>
      </Peers>
    </Discovery>
    <!-- a reliable writer's heartbeat every 10 ms while a sample is unacknowledged (Cyclone's default 100 ms):
         a lost sample is repaired within a fraction of the 100 ms period instead of a period later
         (docs/deploy.md, "Delay and loss": 10 ms one way and 2 % loss, 9-12 periods short of a command in 200
         with the default, none with this) -->
    <Internal>
      <HeartbeatInterval min="5ms" minsched="5ms" max="100ms">10ms</HeartbeatInterval>
    </Internal>
  </Domain>
</CycloneDDS>
