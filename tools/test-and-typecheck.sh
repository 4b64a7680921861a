#!/usr/bin/env sh
# The test suite with mypy checking the types at the same time (mypy is single-threaded, so it takes
# the second core while the tests run); the mypy report is printed after the tests. Fails if either fails.
# Usage: tools/test-and-typecheck.sh PYTHON [pytest args...]
set -u
PY=$1
shift
mkdir -p .mypy_cache
report=.mypy_cache/make-test-report.txt
"$PY" -m mypy >"$report" 2>&1 &
mypy_pid=$!
"$PY" -m pytest -q --durations=15 "$@"
tests=$?
wait "$mypy_pid"
types=$?
echo "== mypy"
cat "$report"
[ "$tests" -eq 0 ] && [ "$types" -eq 0 ]
