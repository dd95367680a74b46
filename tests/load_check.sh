#!/usr/bin/env bash
# The load check: every swarm, browser and hosts test (ctest label "swarm",
# which the e2e and Python swarm tests carry too), N times, with one core
# kept busy beside them by a bounded busy loop, and each test's failures
# counted. A test that fails even once here is a bug to fix, not to retry.
#
#   tests/load_check.sh [--build DIR] [--runs N] [--tests REGEX]
#
# DIR defaults to build/default (built), N to 5; REGEX narrows the tests.
# Prints one line per test that failed (failures of N) and exits 1 if any did.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build/default" runs=5 tests=""
while (($#)); do
  case "$1" in
    --build) build=$(cd "$2" && pwd); shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    --tests) tests="$2"; shift 2 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "load_check: unknown option $1" >&2; exit 2 ;;
  esac
done
[[ -f "$build/CTestTestfile.cmake" ]] || { echo "load_check: $build is not a build folder (build first)" >&2; exit 2; }
[[ "$runs" =~ ^[1-9][0-9]*$ ]] || { echo "load_check: --runs must be a whole number ≥ 1 (got $runs)" >&2; exit 2; }

work=$(mktemp -d /tmp/flotilla-load-XXXXXX)
burner=""
stop_burner() { [[ -n "$burner" ]] && kill "$burner" 2>/dev/null; wait "$burner" 2>/dev/null || true; burner=""; }
trap 'stop_burner; rm -rf "$work"' EXIT

# One core's worth of work, for at most four hours: never left behind.
start_burner() {
  timeout 14400 bash -c 'while :; do :; done' &
  burner=$!
}

select=(-L swarm)
[[ -n "$tests" ]] && select+=(-R "$tests")
echo "load_check: $runs round(s) of $(ctest --test-dir "$build" -N "${select[@]}" | sed -n 's/^Total Tests: //p') tests, one core busy beside them"
for ((i = 1; i <= runs; i++)); do
  start_burner
  started=$(date +%s)
  ctest --test-dir "$build" "${select[@]}" --output-on-failure --output-junit "$work/round-$i.xml" \
    > "$work/round-$i.log" 2>&1 || true
  stop_burner
  failed=$(sed -n '/The following tests FAILED:/,$p' "$work/round-$i.log" | sed -n 's/^\s*[0-9]* - \(.*\) (.*)$/\1/p')
  echo "round $i: $(($(date +%s) - started)) s, $( [[ -z "$failed" ]] && echo "every test passed" || echo "failed: $(echo $failed)")"
  [[ -n "$failed" ]] && cp "$work/round-$i.log" "$root/load-check-round-$i.log" && echo "  its output: load-check-round-$i.log"
  echo "$failed" >> "$work/failed.txt"
done
if grep -q . "$work/failed.txt"; then
  echo "load_check: tests that failed (failures of $runs):"
  grep . "$work/failed.txt" | sort | uniq -c | sort -rn | awk -v n="$runs" '{ c = $1; $1 = ""; printf "  %s%s: %d of %d\n", "", substr($0, 2), c, n }'
  exit 1
fi
echo "load_check: every test passed $runs of $runs times with one core busy"
