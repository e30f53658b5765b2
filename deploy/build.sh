#!/usr/bin/env bash
# Set-up and build in one go: installs the Debian packages (deploy/setup.sh), configures a Release
# build in build/ and builds everything into build/bin/. Safe to run again; it only redoes what
# changed.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/deploy/setup.sh"
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE="${CMAKE_BUILD_TYPE:-Release}" >/dev/null
cmake --build "$root/build" -j "$(nproc)"
