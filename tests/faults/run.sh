#!/usr/bin/env bash
# The container fault tests: makes the Debian base image and the railsan image if needed (or always
# with --rebuild), then runs tests/faults/faults.py with the remaining arguments. Without a Docker
# engine it says so and exits 0: the faults are skipped, not passed.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
image="${RAILSAN_IMAGE:-railsan:latest}"
rebuild=0
if [[ "${1:-}" == "--rebuild" ]]; then rebuild=1; shift; fi

if ! command -v docker >/dev/null || ! docker info >/dev/null 2>&1; then
  echo "faults: SKIPPED: no Docker engine on this machine (docker info failed); the container fault tests did not run"
  exit 0
fi
for tool in docker-compose nsenter iptables python3; do
  command -v "$tool" >/dev/null || { echo "faults: $tool is missing (needed for the fault tests)" >&2; exit 1; }
done

bash "$root/deploy/docker/base-image.sh"
if [[ $rebuild -eq 1 ]] || ! docker image inspect "$image" >/dev/null 2>&1; then
  echo "faults: building $image (deploy/docker/Dockerfile)"
  start=$(date +%s)
  docker build -q -f "$root/deploy/docker/Dockerfile" -t "$image" "$root" >/dev/null
  echo "faults: built $image in $(( $(date +%s) - start )) s"
fi
exec python3 "$root/tests/faults/faults.py" "$@"
