# The simulated deployment: every participant its own container on an internal network (no route out), as the
# robots and the host of a team would be (docs/deploy.md, "Compose"). For `podman-compose` and `docker compose`;
# deploy/compose/run.sh SCENARIO OUT runs it. Set COOP_SCENARIO_FILE (the mission, mounted read-only) and
# COOP_RUNS_DIR (where the recorder writes the run); the controllers come with a second file:
# `-f compose.yaml -f compose.dnmpc.yaml` (the two agents) or `-f compose.yaml -f compose.cnmpc.yaml`.
# The Cyclone profile is the shipped LAN one: multicast discovery on eth0, which an internal network carries
# once the interface is named.
x-participant: &participant
  image: localhost/coop:latest
  networks: [team]
  environment:
    CYCLONEDDS_URI: file:///etc/coop/cyclonedds/lan-multicast.xml
  volumes:
    - ${COOP_SCENARIO_FILE:?set COOP_SCENARIO_FILE to the mission's scenario}:/mission.yaml:ro

services:
  recorder:
    <<: *participant
    command: coop record --scenario /mission.yaml --domain 42 --runs-dir /runs --start-timeout 120
    volumes:
      - ${COOP_SCENARIO_FILE:?set COOP_SCENARIO_FILE to the mission's scenario}:/mission.yaml:ro
      - ${COOP_RUNS_DIR:?set COOP_RUNS_DIR to where the run goes}:/runs
  sim:
    <<: *participant
    command: coop-sim --scenario /mission.yaml --domain 42 --start-timeout 120

networks:
  team:
    internal: true
