# The centralized NMPC's controller for compose.yaml (docker compose -f compose.yaml -f compose.cnmpc.yaml ...;
# run.sh picks it from the scenario's scheme).
x-participant: &participant
  image: localhost/coop:latest
  networks: [team]
  environment:
    CYCLONEDDS_URI: file:///etc/coop/cyclonedds/lan-multicast.xml
  volumes:
    - ${COOP_SCENARIO_FILE:?set COOP_SCENARIO_FILE to the mission's scenario}:/mission.yaml:ro

services:
  cnmpc:
    <<: *participant
    command: coop-cnmpc --scenario /mission.yaml --domain 42 --start-timeout 120
