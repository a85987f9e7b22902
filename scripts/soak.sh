#!/usr/bin/env bash
# Flakiness gate: runs the suite (or the pytest arguments given) N times in a row and reports every failure.
# Usage: scripts/soak.sh [--load] N [PYTEST_ARGS...]
#   --load  keeps one CPU busy with another process for the whole soak (ended by its pid at the end)
# Prints one line per run (exit status, pytest's closing line, failed test ids), then a total; exits 1 if
# any run failed. Logs go to ${SOAK_DIR:-/tmp/soak}/run-K.log.
set -uo pipefail
cd "$(dirname "$0")/.."
load=0
if [ "${1:-}" = "--load" ]; then load=1; shift; fi
n=${1:?usage: scripts/soak.sh [--load] N [PYTEST_ARGS...]}
shift
case "$n" in ''|*[!0-9]*) echo "soak: N must be a whole number, got '$n'" >&2; exit 2 ;; esac
[ "$#" -gt 0 ] || set -- -n 2
if [ -z "${ROS_AUTOMATIC_DISCOVERY_RANGE:-}" ]; then export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; fi
dir=${SOAK_DIR:-/tmp/soak}
mkdir -p "$dir"
scripts/bootstrap.sh plants
spinner=
if [ "$load" = 1 ]; then
    .venv/bin/python -c 'while True: pass' &
    spinner=$!
    trap 'kill "$spinner" 2>/dev/null' EXIT
fi
failed=0
for k in $(seq 1 "$n"); do
    log="$dir/run-$k.log"
    start=$(date +%s)
    .venv/bin/python -m pytest -q -p no:cacheprovider "$@" > "$log" 2>&1
    status=$?
    summary=$(tail -n 1 "$log")
    echo "run $k/$n: exit $status in $(( $(date +%s) - start )) s: $summary"
    if [ "$status" != 0 ]; then
        failed=$((failed + 1))
        grep -E '^(FAILED|ERROR) ' "$log" | sed 's/^/    /'
    fi
done
echo "soak: $failed of $n runs failed$([ "$load" = 1 ] && echo ' (one CPU kept busy)')"
[ "$failed" = 0 ]
