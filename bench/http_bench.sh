#!/usr/bin/env bash
# HTTP benchmark: mecanumd's GET /api/v1/state against a bare cpp-httplib
# handler serving the same bytes (bench/bare_httplib.cpp) on httplib's own
# accept loop, both release builds with TCP_NODELAY (mecanumd reads requests
# through its accept front, server/http/http_front.hpp).
#
#   bench/http_bench.sh [--seconds S] [--connections C] [--build DIR]
#
# 1. Throughput: wrk -t1 -cC -dS, alternated A B A B (mecanumd, bare, ...) so
#    drifts in machine load hit both alike; prints each run, the means and the
#    ratio mecanumd / bare (target >= 0.8).
# 2. One connection: wrk -t1 -c1 --latency on each; p50 and p99 (target p50 < 200 us).
# 3. The loop under HTTP load: while wrk loads mecanumd, cyclictest (-m -q
#    -p80 -i1000, the loop's own rate and priority) runs beside it; the loop's
#    p99 wake-up latency is read from /api/v1/state (loop.latency_us.p99, a
#    1 s window) once a second, cyclictest's from its 1 us histogram over the
#    same seconds (target: loop p99 <= 1.2 x cyclictest p99).
# Needs wrk and rt-tests (scripts/install-deps.sh installs both) and root for
# SCHED_FIFO. Defaults: 5 s runs, 4 connections, build/release.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds=5
connections=4
build="${root}/build/release"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --connections) connections="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    *) echo "usage: $0 [--seconds S] [--connections C] [--build DIR]" >&2; exit 2 ;;
  esac
done
command -v wrk >/dev/null || { echo "wrk not found (apt-get install wrk)" >&2; exit 1; }
command -v cyclictest >/dev/null || { echo "cyclictest not found (apt-get install rt-tests)" >&2; exit 1; }
if [[ ! -d "${build}" ]]; then cmake --preset release -S "${root}" >/dev/null; fi
cmake --build "${build}" --target mecanumd bare_httplib >/dev/null

work="$(mktemp -d)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "${work}"
}
trap cleanup EXIT
# shellcheck source=bench/bench_lib.sh
source "${root}/bench/bench_lib.sh"

cd "${root}"
"${build}/server/mecanumd" --config config/paper_mecanum.json --port 0 --ws-port 0 --log-level warn >"${work}/mecanumd.log" 2>&1 &
pids+=($!)
m_port=$(wait_port "${work}/mecanumd.log")
m_url="http://127.0.0.1:${m_port}/api/v1/state"
curl -s "${m_url}" >"${work}/state.json"
"${build}/bench/bare_httplib" --body "${work}/state.json" >"${work}/bare.log" 2>&1 &
pids+=($!)
b_port=$(wait_port "${work}/bare.log")
b_url="http://127.0.0.1:${b_port}/api/v1/state"
echo "body: $(wc -c <"${work}/state.json") bytes; mecanumd :${m_port}, bare :${b_port}; $(nproc) CPUs; wrk -t1 -c${connections} -d${seconds}s"

rps() { wrk -t1 -c"$1" -d"${seconds}s" "$2" | awk '/^Requests\/sec:/ { print $2 }'; }
# p50 and p99 in microseconds from wrk --latency's distribution.
lat() {
  wrk -t1 -c1 -d"${seconds}s" --latency "$1" | awk '
    function us(s) { if (s ~ /us$/) return s + 0; if (s ~ /ms$/) return (s + 0) * 1000; if (s ~ /s$/) return (s + 0) * 1e6; return s }
    $1 == "50%" { p50 = us($2) } $1 == "99%" { p99 = us($2) } END { printf "%.0f %.0f\n", p50, p99 }'
}

# Warm-up, then A B A B.
rps "${connections}" "${m_url}" >/dev/null
rps "${connections}" "${b_url}" >/dev/null
m_runs=(); b_runs=()
for round in 1 2; do
  m=$(rps "${connections}" "${m_url}"); m_runs+=("$m"); echo "run ${round}: mecanumd ${m} req/s"
  b=$(rps "${connections}" "${b_url}"); b_runs+=("$b"); echo "run ${round}: bare     ${b} req/s"
done
m_mean=$(printf '%s\n' "${m_runs[@]}" | awk '{ s += $1 } END { printf "%.0f", s / NR }')
b_mean=$(printf '%s\n' "${b_runs[@]}" | awk '{ s += $1 } END { printf "%.0f", s / NR }')
ratio=$(awk -v m="${m_mean}" -v b="${b_mean}" 'BEGIN { printf "%.2f", m / b }')

read -r m_p50 m_p99 < <(lat "${m_url}")
read -r b_p50 b_p99 < <(lat "${b_url}")

# "le_us count" per bucket of the loop's latency histogram since start (le null = +Inf).
loop_hist() {
  curl -s "${m_url}" | sed -n 's/.*"latency_histogram_us":\[\([^]]*\)\].*/\1/p' |
    awk -F'},{' '{ for (i = 1; i <= NF; i++) { c = $i; l = $i
                     sub(/.*"count":/, "", c); sub(/,.*/, "", c); sub(/}.*/, "", c)
                     sub(/.*"le_us":/, "", l); sub(/[,}].*/, "", l); print l, c } }'
}

# The loop and cyclictest under the same HTTP load.
load_s=$((seconds * 2))
nanosleep_flag=""
if cyclictest --help 2>&1 | grep -q -- '--nanosleep'; then nanosleep_flag="-n"; fi
wrk -t1 -c"${connections}" -d"$((load_s + 2))s" "${m_url}" >/dev/null &
wrk_pid=$!
sleep 1
loop_hist >"${work}/hist_before.txt"
cyclictest -m ${nanosleep_flag} -q -p80 -i1000 -D "${load_s}" -h 20000 >"${work}/cyclic.txt" &
cyc_pid=$!
: >"${work}/loop_p99.txt"
for _ in $(seq 1 "${load_s}"); do
  sleep 1
  v=$(loop_p99_us "${m_url}")
  echo "$v" >>"${work}/loop_p99.txt"
done
wait "${cyc_pid}"
loop_hist >"${work}/hist_after.txt"
wait "${wrk_pid}" || true
# The loop's p99 over the whole load from its histogram: the upper edge of the
# bucket holding the 99th percentile (the buckets are coarse: ..., 100, 150, 200, 300, 500 us).
loop_p99_hist=$(paste -d' ' "${work}/hist_before.txt" "${work}/hist_after.txt" | awk '
  { le[NR] = $1; d[NR] = $4 - $2; n += d[NR] }
  END { r = 0.99 * n; s = 0; for (i = 1; i <= NR; i++) { s += d[i]; if (s >= r) { print (le[i] == "null" ? "inf" : le[i] + 0); exit } } }')
loop_p99=$(grep . "${work}/loop_p99.txt" | sort -n | awk '{ v[NR] = $1 } END { printf "%.0f", v[int((NR + 1) / 2)] }')
loop_samples=$(grep -c . "${work}/loop_p99.txt")
loop_p99_max=$(sort -n "${work}/loop_p99.txt" | tail -1 | awk '{ printf "%.0f", $1 }')
cyc_p99=$(cyclic_p99_us "${work}/cyclic.txt")
cyc_max=$(awk '/^# Max Latencies:/ { print $4 + 0 }' "${work}/cyclic.txt")

echo
echo "| measure | mecanumd | bare cpp-httplib | ratio / target |"
echo "| --- | --- | --- | --- |"
echo "| GET /api/v1/state throughput, ${connections} connections (mean of 2) | ${m_mean} req/s | ${b_mean} req/s | ${ratio} (>= 0.8) |"
echo "| one connection p50 | ${m_p50} us | ${b_p50} us | < 200 us |"
echo "| one connection p99 | ${m_p99} us | ${b_p99} us | |"
echo
echo "| under HTTP load (${load_s} s) | loop (mecanumd) | cyclictest | ratio / target |"
echo "| --- | --- | --- | --- |"
echo "| wake-up p99, whole run (loop: histogram bucket) | <= ${loop_p99_hist} us | ${cyc_p99} us | |"
echo "| wake-up p99 | ${loop_p99} us (median of ${loop_samples} 1 s windows; worst window ${loop_p99_max} us) | ${cyc_p99} us (max ${cyc_max} us) | $(awk -v l="${loop_p99}" -v c="${cyc_p99}" 'BEGIN { printf "%.2f", (c > 0 ? l / c : 0) }') (<= 1.2) |"
