#!/usr/bin/env bash
# Robot-steps per second of the railsan Python module's environments against the C++ simulation,
# side by side in interleaved rounds (bench/python_env.py; docs/python.md reports the figures).
#   bench/python_env.sh [ROUNDS] [extra python_env.py options, e.g. --robots 8 --observation full]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
rounds=${1:-5}
shift || true
PYTHONPATH="$root/build/python" exec /usr/bin/python3 "$root/bench/python_env.py" --rounds "$rounds" "$@"
