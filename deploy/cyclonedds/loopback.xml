<?xml version="1.0" encoding="UTF-8"?>
<!-- coop's default Cyclone DDS profile: every participant on this host, on the loopback interface only
     (docs/toolchain.md: the machines' other interface leads outside). No multicast on lo: unicast discovery to
     localhost, with room for 100 participants on one host (the default caps it at 10). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="localhost"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
