#!/usr/bin/env bash
# Every test of both languages: the lint and format checks, then mypy and pytest beside the
# TypeScript type check, vitest and the browser end-to-end tests.
# Builds the Python environment (from training/requirements.txt) when it is missing or older
# than the requirements, so a fresh clone needs nothing but `npm install`.
#
# The Python lane (mypy, pytest) runs beside the TypeScript lane (type check, vitest, e2e) rather than before it:
# each lane keeps about one core busy, and on the 2-core machine the two together take the
# time of the longer one. Its output is printed when both are done. MOTION_LAB_SERIAL=1 runs
# the lanes one after the other (easier to read when something hangs).
set -euo pipefail
cd "$(dirname "$0")/.."

# The Python environment (.venv, from training/requirements.txt and requirements-dev.txt).
source scripts/python_env.sh

# The fast gate first: lint and format checks of both languages, seconds against the lanes' minutes.
bash scripts/lint.sh --no-types

# A step still running after `limit` seconds is stopped (its whole process group) and named: a
# hang then fails the run in minutes, saying where, rather than silently at CI's own time limit.
# Each limit is several times what its step takes on two busy cores.
# From a terminal the step stays in the foreground (Ctrl-C reaches it; only the step itself is
# stopped at its limit). Status 137 also follows an out-of-memory kill: the time tells them apart.
bounded() {
  local limit=$1 name=$2 status=0 started=$SECONDS foreground=()
  shift 2
  [ -t 0 ] && foreground=(--foreground)
  timeout "${foreground[@]}" -k 30 "$limit" "$@" || status=$?
  if { [ "$status" -eq 124 ] || [ "$status" -eq 137 ]; } && [ $((SECONDS - started)) -ge "$limit" ]; then
    echo "== $name did not finish within $limit s and was stopped"
  fi
  return "$status"
}

# Each step returns on failure by itself: `set -e` does not apply inside a function called with `||`.
typescript_lane() {
  echo "== typecheck (web/src, tests/web, bench)"
  bounded 300 typecheck npm run --silent typecheck || return
  echo "== vitest"
  bounded 900 vitest npm run --silent test:web || return
  echo "== end-to-end (headless Chromium)"
  bounded 1200 end-to-end npm run --silent test:e2e
}

# The Python lane: the type check, then pytest.
python_lane() {
  echo "== mypy (training/)"
  bounded 300 mypy .venv/bin/mypy || return
  echo "== pytest"
  bounded 1500 pytest .venv/bin/python -m pytest -q tests/python
}

if [ "${MOTION_LAB_SERIAL:-0}" = "1" ]; then
  python_lane
  typescript_lane
  exit 0
fi

python_log=$(mktemp)
trap 'rm -f "$python_log"' EXIT
# One torch thread: the other core belongs to the TypeScript lane.
OMP_NUM_THREADS=1 python_lane >"$python_log" 2>&1 &
python_pid=$!
typescript_status=0
typescript_lane || typescript_status=$?
python_status=0
wait "$python_pid" || python_status=$?
echo "== Python lane (mypy, pytest)"
cat "$python_log"
if [ "$typescript_status" -ne 0 ] || [ "$python_status" -ne 0 ]; then
  echo "== failed: TypeScript lane exit $typescript_status, Python lane exit $python_status"
  exit 1
fi
