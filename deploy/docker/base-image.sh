#!/usr/bin/env bash
# Makes the Debian 12 base image that deploy/docker/Dockerfile starts FROM, without a registry:
# debootstrap a minimal bookworm tree from Debian's archive, then `docker import` it under the tag
# the Dockerfile names. With a registry you need none of this: `docker pull debian:bookworm-slim`
# and pass --build-arg BASE=debian:bookworm-slim (see deploy/README.md).
#
#   deploy/docker/base-image.sh            # makes railsan/debian:bookworm unless it exists
#   deploy/docker/base-image.sh --force    # makes it again
#   MIRROR=http://my.mirror/debian deploy/docker/base-image.sh
set -euo pipefail

TAG="${RAILSAN_BASE_IMAGE:-railsan/debian:bookworm}"
MIRROR="${MIRROR:-http://deb.debian.org/debian}"
force=0
for a in "$@"; do
  case "$a" in
    --force) force=1 ;;
    -h|--help) sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "base-image.sh: unknown argument '$a' (try --help)" >&2; exit 2 ;;
  esac
done

command -v docker >/dev/null || { echo "base-image.sh: docker is not installed" >&2; exit 1; }
if [[ $force -eq 0 ]] && docker image inspect "$TAG" >/dev/null 2>&1; then
  echo "base-image.sh: $TAG exists (use --force to make it again)"
  exit 0
fi
if ! command -v debootstrap >/dev/null; then
  [[ $(id -u) -eq 0 ]] || { echo "base-image.sh: debootstrap is missing; run as root or install it" >&2; exit 1; }
  apt-get install -y --no-install-recommends debootstrap >/dev/null || {
    apt-get update >/dev/null && apt-get install -y --no-install-recommends debootstrap >/dev/null; }
fi

tree="$(mktemp -d /tmp/railsan-base.XXXXXX)"
trap 'rm -rf "$tree"' EXIT
echo "base-image.sh: debootstrap bookworm (minbase) from $MIRROR into $tree"
debootstrap --variant=minbase --include=ca-certificates bookworm "$tree" "$MIRROR" >"$tree.log" 2>&1 || {
  echo "base-image.sh: debootstrap failed; the end of its log:" >&2; tail -20 "$tree.log" >&2; rm -f "$tree.log"; exit 1; }
rm -f "$tree.log"
# What a container base needs and a chroot leaves behind: the same apt source as the host's
# archive, no package caches, no stale machine identity.
cat >"$tree/etc/apt/sources.list" <<EOF
deb $MIRROR bookworm main
deb $MIRROR bookworm-updates main
deb http://deb.debian.org/debian-security bookworm-security main
EOF
rm -rf "$tree"/var/cache/apt/archives/*.deb "$tree"/var/lib/apt/lists/* "$tree"/tmp/*
: >"$tree/etc/machine-id"
tar -C "$tree" --numeric-owner -c . | docker import \
  --change 'ENV LANG=C.UTF-8' --change 'CMD ["/bin/bash"]' - "$TAG" >/dev/null
echo "base-image.sh: made $TAG ($(docker image inspect -f '{{.Size}}' "$TAG" | awk '{printf "%.0f MB", $1/1e6}'))"
