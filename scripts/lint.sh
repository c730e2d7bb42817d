#!/usr/bin/env bash
# Lint, format check and type check of both languages (`npm run lint`); `--write` formats and
# applies the safe fixes instead (`npm run format`).
#
#   ruff (ruff.toml)        Python lint and format
#   biome (biome.jsonc)     TypeScript, JavaScript and CSS lint and format
#   mypy (mypy.ini)         Python types
#   tsc (tsconfig.json)     TypeScript types
#
# scripts/test.sh runs `--no-types` first, as the fast gate (a few seconds), and the two type
# checks in its lanes; `--types-only` is the Python type check alone.
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${1:-all}"
case "$mode" in all | --no-types | --types-only | --write) ;; *)
  echo "usage: scripts/lint.sh [--no-types | --types-only | --write]" >&2
  exit 2
  ;;
esac
source scripts/python_env.sh

if [ "$mode" = "--write" ]; then
  .venv/bin/ruff check --fix --quiet .
  .venv/bin/ruff format --quiet .
  npx --no-install biome check --write .
  exit 0
fi
if [ "$mode" = "--types-only" ]; then
  exec .venv/bin/mypy
fi

status=0
echo "== ruff (Python lint, format)"
.venv/bin/ruff check --quiet . || status=1
.venv/bin/ruff format --check --quiet . || { echo "ruff: files above need \`npm run format\`"; status=1; }
echo "== biome (TypeScript, JavaScript, CSS lint, format)"
npx --no-install biome ci --colors=off --max-diagnostics=30 . || status=1
if [ "$mode" = "all" ]; then
  echo "== mypy (training/)"
  .venv/bin/mypy || status=1
  echo "== tsc"
  npm run --silent typecheck || status=1
fi
exit "$status"
