#!/usr/bin/env bash
# One file of the railsan module's pytest suite, as ctest runs it: run.sh PYTHON TEST_FILE. Exits 77
# (skipped) when that Python has no pytest. Under tests/sanitize.sh (RAILSAN_SANITIZE_PRELOAD set to
# the sanitizer runtimes) the interpreter runs with them preloaded, since python3 itself is not
# instrumented and the module is.
set -euo pipefail
python=$1
shift
if ! "$python" -c "import pytest" 2>/dev/null; then
  echo "run.sh: $python has no pytest (apt-get install python3-pytest); skipped"
  exit 77
fi
if [[ -n "${RAILSAN_SANITIZE_PRELOAD:-}" ]]; then
  export LD_PRELOAD="$RAILSAN_SANITIZE_PRELOAD"
fi
exec "$python" -m pytest -q -p no:cacheprovider "$@"
