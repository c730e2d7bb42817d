#!/usr/bin/env bash
# Every test of both languages: pytest, the TypeScript type check, vitest, then the browser end-to-end tests.
# Builds the Python environment (from training/requirements.txt) when it is missing or older
# than the requirements, so a fresh clone needs nothing but `npm install`.
#
# pytest runs beside the TypeScript lane (type check, vitest, e2e) rather than before it:
# each lane keeps about one core busy, and on the 2-core machine the two together take the
# time of the longer one. Its output is printed when both are done. MOTION_LAB_SERIAL=1 runs
# the lanes one after the other (easier to read when something hangs).
set -euo pipefail
cd "$(dirname "$0")/.."

# The environment is built once per requirements file and Python version, in the user's
# cache, and `.venv` links to it: a fresh clone on a machine that has run the tests before
# (CI runs in one) starts in seconds instead of unpacking PyTorch again. A `.venv` folder of
# your own is used as it is. MOTION_LAB_VENV_CACHE=0 builds `.venv` in the clone instead.
PYTHON="${PYTHON:-python3}"
venv=.venv
if [ ! -d .venv ] || [ -L .venv ]; then
  if [ "${MOTION_LAB_VENV_CACHE:-1}" = "1" ]; then
    key=$( (cat training/requirements.txt; "$PYTHON" --version) | sha256sum | cut -c1-16)
    venv="${XDG_CACHE_HOME:-$HOME/.cache}/motion-lab/venv-$key"
    mkdir -p "$(dirname "$venv")"
    ln -sfn "$venv" .venv
  fi
fi
# A cached environment is named by its requirements; one in the clone is rebuilt when they change.
if [ ! -x "$venv/bin/python" ] || [ ! -f "$venv/.installed" ] || { [ "$venv" = .venv ] && [ training/requirements.txt -nt .venv/.installed ]; }; then
  echo "== setting up $venv from training/requirements.txt (first run takes a few minutes)"
  "$PYTHON" -m venv "$venv"
  "$venv/bin/pip" install --quiet --upgrade pip
  "$venv/bin/pip" install --quiet -r training/requirements.txt
  touch "$venv/.installed"
fi

# Each step returns on failure by itself: `set -e` does not apply inside a function called with `||`.
typescript_lane() {
  echo "== typecheck (web/src, tests/web, bench)"
  npm run --silent typecheck || return
  echo "== vitest"
  npm run --silent test:web || return
  echo "== end-to-end (headless Chromium)"
  npm run --silent test:e2e
}

if [ "${MOTION_LAB_SERIAL:-0}" = "1" ]; then
  echo "== pytest"
  .venv/bin/python -m pytest -q tests/python
  typescript_lane
  exit 0
fi

pytest_log=$(mktemp)
trap 'rm -f "$pytest_log"' EXIT
# One torch thread: the other core belongs to the TypeScript lane.
OMP_NUM_THREADS=1 .venv/bin/python -m pytest -q tests/python >"$pytest_log" 2>&1 &
pytest_pid=$!
typescript_status=0
typescript_lane || typescript_status=$?
pytest_status=0
wait "$pytest_pid" || pytest_status=$?
echo "== pytest"
cat "$pytest_log"
if [ "$typescript_status" -ne 0 ] || [ "$pytest_status" -ne 0 ]; then
  echo "== failed: TypeScript lane exit $typescript_status, pytest exit $pytest_status"
  exit 1
fi
