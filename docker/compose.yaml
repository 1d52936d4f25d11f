# armtwin composed from separate containers, one DDS participant each:
#   twin         twin_service, lockstep: the arm;
#   disturbance  disturbance_service: publishes the training loads to the twin;
#   agent        scripts/run.sh --external-services: once `twinctl wait` sees
#                the twin answer holding the loads (depends_on only orders the
#                starts; nothing sleeps), a short training over DDS under them,
#                twinctl cancel, the paper suite, the report, written to
#                ${ARMTWIN_RUNS}/${ARMTWIN_RUN} on the host, with the twin's
#                status at each stage in its status/;
#   tests        the whole ctest suite in the test image (profile "tests":
#                `docker compose run --rm tests`). podman-compose 1.0.3's `run`
#                starts every other service too unless given --no-deps, and
#                does not pass the exit code on, so test-in-container.sh runs the same image
#                and command with plain `podman run`.
# A fleet (profile "fleet"; none of it starts with the services above):
#   fleet-twin0 ... fleet-twin3
#                four twin_service containers, twins arm0 ... arm3, lockstep;
#   fleet-disturbance
#                one disturbance_service publishing the training loads to each
#                of the four (--twins arm0,arm1,arm2,arm3);
#   fleet-agent  scripts/run.sh --external-services --twins 4: waits for the
#                four twins and their loads, trains on all four at once in
#                lockstep (one learner, one replay buffer), cancels the loads,
#                spreads the paper suite over the four, writes the report to
#                ${ARMTWIN_RUNS}/${ARMTWIN_RUN:-fleet}; its train/metrics.csv
#                says which twin ran each episode (column twin).
#   A twin is three lines (a fleet-twinN service on the x-fleet anchor); to add
#   one, also name it in fleet-disturbance's depends_on and --twins, and raise
#   fleet-agent's --twins N (run.sh's twins are arm0 ... arm{N-1}).
#   docker/compose.discovery.yaml (an override) adds a Fast DDS Discovery
#   Server and makes every fleet service its client, for networks without
#   multicast.
#
# From the repository root (images built first, see docker/test-in-container.sh
# or docs/containers.md):
#   docker compose -f docker/compose.yaml up --abort-on-container-exit --exit-code-from agent
#   podman-compose -f docker/compose.yaml up --no-build --abort-on-container-exit \
#     --exit-code-from agent twin disturbance agent
# The fleet (naming fleet-agent starts it and what it depends on, nothing else):
#   docker compose -f docker/compose.yaml --profile fleet up --abort-on-container-exit \
#     --exit-code-from fleet-agent fleet-agent
#   podman-compose -f docker/compose.yaml up --no-build --abort-on-container-exit \
#     --exit-code-from fleet-agent fleet-agent
# (podman-compose 1.0.3 knows no profiles: it ignores the key and has no
# --profile option, so with it always name the services to start. It leaves
# the other containers running when the agent exits, and its down leaves the
# network: podman-compose -f docker/compose.yaml down, then podman network rm
# docker_default.) With the Discovery Server, add -f docker/compose.discovery.yaml
# after this file.
#
# Transport: the containers are on the project's bridge network, each with its
# own address and IPC namespace, so DDS runs over UDPv4 (ARMTWIN_TRANSPORT=udp:
# unicast, with multicast discovery on the bridge, or the Discovery Server's
# unicast with compose.discovery.yaml). For shared memory, run
# every container with host networking and host IPC and ARMTWIN_TRANSPORT=shm:
# docker compose -f docker/compose.yaml -f docker/compose.host.yaml, or with
# podman, plain `podman run --network host --ipc host` (podman-compose 1.0.3
# cannot do network_mode: host); see docs/containers.md.
#
# Settings (environment or an .env file next to this one):
#   ARMTWIN_DOMAIN          DDS domain id (42)
#   ARMTWIN_TRANSPORT       udp (on the bridge), shm, or default
#   ARMTWIN_TRAIN_SCENARIO  loads to train under (scenarios/all_channels.yaml)
#   ARMTWIN_AGENT_FLAGS     extra run.sh flags of agent and fleet-agent (--quick; e.g.
#                           "--seed 1" trains in full, "--policy models/default.ckpt"
#                           only evaluates)
#   ARMTWIN_RUNS            host directory for the runs volume (../runs)
#   ARMTWIN_RUN             the run's directory in it (compose; fleet for fleet-agent)
#   ARMTWIN_IMAGE           the image of every service but tests (armtwin:runtime)

x-armtwin: &armtwin
  image: ${ARMTWIN_IMAGE:-armtwin:runtime}
  build:
    context: ..
    dockerfile: docker/Dockerfile
    target: runtime
  environment:
    ARMTWIN_TRANSPORT: ${ARMTWIN_TRANSPORT:-udp}

# The fleet's services: the same image, in profile "fleet". Their environment
# is a mapping of their own (not x-armtwin's), so that an override adding to it
# (compose.discovery.yaml) reaches the fleet alone, whatever the compose tool.
x-fleet: &fleet
  <<: *armtwin
  profiles: [fleet]
  environment:
    ARMTWIN_TRANSPORT: ${ARMTWIN_TRANSPORT:-udp}

services:
  twin:
    <<: *armtwin
    command: ["twin_service", "--twin", "arm0", "--domain", "${ARMTWIN_DOMAIN:-42}", "--mode", "lockstep"]

  disturbance:
    <<: *armtwin
    depends_on: [twin]
    command: ["disturbance_service", "--twin", "arm0", "--domain", "${ARMTWIN_DOMAIN:-42}",
              "--scenario", "${ARMTWIN_TRAIN_SCENARIO:-scenarios/all_channels.yaml}"]

  agent:
    <<: *armtwin
    depends_on: [twin, disturbance]
    environment:
      ARMTWIN_TRANSPORT: ${ARMTWIN_TRANSPORT:-udp}
      ARMTWIN_DOMAIN: ${ARMTWIN_DOMAIN:-42}
      ARMTWIN_TRAIN_SCENARIO: ${ARMTWIN_TRAIN_SCENARIO:-scenarios/all_channels.yaml}
      ARMTWIN_AGENT_FLAGS: ${ARMTWIN_AGENT_FLAGS:---quick}
      ARMTWIN_RUN: ${ARMTWIN_RUN:-compose}
    volumes:
      - ${ARMTWIN_RUNS:-../runs}:/runs
    # The flags are split by the shell on purpose.
    command: ["sh", "-c", "exec run.sh --no-install --no-build --build-dir /opt/armtwin --external-services --domain \"$$ARMTWIN_DOMAIN\" --train-scenario \"$$ARMTWIN_TRAIN_SCENARIO\" --out \"/runs/$$ARMTWIN_RUN\" $$ARMTWIN_AGENT_FLAGS"]

  tests:
    image: ${ARMTWIN_TEST_IMAGE:-armtwin:test}
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: test
    profiles: [tests]
    shm_size: 512m

  # --- the fleet (profile "fleet") -------------------------------------------
  fleet-twin0:
    <<: *fleet
    command: ["twin_service", "--twin", "arm0", "--domain", "${ARMTWIN_DOMAIN:-42}", "--mode", "lockstep"]
  fleet-twin1:
    <<: *fleet
    command: ["twin_service", "--twin", "arm1", "--domain", "${ARMTWIN_DOMAIN:-42}", "--mode", "lockstep"]
  fleet-twin2:
    <<: *fleet
    command: ["twin_service", "--twin", "arm2", "--domain", "${ARMTWIN_DOMAIN:-42}", "--mode", "lockstep"]
  fleet-twin3:
    <<: *fleet
    command: ["twin_service", "--twin", "arm3", "--domain", "${ARMTWIN_DOMAIN:-42}", "--mode", "lockstep"]

  fleet-disturbance:
    <<: *fleet
    depends_on: [fleet-twin0, fleet-twin1, fleet-twin2, fleet-twin3]
    command: ["disturbance_service", "--twins", "arm0,arm1,arm2,arm3", "--domain", "${ARMTWIN_DOMAIN:-42}",
              "--scenario", "${ARMTWIN_TRAIN_SCENARIO:-scenarios/all_channels.yaml}"]

  fleet-agent:
    <<: *fleet
    depends_on: [fleet-disturbance]
    environment:
      ARMTWIN_TRANSPORT: ${ARMTWIN_TRANSPORT:-udp}
      ARMTWIN_DOMAIN: ${ARMTWIN_DOMAIN:-42}
      ARMTWIN_TRAIN_SCENARIO: ${ARMTWIN_TRAIN_SCENARIO:-scenarios/all_channels.yaml}
      ARMTWIN_AGENT_FLAGS: ${ARMTWIN_AGENT_FLAGS:---quick}
      ARMTWIN_RUN: ${ARMTWIN_RUN:-fleet}
    volumes:
      - ${ARMTWIN_RUNS:-../runs}:/runs
    # The flags are split by the shell on purpose.
    command: ["sh", "-c", "exec run.sh --no-install --no-build --build-dir /opt/armtwin --external-services --twins 4 --domain \"$$ARMTWIN_DOMAIN\" --train-scenario \"$$ARMTWIN_TRAIN_SCENARIO\" --out \"/runs/$$ARMTWIN_RUN\" $$ARMTWIN_AGENT_FLAGS"]
