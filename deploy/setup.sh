#!/usr/bin/env bash
# Installs every build and test dependency of railsan from Debian 12 packages.
# Idempotent: when every package is already present it only checks and exits (about a second).
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git
  # DDS: Fast DDS 2.9, its IDL code generator, and the CLI (discovery server, `fastdds shm clean`)
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  # the WiFi side: HMAC-SHA256 for the salted hash of device ids (OpenSSL, which Fast DDS uses too)
  libssl-dev
  # DDS-Security: the openssl command line makes the CAs, certificates and signed permissions (deploy/security/make-pki.sh)
  openssl
  # numerics and images: Eigen for the networks; OpenCV core/imgproc for the Gaussian spreading, imgcodecs for PGM/PNG
  libeigen3-dev libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  # checkpoints
  libprotobuf-dev protobuf-compiler
  # configuration, command lines, logging, JSON
  libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
  # railsan-dashboard: its HTTP server (and the HTTP client of its tests), header-only
  libcpp-httplib-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # the dashboard's page as a person sees it: headless chromium (tests/dashboard_browser_test.cpp)
  chromium
  # figures a reader trusts (tools/plot/railsan_plot.py): axes, ticks, error bars and legends from
  # matplotlib instead of hand-drawn OpenCV charts; railsan falls back to OpenCV without it
  python3-matplotlib
  # the `railsan` Python module (python/, docs/python.md): Debian's pybind11 and numpy for Debian's
  # /usr/bin/python3, pytest for its suite, and PyTorch (CPU) for the VDN example and its test
  pybind11-dev python3-dev python3-numpy python3-pytest python3-torch
  # fuzzing (tests/fuzz/run.sh): clang with libFuzzer and the sanitizer runtimes
  clang-14 libclang-rt-14-dev
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${#missing[@]} package(s): ${missing[*]}"
if [[ $(id -u) -ne 0 ]]; then
  sudo=sudo
else
  sudo=
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done"
