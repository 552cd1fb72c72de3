#!/usr/bin/env bash
# /metrics of a live server passes `promtool check metrics` (Prometheus's own
# lint: names, units, types, histogram and summary rules), with every family
# populated: a twist, a stop, an unmatched path and a state read first.
#   promtool_metrics.sh MECANUMD_BINARY
# Exit 77 (ctest: skipped) when promtool is not installed.
set -euo pipefail
BIN="$1"
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
if ! command -v promtool >/dev/null 2>&1; then
  echo "SKIPPED: promtool is not installed (Debian package prometheus; scripts/install-deps.sh installs it)"
  exit 77
fi
cd "$ROOT"
source "$ROOT/tests/server/rest/server_lib.sh"
start_mecanumd "$BIN" --config config/paper_mecanum.json

curl -sf -o /dev/null -H 'Content-Type: application/json' -d '{"vx":0.2,"wz":0.5}' "$MECANUMD_URL/api/v1/cmd/twist"
curl -sf -o /dev/null "$MECANUMD_URL/api/v1/state"
curl -s -o /dev/null "$MECANUMD_URL/api/v1/no/such/path"
sleep 0.3
curl -sf -o /dev/null -X POST "$MECANUMD_URL/api/v1/cmd/stop"
metrics="$(mktemp)"
trap 'rm -f "$metrics"; stop_mecanumd' EXIT
curl -sf "$MECANUMD_URL/metrics" >"$metrics"

failed=0
if ! lint="$(promtool check metrics <"$metrics" 2>&1)"; then
  echo "FAIL promtool check metrics:"; echo "$lint"; failed=1
fi
# The families promtool cannot miss if they are absent: the histogram with
# _sum and _count, and the shortest form of the bucket bounds.
for needle in '# TYPE mecanumd_loop_wakeup_latency_seconds histogram' 'mecanumd_loop_wakeup_latency_seconds_bucket{le="5e-06"}' \
              'mecanumd_loop_wakeup_latency_seconds_bucket{le="+Inf"}' 'mecanumd_loop_wakeup_latency_seconds_sum ' \
              'mecanumd_loop_wakeup_latency_seconds_count ' 'mecanumd_http_requests_total{route="/api/v1/cmd/twist",method="POST",status="200"}'; do
  if ! grep -qF -- "$needle" "$metrics"; then echo "FAIL missing: $needle"; failed=1; fi
done
if grep -q 'quantile=' "$metrics"; then echo "FAIL a quantile label outside a summary"; failed=1; fi
families=$(grep -c '^# TYPE ' "$metrics")
echo "$families metric families, $(grep -vc '^#' "$metrics") samples; promtool: ${lint:-clean}"
if [ "$failed" -eq 0 ]; then echo "1 passed, 0 failed"; else echo "0 passed, 1 failed"; fi
exit "$failed"
