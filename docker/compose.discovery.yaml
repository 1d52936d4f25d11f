# Override for the fleet (profile "fleet" of compose.yaml) on a network without
# multicast: a Fast DDS Discovery Server, and every fleet service its client.
#   discovery    fast-discovery-server -i 0 -l discovery -p 11811: server 0 of
#                ROS_DISCOVERY_SERVER, listening on its own address (the name
#                discovery, its host name, resolves to it);
#   fleet-*      ROS_DISCOVERY_SERVER=discovery:11811, started after the server.
# Fast DDS 2.9 takes a name in ROS_DISCOVERY_SERVER and in the server's -l, and
# resolves it when a participant starts, so no address is fixed here: the
# compose network's DNS gives the server's. Docker's networks have DNS; podman's
# have it with netavark (aardvark-dns) or, with CNI, where the dnsname plugin is
# installed (Debian: golang-github-containernetworking-plugin-dnsname); without
# DNS no fleet service finds the server. Every participant of the domain must
# be a client: one that discovers by multicast does not meet the others.
#
# From the repository root:
#   docker compose -f docker/compose.yaml -f docker/compose.discovery.yaml --profile fleet \
#     up --abort-on-container-exit --exit-code-from fleet-agent fleet-agent
#   podman-compose -f docker/compose.yaml -f docker/compose.discovery.yaml \
#     up --no-build --abort-on-container-exit --exit-code-from fleet-agent fleet-agent
# A twin added to compose.yaml's fleet needs its line here too.

x-discovery-client: &client
  depends_on: [discovery]
  environment:
    ROS_DISCOVERY_SERVER: discovery:11811

services:
  discovery:
    image: ${ARMTWIN_IMAGE:-armtwin:runtime}
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: runtime
    profiles: [fleet]
    hostname: discovery
    command: ["fast-discovery-server", "-i", "0", "-l", "discovery", "-p", "11811"]

  fleet-twin0: *client
  fleet-twin1: *client
  fleet-twin2: *client
  fleet-twin3: *client
  fleet-disturbance: *client
  fleet-agent: *client
