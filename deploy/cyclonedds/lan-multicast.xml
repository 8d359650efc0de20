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
    <!-- a reliable writer's heartbeat every 10 ms while a sample is unacknowledged (Cyclone's default 100 ms):
         a lost sample is repaired within a fraction of the 100 ms period instead of a period later
         (docs/deploy.md, "Delay and loss": 10 ms one way and 2 % loss, 9-12 periods short of a command in 200
         with the default, none with this) -->
    <Internal>
      <HeartbeatInterval min="5ms" minsched="5ms" max="100ms">10ms</HeartbeatInterval>
    </Internal>
  </Domain>
</CycloneDDS>
