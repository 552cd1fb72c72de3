#!/usr/bin/env bash
# WebSocket fan-out benchmark: 1, 10, 50 and 100 clients subscribed to
# telemetry at 50 Hz against a release mecanumd (simulated drive, loop at
# 1 kHz SCHED_FIFO 80), each for a fixed time. Per client count it prints the
# delivered rate (min / median over clients), the server's CPU use, the loop's
# wake-up p99 (GET /api/v1/state loop.latency_us.p99, one-second windows:
# median and max of the samples) and cyclictest's p99 beside it.
#
#   bench/ws_bench.sh [--build DIR] [--seconds S] [--clients "1 10 50 100"] [--rate HZ]
#                     [--cyclictest during|after]
#
# Defaults: build/release (cmake --preset release; targets mecanumd ws_bench),
# 10 s per row, 50 Hz, cyclictest during each row (the same load on the
# machine; "after" runs it right after each row instead). Needs root (or
# CAP_SYS_NICE + CAP_IPC_LOCK) for SCHED_FIFO, and cyclictest from rt-tests.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${root}/build/release"
seconds=10
clients_list="1 10 50 100"
rate=50
cyclic_mode=during
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) build="$2"; shift 2 ;;
    --seconds) seconds="$2"; shift 2 ;;
    --clients) clients_list="$2"; shift 2 ;;
    --rate) rate="$2"; shift 2 ;;
    --cyclictest) cyclic_mode="$2"; shift 2 ;;
    *) echo "usage: $0 [--build DIR] [--seconds S] [--clients LIST] [--rate HZ] [--cyclictest during|after]" >&2; exit 2 ;;
  esac
done
mecanumd="${build}/server/mecanumd"
ws_bench="${build}/bench/ws_bench"
[[ -x "${mecanumd}" && -x "${ws_bench}" ]] || { echo "need ${mecanumd} and ${ws_bench} (build targets mecanumd ws_bench)" >&2; exit 1; }
command -v cyclictest >/dev/null || { echo "cyclictest not found (apt-get install rt-tests)" >&2; exit 1; }

warmup=2
interval_us=1000
priority=80
hist_range_us=20000
nanosleep_flag=""
if cyclictest --help 2>&1 | grep -q -- '--nanosleep'; then nanosleep_flag="-n"; fi

work="$(mktemp -d)"
server_pid=""
cleanup() {
  [[ -n "${server_pid}" ]] && kill "${server_pid}" 2>/dev/null && wait "${server_pid}" 2>/dev/null || true
  rm -rf "${work}"
}
trap cleanup EXIT

# The preset with room for the clients (websocket.max_clients).
max_clients=0
for n in ${clients_list}; do (( n > max_clients )) && max_clients=${n}; done
sed "0,/{/s//{\"websocket\": {\"max_clients\": $((max_clients + 8))},/" "${root}/config/paper_mecanum.json" > "${work}/config.json"

"${mecanumd}" --config "${work}/config.json" --port 0 --ws-port 0 > "${work}/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 100); do
  grep -q "listening http=" "${work}/server.log" && break
  sleep 0.1
done
line="$(grep -o 'listening http=[^ ]* ws=[^ ]*' "${work}/server.log")" || { cat "${work}/server.log" >&2; exit 1; }
http_port="${line#*http=}"; http_port="${http_port%% *}"; http_port="${http_port##*:}"
ws_port="${line##*ws=}"; ws_port="${ws_port##*:}"

# p99 of a cyclictest histogram (1 us bins; overflows count as above the range).
p99() {
  awk -v range="${hist_range_us}" '
    /^# Histogram Overflows:/ { over += $4; next }
    /^#/ { next }
    NF == 2 { h[$1 + 0] += $2; n += $2 }
    END {
      n += over
      if (n == 0) { print "n/a"; exit }
      r = int(0.99 * n); if (r < 0.99 * n) r++
      sum = 0
      for (v = 0; v <= range; v++) { if (!(v in h)) continue; sum += h[v]; if (sum >= r) { print v; exit } }
      print ">" range
    }' "$1"
}

cyclic_cmd=(cyclictest -m ${nanosleep_flag} -q -p "${priority}" -i "${interval_us}" -D "$((seconds + warmup))" -h "${hist_range_us}")
echo "# ws_bench: ${seconds} s per row after ${warmup} s warm-up, telemetry at ${rate} Hz, mecanumd ${mecanumd}"
echo "# server: --config paper_mecanum.json + websocket.max_clients $((max_clients + 8)); loop 1 kHz SCHED_FIFO ${priority}"
echo "# cyclictest (${cyclic_mode} each row): ${cyclic_cmd[*]}"
echo "# kernel $(uname -r), $(nproc) CPUs, load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%7s %11s %11s %10s %9s %12s %12s %13s %7s %9s\n' \
  clients min_deliv_% med_deliv_% min_rate_hz server_cpu loop_p99_med loop_p99_max cyclictest_p99 ratio overruns
for n in ${clients_list}; do
  if [[ "${cyclic_mode}" == during ]]; then
    "${cyclic_cmd[@]}" > "${work}/cyclic_${n}.hist" 2>&1 &
    cyclic_pid=$!
  fi
  result="$("${ws_bench}" --ws-port "${ws_port}" --http-port "${http_port}" --pid "${server_pid}" \
            --clients "${n}" --rate "${rate}" --seconds "${seconds}" --warmup "${warmup}")"
  if [[ "${cyclic_mode}" == during ]]; then
    wait "${cyclic_pid}"
  else
    "${cyclic_cmd[@]}" > "${work}/cyclic_${n}.hist" 2>&1
  fi
  declare -A r=()
  for kv in ${result}; do r["${kv%%=*}"]="${kv#*=}"; done
  c99="$(p99 "${work}/cyclic_${n}.hist")"
  ratio="$(awk -v a="${r[loop_p99_us_median]}" -v b="${c99}" 'BEGIN { if (b + 0 > 0) printf "%.2f", a / b; else print "n/a" }')"
  printf '%7s %11s %11s %10s %8s%% %12s %12s %13s %7s %9s\n' "${n}" "${r[delivered_min_pct]}" "${r[delivered_median_pct]}" \
    "${r[rate_min_hz]}" "${r[server_cpu_pct]}" "${r[loop_p99_us_median]}" "${r[loop_p99_us_max]}" "${c99}" "${ratio}" "${r[loop_overruns]}"
  unset r
  sleep 1
done
