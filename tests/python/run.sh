#!/usr/bin/env bash
# One file of the railsan module's pytest suite, as ctest runs it: run.sh PYTHON TEST_FILE. Exits 77
# (skipped) when that Python has no pytest.
#
# Under tests/sanitize.sh (RAILSAN_SANITIZE_PRELOAD: the shared ASan and UBSan runtimes the module
# was linked with) the interpreter runs with them preloaded, since python3 itself is not
# instrumented and the module is; without leak checking in the interpreter, whose own objects live
# until exit. The railsan processes the tests start are sanitized executables with the runtimes
# linked in: conftest.py gives them back the environment tests/sanitize.sh set, without the preload.
set -euo pipefail
python=$1
shift
if ! "$python" -c "import pytest" 2>/dev/null; then
  echo "run.sh: $python has no pytest (apt-get install python3-pytest); skipped"
  exit 77
fi
if [[ -n "${RAILSAN_SANITIZE_PRELOAD:-}" ]]; then
  export RAILSAN_CHILD_ASAN_OPTIONS="${ASAN_OPTIONS:-}"
  export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
  export LD_PRELOAD="$RAILSAN_SANITIZE_PRELOAD"
fi
exec "$python" -m pytest -q -p no:cacheprovider "$@"
