#!/usr/bin/env bash
# `npm run check:rigs [archive]`: every clip of other-performers.tar.xz retargeted in Python
# (docs/results/rigs-python.json) and in the page's code (docs/results/rigs-web.json), each judged
# by an FK that is not the retargeter's; then `npm run docs` renders the README's list of rigs.
# Run `npm test` once first: it builds .venv.
set -euo pipefail
cd "$(dirname "$0")/.."
archive="${1:-../shared/datasets/other-performers.tar.xz}"
status=0
.venv/bin/python -m training check-rigs --archive "$archive" --out docs/results/rigs-python.json || status=$?
node bench/run.mjs bench/check_rigs.ts "$archive" || status=$?
node scripts/render_docs.mjs
exit "$status"
