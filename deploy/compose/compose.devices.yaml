# The robot side for compose.yaml, through simulated devices (run.sh --devices simulated): the sim hosts each
# robot's ArbotiX + servos and base board behind TCP ports and a QTM server on port 22223, as a serial device
# server and the lab's capture PC would; each robot's coop-actuator and the capture's coop-mocap are their own
# containers, with the files `coop simulated-devices --host sim` wrote into COOP_DEVICES_DIR (robot-<id>.yaml,
# their devices tcp://sim:4<id>1 and 4<id>2, and mocap.yaml). For the thesis' two robots (agents 1 and 2).
x-participant: &participant
  image: localhost/coop:latest
  networks: [team]
  environment:
    CYCLONEDDS_URI: file:///etc/coop/cyclonedds/lan-multicast.xml
  volumes:
    - ${COOP_SCENARIO_FILE:?set COOP_SCENARIO_FILE to the mission's scenario}:/mission.yaml:ro
    - ${COOP_DEVICES_DIR:?set COOP_DEVICES_DIR to the devices' files}:/devices:ro

services:
  sim:
    command: coop-sim --scenario /mission.yaml --domain 42 --start-timeout 120 --devices-dir /devices --qtm-port 22223
    volumes:
      - ${COOP_DEVICES_DIR:?set COOP_DEVICES_DIR to the devices' files}:/devices
  mocap:
    <<: *participant
    command: coop-mocap --scenario /mission.yaml --domain 42 --start-timeout 120 --config /devices/mocap.yaml
  actuator-1:
    <<: *participant
    command: coop-actuator --scenario /mission.yaml --domain 42 --start-timeout 120 --robot /devices/robot-1.yaml --exit-on-stop
  actuator-2:
    <<: *participant
    command: coop-actuator --scenario /mission.yaml --domain 42 --start-timeout 120 --robot /devices/robot-2.yaml --exit-on-stop
