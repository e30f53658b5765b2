#!/usr/bin/env bash
# Records the seeded runs of record.sh with this build and checks them against expected.sha256,
# the hashes of the recording made before issue 17's restructuring: the non-learning policies'
# episodes.csv and steps.csv, in both runtimes, must stay byte-identical. An issue that changes a
# rule on purpose records anew (record.sh, then sha256sum into expected.sha256) and says so.
#   tests/behaviour/check.sh [BIN_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:-build/bin}
rec=$(mktemp -d); trap 'rm -rf "$rec"' EXIT
"$here/record.sh" "$bin" "$rec" > "$rec.log" 2>&1 || { cat "$rec.log" >&2; rm -f "$rec.log"; exit 1; }
rm -f "$rec.log"
cd "$rec"
if ! sha256sum --quiet -c "$here/expected.sha256"; then
  echo "$0: these seeded runs no longer give the recorded episodes.csv/steps.csv (above)" >&2
  exit 1
fi
echo "all $(wc -l < "$here/expected.sha256") files identical to the recording"
