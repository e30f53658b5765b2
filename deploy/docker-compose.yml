# railsan on a fleet's network: the heatmap server, the WiFi process and N robot agents, each in its
# own container, over Fast DDS (UDP between containers; multicast discovery on this network, or a
# Discovery Server with deploy/docker-compose.discovery.yml). deploy/README.md has the details.
#
#   deploy/docker/base-image.sh && docker build -f deploy/docker/Dockerfile -t railsan:latest .
#   RAILSAN_AGENTS=4 docker-compose -f deploy/docker-compose.yml -p railsan up --scale agent=4
#
# Every setting is an environment variable with a default (a .env file beside this one works too).
# Agents number themselves from their replica number (agent_1 is robot 0), so --scale needs no edit;
# the server waits for RAILSAN_AGENTS of them before its first episode.
version: "2.4"

x-railsan: &railsan
  image: ${RAILSAN_IMAGE:-railsan:latest}
  init: true               # a real PID 1: signals reach the program, zombies are reaped
  stop_signal: SIGINT      # railsan's graceful stop (finish the step, save, leave)
  stop_grace_period: 20s
  healthcheck:
    test: ["CMD", "railsan-entrypoint", "health"]
    interval: 5s
    timeout: 3s
    retries: 3
    start_period: 15s

x-env: &env
  RAILSAN_DOMAIN: ${RAILSAN_DOMAIN:-0}
  RAILSAN_FASTDDS_PROFILE: ${RAILSAN_FASTDDS_PROFILE:-udp}
  RAILSAN_LOG_LEVEL: ${RAILSAN_LOG_LEVEL:-info}

services:
  server:
    <<: *railsan
    command: ["server"]
    environment:
      <<: *env
      RAILSAN_AGENTS: ${RAILSAN_AGENTS:-2}
      RAILSAN_EPISODES: ${RAILSAN_EPISODES:-10}
      RAILSAN_SEED: ${RAILSAN_SEED:-1}
      RAILSAN_CROWD: ${RAILSAN_CROWD:-wifi}
      RAILSAN_RUN: ${RAILSAN_RUN:-run}
      RAILSAN_SERVER_ARGS: ${RAILSAN_SERVER_ARGS:-}
    # Extra railsan-server options, e.g. RAILSAN_SERVER_ARGS="--set episode.max_steps=100".
    entrypoint: ["sh", "-c", "exec railsan-entrypoint server $${RAILSAN_SERVER_ARGS:-}"]
    volumes:
      - ${RAILSAN_RUNS:-railsan-runs}:/runs     # the run folder and the server's persisted state
    restart: on-failure

  wifi:
    <<: *railsan
    command: ["wifi"]
    environment:
      <<: *env
      RAILSAN_WIFI_MODE: ${RAILSAN_WIFI_MODE:-simulate}
      RAILSAN_WIFI_RECORDING: ${RAILSAN_WIFI_RECORDING:-}
      RAILSAN_WIFI_FROM_H: ${RAILSAN_WIFI_FROM_H:-8}
      RAILSAN_WIFI_SPEED: ${RAILSAN_WIFI_SPEED:-15}
    healthcheck:
      disable: true        # railsan-wifi keeps no heartbeat; compose restarts it if it fails
    restart: on-failure

  agent:
    <<: *railsan
    command: ["agent"]
    environment:
      <<: *env
      RAILSAN_POLICY: ${RAILSAN_POLICY:-dqn}
      RAILSAN_START_TEAM: ${RAILSAN_START_TEAM:-}
      RAILSAN_CHECKPOINT_EVERY: ${RAILSAN_CHECKPOINT_EVERY:-1}
      RAILSAN_AGENT_ARGS: ${RAILSAN_AGENT_ARGS:-}
    entrypoint: ["sh", "-c", "exec railsan-entrypoint agent $${RAILSAN_AGENT_ARGS:-}"]
    volumes:
      - ${RAILSAN_TEAMS:-railsan-teams}:/teams  # each robot's checkpoints (agent-<id>.ckpt)
    restart: on-failure

  # The live page and Prometheus /metrics (docs/dashboard.md); it only subscribes. Published on
  # the host's loopback by default: RAILSAN_DASHBOARD_PUBLISH=0.0.0.0:8080 to show it to the network.
  dashboard:
    <<: *railsan
    command: ["dashboard"]
    environment:
      <<: *env
    ports:
      - "${RAILSAN_DASHBOARD_PUBLISH:-127.0.0.1:8080}:8080"
    healthcheck:
      disable: true        # no heartbeat; compose restarts it if it fails
    restart: on-failure

volumes:
  railsan-runs:
  railsan-teams:
