# Override for shared memory between the containers: host networking, host
# IPC (one /dev/shm), and DDS over shared memory only. Docker compose:
#   docker compose -f docker/compose.yaml -f docker/compose.host.yaml up \
#     --abort-on-container-exit --exit-code-from agent
# (podman-compose 1.0.3 cannot do network_mode: host; with podman use plain
# `podman run --network host --ipc host -e ARMTWIN_TRANSPORT=shm`, see
# docs/containers.md.) On the host network the domain id is shared with every DDS
# program on the host: pick an unused ARMTWIN_DOMAIN.
x-host: &host
  network_mode: host
  ipc: host

services:
  twin:
    <<: *host
    environment: {ARMTWIN_TRANSPORT: shm}
  disturbance:
    <<: *host
    environment: {ARMTWIN_TRANSPORT: shm}
  agent:
    <<: *host
    environment: {ARMTWIN_TRANSPORT: shm}
