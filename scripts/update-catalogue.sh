#!/usr/bin/env bash
# Regenerates the bad-input catalogue tables of docs/reliability.md from the
# tests' own tables (tests/server/rest/malformed_test.cpp,
# tests/server/ws/ws_malformed_test.cpp). The tests' DocsTableIsCurrent cases
# fail while the doc is out of date; this runs them with MECANUMD_UPDATE_DOCS=1,
# which rewrites the tables instead.
#
#   scripts/update-catalogue.sh            # with the dev build (build/dev)
#   scripts/update-catalogue.sh asan       # or another configured preset
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-dev}
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "${JOBS:-2}" --target rest_api_test ws_malformed_test
MECANUMD_UPDATE_DOCS=1 "build/$preset/tests/server/rest/rest_api_test" --gtest_filter='MalformedCatalogue.DocsTableIsCurrent'
MECANUMD_UPDATE_DOCS=1 "build/$preset/tests/server/ws/ws_malformed_test" --gtest_filter='MalformedWsCatalogue.DocsTableIsCurrent'
git --no-pager diff --stat -- docs/reliability.md
