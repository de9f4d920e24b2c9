#!/usr/bin/env bash
# The test command on a busy machine: `./.ci/test` with two CPU-bound
# processes beside it (stress-ng --cpu 2, installed if missing), RUNS times
# (3 by default), each run's totals line and time kept. A test that fails
# only here is a race in the code or a test that assumes an order or a time
# the code does not promise (issue 42): fix it at its cause.
#
#   tests/busy.sh            # three busy runs
#   RUNS=1 tests/busy.sh
set -euo pipefail
cd "$(dirname "$0")/.."
command -v stress-ng >/dev/null || apt-get install -y -qq stress-ng >/dev/null 2>&1 \
  || { apt-get update -qq && apt-get install -y -qq stress-ng; }
runs=${RUNS:-3}
mkdir -p target/busy
stress-ng --cpu 2 --quiet &
stress=$!
trap 'kill "$stress" 2>/dev/null || true' EXIT
failed=0
for run in $(seq 1 "$runs"); do
  started=$(date +%s)
  status=0
  ./.ci/test >"target/busy/run-$run.log" 2>&1 || status=$?
  cp target/test-output.log "target/busy/run-$run.tests.log" 2>/dev/null || true
  echo "busy run $run: $(( $(date +%s) - started )) s, exit $status (log: target/busy/run-$run.log)"
  python3 .ci/totals.py "target/busy/run-$run.tests.log"
  [ "$status" = 0 ] || failed=1
done
exit "$failed"
