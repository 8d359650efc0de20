<?xml version="1.0" encoding="UTF-8"?>
<!-- Robots and host on one wired LAN with multicast: SPDP multicast discovery on the named interface.
     Replace eth0 with the robots' interface. Faster rediscovery after a link drop (docs/toolchain.md: 25 ms with
     a 1 s SPDP interval and a 3 s lease, against 7.6 s with the defaults). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="eth0" multicast="true"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Discovery>
      <SPDPInterval>1s</SPDPInterval>
      <LeaseDuration>3s</LeaseDuration>
    </Discovery>
  </Domain>
</CycloneDDS>
