#!/usr/bin/env bash
# Load and soak of one mecanumd (simulated drive, loop 1 kHz SCHED_FIFO 80).
#
#   bench/load_soak.sh load [--seconds S] [--build DIR]     # default 60 s
#   bench/load_soak.sh soak [--minutes M] [--build DIR]     # default 60 min
#
# load: for S seconds at once, wrk at full rate on GET /api/v1/state and on
#   POST /api/v1/cmd/twist (4 connections each), 50 WebSocket clients
#   subscribed at 50 Hz (bench/ws_bench) and cyclictest (-p80 -i1000, the
#   loop's own priority and period) beside them. Prints requests, errors
#   (non-2xx, socket errors, closed WebSockets), the loop's wake-up p99 against
#   cyclictest's under the same load (the median over 1 s windows of each:
#   the loop's from GET /api/v1/state, cyclictest's from its -v samples), and the
#   server's RSS after a 10 s warm-up and at the end. Exits 1 on any error,
#   a ratio above 1.2 or RSS growth of 1 MiB or more.
# soak: the same kinds of load at a lower, steady rate (wrk -c1 on each
#   endpoint, 10 WebSocket clients) for M minutes; every minute it appends
#   RSS, descriptors, threads, overruns and the loop's p99 to a CSV (path
#   printed) and fails (exit 1) when, after the first 5 minutes, RSS grows by
#   1 MiB or more, or descriptors or threads stay above their minute-5 count
#   for 3 samples in a row (one sample above is a connection mid-reconnect).
#
# Needs wrk and rt-tests (scripts/install-deps.sh), root (or CAP_SYS_NICE and
# CAP_IPC_LOCK) for SCHED_FIFO. Build: build/release (cmake --preset release;
# targets mecanumd ws_bench), or --build build/dev.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
mode="${1:-}"
[[ "${mode}" == load || "${mode}" == soak ]] || { echo "usage: $0 load|soak [--seconds S] [--minutes M] [--build DIR]" >&2; exit 2; }
shift
seconds=60
minutes=60
build="${root}/build/release"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --minutes) minutes="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    *) echo "usage: $0 load|soak [--seconds S] [--minutes M] [--build DIR]" >&2; exit 2 ;;
  esac
done
mecanumd="${build}/server/mecanumd"
ws_bench="${build}/bench/ws_bench"
[[ -x "${mecanumd}" && -x "${ws_bench}" ]] || { echo "need ${mecanumd} and ${ws_bench} (build targets mecanumd ws_bench)" >&2; exit 1; }
command -v wrk >/dev/null || { echo "wrk not found (apt-get install wrk)" >&2; exit 1; }
command -v cyclictest >/dev/null || { echo "cyclictest not found (apt-get install rt-tests)" >&2; exit 1; }
# shellcheck source=bench/bench_lib.sh
source "${root}/bench/bench_lib.sh"

work="$(mktemp -d)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  [[ "${mode}" == soak ]] || rm -rf "${work}"
}
trap cleanup EXIT

cd "${root}"
# The preset with room for 50 WebSocket clients (websocket.max_clients, default 32).
sed '0,/{/s//{"websocket": {"max_clients": 64},/' config/paper_mecanum.json >"${work}/config.json"
"${mecanumd}" --config "${work}/config.json" --port 0 --ws-port 0 --log-level warn >"${work}/mecanumd.log" 2>&1 &
mpid=$!
pids+=("${mpid}")
port=$(wait_port "${work}/mecanumd.log")
ws_port=$(wait_ws_port "${work}/mecanumd.log")
state_url="http://127.0.0.1:${port}/api/v1/state"
twist_url="http://127.0.0.1:${port}/api/v1/cmd/twist"
cat >"${work}/twist.lua" <<'LUA'
wrk.method = "POST"
wrk.body = '{"vx":0.2,"vy":0.1,"wz":0.1}'
wrk.headers["Content-Type"] = "application/json"
LUA

rss_kib() { awk '/^VmRSS:/ { print $2 }' "/proc/${mpid}/status"; }
threads() { awk '/^Threads:/ { print $2 }' "/proc/${mpid}/status"; }
fds() { find "/proc/${mpid}/fd" -mindepth 1 -maxdepth 1 | wc -l; }
overruns() { curl -s "${state_url}" | sed -n 's/.*"overruns":\([0-9]*\).*/\1/p'; }
# "requests non2xx socket_errors" from a wrk report.
wrk_summary() {
  awk '/requests in/ { r = $1 } /Non-2xx or 3xx responses:/ { n = $5 }
       /Socket errors:/ { gsub(",", ""); e = $4 + $6 + $8 + $10 }
       END { printf "%d %d %d\n", r, n + 0, e + 0 }' "$1"
}
echo "mecanumd pid ${mpid} :${port} ws :${ws_port}; $(nproc) CPUs; $(uname -r)"

if [[ "${mode}" == load ]]; then
  # Warm-up: every kind of request once at full rate, so caches, pools and
  # the allocator's arenas reach their working size before RSS is read.
  wrk -t1 -c4 -d5s "${state_url}" >/dev/null
  wrk -t1 -c4 -d5s -s "${work}/twist.lua" "${twist_url}" >/dev/null
  "${ws_bench}" --ws-port "${ws_port}" --http-port "${port}" --pid "${mpid}" --clients 50 --rate 50 --seconds 2 --warmup 0 >/dev/null
  rss0=$(rss_kib); fds0=$(fds); thr0=$(threads); ovr0=$(overruns)

  wrk -t1 -c4 -d"${seconds}s" "${state_url}" >"${work}/wrk_state.txt" &
  w1=$!
  wrk -t1 -c4 -d"${seconds}s" -s "${work}/twist.lua" "${twist_url}" >"${work}/wrk_twist.txt" &
  w2=$!
  "${ws_bench}" --ws-port "${ws_port}" --http-port "${port}" --pid "${mpid}" --clients 50 --rate 50 \
    --seconds "$((seconds - 2))" --warmup 1 >"${work}/ws.txt" &
  w3=$!
  # -v: every sample, so its p99 is taken over the same 1 s windows as the loop's.
  cyclictest -m $(nanosleep_flag) -p80 -i1000 -D "$((seconds - 2))" -v >"${work}/cyclic.txt" 2>&1 &
  w4=$!
  : >"${work}/loop_p99.txt"
  for _ in $(seq 1 "$((seconds - 2))"); do
    sleep 1
    v=$(loop_p99_us "${state_url}")
    echo "$v" >>"${work}/loop_p99.txt"
  done
  wait "${w1}" "${w2}" "${w3}" "${w4}"
  sleep 1
  rss1=$(rss_kib); fds1=$(fds); thr1=$(threads); ovr1=$(overruns)

  read -r s_req s_bad s_err < <(wrk_summary "${work}/wrk_state.txt")
  read -r t_req t_bad t_err < <(wrk_summary "${work}/wrk_twist.txt")
  ws_closed=$(sed -n 's/.* closed=\([0-9]*\).*/\1/p' "${work}/ws.txt")
  ws_rate=$(sed -n 's/.* rate_min_hz=\([0-9.]*\).*/\1/p' "${work}/ws.txt")
  loop_p99=$(median <"${work}/loop_p99.txt")
  cyclic_window_p99s "${work}/cyclic.txt" >"${work}/cyclic_p99.txt"
  cyc_p99=$(median <"${work}/cyclic_p99.txt")
  loop_worst=$(sort -n "${work}/loop_p99.txt" | tail -1)
  cyc_worst=$(sort -n "${work}/cyclic_p99.txt" | tail -1)
  windows="$(grep -c . "${work}/loop_p99.txt") and $(grep -c . "${work}/cyclic_p99.txt")"
  ratio=$(awk -v l="${loop_p99}" -v c="${cyc_p99}" 'BEGIN { printf "%.2f", (c > 0 ? l / c : 0) }')
  growth=$((rss1 - rss0))

  echo
  echo "| load, ${seconds} s | figure |"
  echo "| --- | --- |"
  echo "| GET /api/v1/state (wrk -t1 -c4) | ${s_req} requests, $((s_req / seconds)) req/s, ${s_bad} non-2xx, ${s_err} socket errors |"
  echo "| POST /api/v1/cmd/twist (wrk -t1 -c4) | ${t_req} requests, $((t_req / seconds)) req/s, ${t_bad} non-2xx, ${t_err} socket errors |"
  echo "| 50 WebSocket subscribers at 50 Hz | slowest client ${ws_rate} Hz, ${ws_closed} closed |"
  echo "| wake-up p99, median of 1 s windows (${windows} windows): loop vs cyclictest | ${loop_p99} us vs ${cyc_p99} us: ratio ${ratio} (target <= 1.2) |"
  echo "| worst 1 s window p99: loop, cyclictest | ${loop_worst} us, ${cyc_worst} us |"
  echo "| loop overruns during the run | $((ovr1 - ovr0)) |"
  echo "| RSS after warm-up -> end | ${rss0} KiB -> ${rss1} KiB (${growth} KiB; target < 1024) |"
  echo "| descriptors, threads | ${fds0} -> ${fds1}, ${thr0} -> ${thr1} |"
  failed=0
  if (( s_bad + s_err + t_bad + t_err + ws_closed > 0 )); then echo "FAIL: errors under load" >&2; failed=1; fi
  if awk -v r="${ratio}" 'BEGIN { exit !(r > 1.2) }'; then echo "FAIL: loop p99 above 1.2 x cyclictest" >&2; failed=1; fi
  if (( growth >= 1024 )); then echo "FAIL: RSS grew by ${growth} KiB" >&2; failed=1; fi
  exit "${failed}"
fi

# soak
csv="${work}/soak.csv"
echo "minute,rss_kib,fds,threads,overruns,loop_p99_us" >"${csv}"
echo "soak for ${minutes} min; samples in ${csv}"
total_s=$((minutes * 60))
wrk -t1 -c1 -d"${total_s}s" "${state_url}" >"${work}/wrk_state.txt" &
load_pids=($!)
wrk -t1 -c1 -d"${total_s}s" -s "${work}/twist.lua" "${twist_url}" >"${work}/wrk_twist.txt" &
load_pids+=($!)
"${ws_bench}" --ws-port "${ws_port}" --http-port "${port}" --pid "${mpid}" --clients 10 --rate 50 \
  --seconds "${total_s}" --warmup 0 >"${work}/ws.txt" &
load_pids+=($!)
pids+=("${load_pids[@]}")
failed=0
for minute in $(seq 1 "${minutes}"); do
  sleep 60
  kill -0 "${mpid}" 2>/dev/null || { echo "FAIL: mecanumd exited" >&2; exit 1; }
  row="${minute},$(rss_kib),$(fds),$(threads),$(overruns),$(loop_p99_us "${state_url}")"
  echo "${row}" | tee -a "${csv}"
  if (( minute == 5 || (minutes < 5 && minute == 1) )); then
    IFS=, read -r _ base_rss base_fds base_thr _ _ <<<"${row}"
  elif [[ -n "${base_rss:-}" ]]; then
    IFS=, read -r _ rss fd thr _ _ <<<"${row}"
    # A leak stays; a connection caught mid-reconnect (mecanumd closes a keep-alive
    # connection after 100 requests, wrk opens the next) is one descriptor more for one sample.
    # So descriptors and threads count as grown when above the base 3 samples running.
    if (( fd > base_fds || thr > base_thr )); then above=$((${above:-0} + 1)); else above=0; fi
    if (( rss - base_rss >= 1024 || above >= 3 )); then
      echo "FAIL at minute ${minute}: RSS ${base_rss} -> ${rss} KiB, descriptors ${base_fds} -> ${fd}, threads ${base_thr} -> ${thr}" >&2
      failed=1
    fi
  fi
done
wait "${load_pids[@]}" 2>/dev/null || true
read -r s_req s_bad s_err < <(wrk_summary "${work}/wrk_state.txt")
read -r t_req t_bad t_err < <(wrk_summary "${work}/wrk_twist.txt")
echo "state: ${s_req} requests, ${s_bad} non-2xx, ${s_err} socket errors; twist: ${t_req} requests, ${t_bad} non-2xx, ${t_err} socket errors"
if (( s_bad + s_err + t_bad + t_err > 0 )); then failed=1; fi
exit "${failed}"
