#!/usr/bin/env bash
# Every test of both languages: pytest, the TypeScript type check, vitest, then the browser end-to-end tests.
# Builds the Python environment (.venv from training/requirements.txt) when it is missing
# or older than the requirements, so a fresh clone needs nothing but `npm install`.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ] || [ training/requirements.txt -nt .venv/.installed ]; then
  echo "== setting up .venv from training/requirements.txt (first run takes a few minutes)"
  "$PYTHON" -m venv .venv
  .venv/bin/pip install --quiet --upgrade pip
  .venv/bin/pip install --quiet -r training/requirements.txt
  touch .venv/.installed
fi

echo "== pytest"
.venv/bin/python -m pytest -q tests/python
echo "== typecheck (web/src, tests/web, bench)"
npm run --silent typecheck
echo "== vitest"
npm run --silent test:web
echo "== end-to-end (headless Chromium)"
npm run --silent test:e2e
