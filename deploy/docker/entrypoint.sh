#!/usr/bin/env bash
# The container's entry point: one role per container, configured by environment (docker-compose.yml).
#
#   server      railsan-server for a team of $RAILSAN_AGENTS, run folder /runs/$RAILSAN_RUN, resumed
#               from its persisted state after a restart
#   agent       railsan-agent; its id is $RAILSAN_AGENT_ID, else the container's replica number - 1
#               (compose names replicas <project>_agent_<n>), so `--scale agent=N` needs no editing;
#               a dqn agent keeps its checkpoints in /teams and resumes from them after a restart
#   wifi        railsan-wifi $RAILSAN_WIFI_MODE (simulate, or replay $RAILSAN_WIFI_RECORDING)
#   discovery   a Fast DDS Discovery Server (RAILSAN_FASTDDS_PROFILE=discovery)
#   health      exit 0 while this container's process is healthy (compose health checks)
#   anything else is run as a command (e.g. `railsan map check`)
#
# Every role takes more arguments after its name; they are passed to the program.
# Common environment: RAILSAN_DOMAIN (0), RAILSAN_FASTDDS_PROFILE (udp | shm | discovery),
# RAILSAN_DISCOVERY_HOST / RAILSAN_DISCOVERY_PORT (discovery: where the server is; discovery, 11811),
# RAILSAN_LOG_LEVEL (info), RAILSAN_SECURITY (a folder of deploy/security/make-pki.sh: server,
# agent and wifi run with DDS-Security as their identity in it; deploy/docker-compose.secure.yml).
set -euo pipefail

share="${RAILSAN_DATA_DIR:-/opt/railsan/share}"
domain="${RAILSAN_DOMAIN:-0}"
log_level="${RAILSAN_LOG_LEVEL:-info}"
heartbeat=/tmp/railsan-heartbeat

die() { echo "railsan-entrypoint: $*" >&2; exit 2; }

# This container's IPv4 address on its first network.
own_address() { hostname -i | awk '{print $1}'; }

fastdds_profile() {
  local profile="${RAILSAN_FASTDDS_PROFILE:-udp}"
  case "$profile" in
    udp|shm) export FASTRTPS_DEFAULT_PROFILES_FILE="$share/deploy/fastdds/$profile.xml" ;;
    discovery)
      local host="${RAILSAN_DISCOVERY_HOST:-discovery}" port="${RAILSAN_DISCOVERY_PORT:-11811}" address=""
      # Fast DDS wants an address, not a name: wait for the discovery server's name to resolve.
      for _ in $(seq 1 50); do
        address="$(getent ahostsv4 "$host" | awk 'NR==1{print $1}')" && [[ -n "$address" ]] && break
        sleep 0.2
      done
      [[ -n "$address" ]] || die "cannot resolve the discovery server '$host' (RAILSAN_DISCOVERY_HOST)"
      sed -e "s|<address>127.0.0.1</address>|<address>$address</address>|" \
          -e "s|<port>11811</port>|<port>$port</port>|" \
          "$share/deploy/fastdds/discovery-server.xml" >/tmp/railsan-discovery.xml
      export FASTRTPS_DEFAULT_PROFILES_FILE=/tmp/railsan-discovery.xml ;;
    *) die "RAILSAN_FASTDDS_PROFILE=$profile: expected udp, shm or discovery" ;;
  esac
}

# The replica number compose gave this container, from the name Docker's DNS gives its address
# (<project>_agent_<n>.<network> with docker-compose 1, <project>-agent-<n> with Compose 2; DNS
# only: /etc/hosts names the address after the container id).
replica_number() {
  local name=""
  for _ in $(seq 1 25); do
    name="$(getent -s dns hosts "$(own_address)" | awk '{print $2}')" && [[ -n "$name" ]] && break
    sleep 0.2
  done
  [[ "$name" =~ [_-]agent[_-]([0-9]+) ]] || return 1
  echo "${BASH_REMATCH[1]}"
}

# --security for railsan-server, -agent and -wifi when RAILSAN_SECURITY names the PKI folder.
security=()
if [[ -n "${RAILSAN_SECURITY:-}" ]]; then
  [[ -d "$RAILSAN_SECURITY" ]] || die "RAILSAN_SECURITY=$RAILSAN_SECURITY: no such folder (mount the one deploy/security/make-pki.sh made)"
  [[ "${RAILSAN_FASTDDS_PROFILE:-udp}" != discovery ]] || die "RAILSAN_SECURITY runs over udp or shm, not the Discovery Server"
  security=(--security "$RAILSAN_SECURITY")
fi

role="${1:-help}"
[[ $# -gt 0 ]] && shift
case "$role" in
  server)
    fastdds_profile
    run="/runs/${RAILSAN_RUN:-run}"
    args=(--domain "$domain" --agents "${RAILSAN_AGENTS:-1}" --episodes "${RAILSAN_EPISODES:-10}"
          --seed "${RAILSAN_SEED:-1}" --out "$run" --crowd "${RAILSAN_CROWD:-sim}" --log-level "$log_level"
          --resume --heartbeat "$heartbeat")
    args+=(--map "${RAILSAN_MAP:-$share/maps/termini/termini.yaml}" "${security[@]}")
    exec railsan-server "${args[@]}" "$@" ;;
  agent)
    fastdds_profile
    id="${RAILSAN_AGENT_ID:-}"
    if [[ -z "$id" ]]; then
      n="$(replica_number)" || die "no RAILSAN_AGENT_ID, and the container name does not end in agent_<n>"
      id=$((n - 1))
    fi
    [[ "$id" =~ ^[0-9]+$ ]] || die "RAILSAN_AGENT_ID=$id: expected a number"
    policy="${RAILSAN_POLICY:-greedy}"
    args=(--id "$id" --domain "$domain" --policy "$policy" --log-level "$log_level" --heartbeat "$heartbeat" "${security[@]}")
    if [[ "$policy" == dqn ]]; then
      # Resume from this robot's own checkpoint, else start from $RAILSAN_START_TEAM (a team folder), else fresh.
      if [[ -f "/teams/agent-$id.ckpt" ]]; then
        args+=(--load /teams)
      elif [[ -n "${RAILSAN_START_TEAM:-}" ]]; then
        args+=(--load "$RAILSAN_START_TEAM")
      fi
      args+=(--save /teams --checkpoint-every "${RAILSAN_CHECKPOINT_EVERY:-1}")
    fi
    echo "railsan-entrypoint: agent id $id" >&2
    exec railsan-agent "${args[@]}" "$@" ;;
  wifi)
    fastdds_profile
    mode="${RAILSAN_WIFI_MODE:-simulate}"
    case "$mode" in
      simulate) args=(simulate --from-h "${RAILSAN_WIFI_FROM_H:-8}" --to-h "${RAILSAN_WIFI_TO_H:-24}") ;;
      replay) args=(replay "${RAILSAN_WIFI_RECORDING:?replay needs RAILSAN_WIFI_RECORDING}") ;;
      *) die "RAILSAN_WIFI_MODE=$mode: expected simulate or replay" ;;
    esac
    args+=(--domain "$domain" --speed "${RAILSAN_WIFI_SPEED:-15}" --linger-s 86400 --log-level "$log_level" "${security[@]}")
    exec railsan-wifi "${args[@]}" "$@" ;;
  dashboard)
    # Read only: it subscribes to the run's topics and serves the live page and /metrics (docs/dashboard.md).
    fastdds_profile
    exec railsan-dashboard --domain "$domain" --bind 0.0.0.0 --port "${RAILSAN_DASHBOARD_PORT:-8080}" \
      --log-level "$log_level" "${security[@]}" "$@" ;;
  discovery)
    exec fast-discovery-server -i 0 -l "$(own_address)" -p "${RAILSAN_DISCOVERY_PORT:-11811}" "$@" ;;
  health)
    exec railsan health "$heartbeat" "$@" ;;
  help|-h|--help)
    sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//' ;;
  *)
    exec "$role" "$@" ;;
esac
