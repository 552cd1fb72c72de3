#!/usr/bin/env bash
# Fetches the pinned JS packages with `npm ci`:
#   web/node_modules        uPlot, served with the dashboard (runtime)
#   tests/web/node_modules  playwright-core, for the browser tests only
#   tests/contract/node_modules  ajv and @redocly/cli, for the contract checks only
#   tests/fleet/node_modules  mqtt and ajv, for the VDA 5050 tests only
# Usage: scripts/fetch-web-deps.sh [web|tests|all]   (default all; "tests" is all
# test folders; a container image needs only "web"). Skips a folder whose node_modules was installed from
# the same lock file (stamp: node_modules/.mecanumd-lock.sha256).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
which="${1:-all}"

fetch() {
  local dir="$root/$1"
  local stamp="$dir/node_modules/.mecanumd-lock.sha256"
  local want
  want="$(sha256sum "$dir/package-lock.json" | cut -d' ' -f1)"
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then return 0; fi
  if ! command -v npm >/dev/null 2>&1; then
    echo "fetch-web-deps: npm is not installed (scripts/install-deps.sh installs it)" >&2
    exit 1
  fi
  echo "fetch-web-deps: npm ci in $1" >&2
  (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error)
  echo "$want" >"$stamp"
}

case "$which" in
  web) fetch web ;;
  tests) fetch tests/web; fetch tests/contract; fetch tests/fleet ;;
  all) fetch web; fetch tests/web; fetch tests/contract; fetch tests/fleet ;;
  *) echo "usage: $0 [web|tests|all]" >&2; exit 2 ;;
esac
