# Discovery without multicast (networks that drop it, several hosts): a Fast DDS Discovery Server
# in its own container, and every railsan process its client.
#
#   docker-compose -f deploy/docker-compose.yml -f deploy/docker-compose.discovery.yml -p railsan up --scale agent=4
version: "2.4"

x-client: &client
  RAILSAN_FASTDDS_PROFILE: discovery
  RAILSAN_DISCOVERY_HOST: discovery

services:
  discovery:
    image: ${RAILSAN_IMAGE:-railsan:latest}
    init: true
    command: ["discovery"]
    stop_signal: SIGINT
    restart: on-failure
  server:
    environment: *client
    depends_on: [discovery]
  wifi:
    environment: *client
    depends_on: [discovery]
  agent:
    environment: *client
    depends_on: [discovery]
