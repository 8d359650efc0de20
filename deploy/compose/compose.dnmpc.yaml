# The decentralized NMPC's controllers for compose.yaml: one agent per robot (docker compose -f compose.yaml
# -f compose.dnmpc.yaml ...; run.sh picks it from the scenario's scheme).
x-participant: &participant
  image: localhost/coop:latest
  networks: [team]
  environment:
    CYCLONEDDS_URI: file:///etc/coop/cyclonedds/lan-multicast.xml
  volumes:
    - ${COOP_SCENARIO_FILE:?set COOP_SCENARIO_FILE to the mission's scenario}:/mission.yaml:ro

services:
  agent-1:
    <<: *participant
    command: coop-agent --scenario /mission.yaml --domain 42 --start-timeout 120 --agent 1
  agent-2:
    <<: *participant
    command: coop-agent --scenario /mission.yaml --domain 42 --start-timeout 120 --agent 2
