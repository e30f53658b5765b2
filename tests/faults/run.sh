#!/usr/bin/env bash
# The container fault tests: makes the Debian base image and the railsan image if needed (or always
# with --rebuild), then runs tests/faults/faults.py with the remaining arguments. Without a Docker
# engine it says so and exits 0: the faults are skipped, not passed. The image takes the binaries
# from build/bin when they are newer than the sources (the ones the test suite just tested: about
# 1.5 min instead of 9 for an image that compiles them); RAILSAN_FAULTS_COMPILE=1 makes the image
# compile them itself, as a deployment's `docker build` does. --build-only makes the images and
# stops (.ci/run does that in the background while the sanitizers build: the image build mostly
# downloads and unpacks packages, and the fault tests after them find it made).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
image="${RAILSAN_IMAGE:-railsan:latest}"
rebuild=0
build_only=0
while [[ "${1:-}" == --rebuild || "${1:-}" == --build-only ]]; do
  [[ "$1" == --rebuild ]] && rebuild=1
  [[ "$1" == --build-only ]] && build_only=1
  shift
done

if ! command -v docker >/dev/null || ! docker info >/dev/null 2>&1; then
  echo "faults: SKIPPED: no Docker engine on this machine (docker info failed); the container fault tests did not run"
  exit 0
fi
for tool in docker-compose nsenter iptables python3; do
  command -v "$tool" >/dev/null || { echo "faults: $tool is missing (needed for the fault tests)" >&2; exit 1; }
done

# True when every named binary is in build/bin and newer than every source file (the tracked
# ones in a git checkout, every file of the source folders otherwise). False when the sources'
# age cannot be read: then the image compiles the binaries itself.
all_built() {
  local b newest listing
  if ! listing=$(git -C "$root" ls-files -- CMakeLists.txt cmake idl common server agent tools 2>/dev/null); then
    listing=$(cd "$root" && find CMakeLists.txt cmake idl common server agent tools -type f 2>/dev/null) || return 1
  fi
  [[ -n "$listing" ]] || return 1
  newest=$(cd "$root" && printf '%s\n' "$listing" | xargs -d '\n' stat -c %Y | sort -n | tail -1) || return 1
  [[ -n "$newest" ]] || return 1
  for b in "$@"; do
    [[ -x "$root/build/bin/$b" ]] || return 1
    (( $(stat -c %Y "$root/build/bin/$b") >= newest )) || return 1
  done
}

bash "$root/deploy/docker/base-image.sh"
if [[ $rebuild -eq 1 ]] || ! docker image inspect "$image" >/dev/null 2>&1; then
  # The binaries the test suite built and tested go into the image (PREBUILT), when they are
  # there and not older than any source file; otherwise the image compiles them itself.
  prebuilt=()
  bins=(railsan railsan-server railsan-agent railsan-wifi railsan-dashboard)
  if [[ "${RAILSAN_FAULTS_COMPILE:-0}" != 1 ]] && all_built "${bins[@]}"; then
    prebuilt=(--build-arg PREBUILT=build/bin)
  fi
  echo "faults: building $image (deploy/docker/Dockerfile${prebuilt:+, with the binaries of build/bin})"
  start=$(date +%s)
  docker build -q "${prebuilt[@]}" -f "$root/deploy/docker/Dockerfile" -t "$image" "$root" >/dev/null
  echo "faults: built $image in $(( $(date +%s) - start )) s"
fi
if [[ $build_only -eq 1 ]]; then
  echo "faults: $image is ready (--build-only: no fault test ran)"
  exit 0
fi
exec python3 "$root/tests/faults/faults.py" "$@"
