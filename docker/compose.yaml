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
#
# From the repository root (images built first, see docker/test-in-container.sh
# or docs/containers.md):
#   docker compose -f docker/compose.yaml up --abort-on-container-exit --exit-code-from agent
#   podman-compose -f docker/compose.yaml up --no-build --abort-on-container-exit \
#     --exit-code-from agent twin disturbance agent
#
# Transport: the containers are on the project's bridge network, each with its
# own address and IPC namespace, so DDS runs over UDPv4 (ARMTWIN_TRANSPORT=udp:
# unicast, with multicast discovery on the bridge). For shared memory, run
# every container with host networking and host IPC and ARMTWIN_TRANSPORT=shm:
# docker compose -f docker/compose.yaml -f docker/compose.host.yaml, or with
# podman, plain `podman run --network host --ipc host` (podman-compose 1.0.3
# cannot do network_mode: host); see docs/containers.md.
#
# Settings (environment or an .env file next to this one):
#   ARMTWIN_DOMAIN          DDS domain id (42)
#   ARMTWIN_TRANSPORT       udp (on the bridge), shm, or default
#   ARMTWIN_TRAIN_SCENARIO  loads to train under (scenarios/training_loads.yaml)
#   ARMTWIN_AGENT_FLAGS     extra run.sh flags (--quick; e.g. "--seed 1" trains in full,
#                           "--policy models/default.ckpt" only evaluates)
#   ARMTWIN_RUNS            host directory for the runs volume (../runs)
#   ARMTWIN_RUN             the run's directory in it (compose)

x-armtwin: &armtwin
  image: ${ARMTWIN_IMAGE:-armtwin:runtime}
  build:
    context: ..
    dockerfile: docker/Dockerfile
    target: runtime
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
              "--scenario", "${ARMTWIN_TRAIN_SCENARIO:-scenarios/training_loads.yaml}"]

  agent:
    <<: *armtwin
    depends_on: [twin, disturbance]
    environment:
      ARMTWIN_TRANSPORT: ${ARMTWIN_TRANSPORT:-udp}
      ARMTWIN_DOMAIN: ${ARMTWIN_DOMAIN:-42}
      ARMTWIN_TRAIN_SCENARIO: ${ARMTWIN_TRAIN_SCENARIO:-scenarios/training_loads.yaml}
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
