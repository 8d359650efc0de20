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
  </Domain>
</CycloneDDS>
