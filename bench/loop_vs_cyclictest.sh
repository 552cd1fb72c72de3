#!/usr/bin/env bash
# Compares the control loop's wake-up latency with cyclictest's on this
# machine: both at 1000 us / SCHED_FIFO priority 80 / mlockall, alternating
# A B A B so that drifts in machine load hit both alike.
#
#   bench/loop_vs_cyclictest.sh [--rounds N] [--seconds S] [--load none|cpu] [--loop-timing PATH]
#
# Each round's p99 ratio (loop / cyclictest of the same round) is printed,
# and at the end their median, quartiles and range: on a noisy machine a few
# long rounds cannot resolve the ratio; many short ones (--rounds 30
# --seconds 2) give its spread. --load cpu keeps every CPU busy with a
# normal-priority spinner (one per CPU) through all rounds: both programs run
# SCHED_FIFO above it, so this measures what the real-time settings hold.
#
# Defaults: 4 rounds of 10 s each, no load; loop_timing from build/release/bench (cmake --preset release). Needs
# root (or CAP_SYS_NICE + CAP_IPC_LOCK) for meaningful numbers, and cyclictest
# from rt-tests. Percentiles of both come from 1 us histograms (cyclictest -h,
# loop_timing --histogram) with the same rule: the smallest latency whose
# cumulative count reaches ceil(p N). cyclictest's histogram overflows
# (> the -h range) count as latencies above the range.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
rounds=4
seconds=10
load=none
loop_timing="${root}/build/release/bench/loop_timing"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --rounds) rounds="$2"; shift 2 ;;
    --seconds) seconds="$2"; shift 2 ;;
    --loop-timing) loop_timing="$2"; shift 2 ;;
    --load) load="$2"; shift 2 ;;
    *) echo "usage: $0 [--rounds N] [--seconds S] [--load none|cpu] [--loop-timing PATH]" >&2; exit 2 ;;
  esac
done
[[ -x "${loop_timing}" ]] || { echo "loop_timing not found at ${loop_timing} (build target loop_timing)" >&2; exit 1; }
command -v cyclictest >/dev/null || { echo "cyclictest not found (apt-get install rt-tests)" >&2; exit 1; }

interval_us=1000
priority=80
hist_range_us=20000
# rt-tests >= 2.0 always uses clock_nanosleep and no longer accepts -n.
nanosleep_flag=""
if cyclictest --help 2>&1 | grep -q -- '--nanosleep'; then nanosleep_flag="-n"; fi
cyclic_cmd=(cyclictest -m ${nanosleep_flag} -q -p "${priority}" -i "${interval_us}" -D "${seconds}" -h "${hist_range_us}")
loop_cmd=("${loop_timing}" --rate $((1000000 / interval_us)) --seconds "${seconds}" --priority "${priority}")

[[ "${load}" == none || "${load}" == cpu ]] || { echo "--load: none or cpu (got ${load})" >&2; exit 2; }

work="$(mktemp -d)"
spinners=()
cleanup() {
  for p in "${spinners[@]}"; do kill "$p" 2>/dev/null || true; done
  rm -rf "${work}"
}
trap cleanup EXIT
if [[ "${load}" == cpu ]]; then
  for _ in $(seq 1 "$(nproc)"); do
    bash -c 'while :; do :; done' &
    spinners+=($!)
  done
fi

# stats FILE...: "p50 p99 max count" of the merged histograms.
stats() {
  awk -v range="${hist_range_us}" '
    /^# Max Latencies:/ { m = $4 + 0; if (m > max) max = m; next }
    /^# Histogram Overflows:/ { over += $4; next }
    /^#/ { next }
    NF == 2 { h[$1 + 0] += $2; n += $2 }
    END {
      n += over
      if (n == 0) { print "0 0 0 0"; exit }
      r50 = int(0.50 * n); if (r50 < 0.50 * n) r50++
      r99 = int(0.99 * n); if (r99 < 0.99 * n) r99++
      p50 = -1; p99 = -1; sum = 0
      for (v = 0; v <= range * 4; v++) {
        if (!(v in h)) continue
        sum += h[v]
        if (p50 < 0 && sum >= r50) p50 = v
        if (p99 < 0 && sum >= r99) p99 = v
      }
      if (p50 < 0) p50 = ">" range
      if (p99 < 0) p99 = ">" range
      printf "%s %s %d %d\n", p50, p99, max, n
    }' "$@"
}

echo "# loop_vs_cyclictest: ${rounds} rounds x ${seconds} s, interval ${interval_us} us, SCHED_FIFO ${priority}, mlockall"
echo "# A: ${loop_cmd[*]} --histogram FILE"
echo "# B: ${cyclic_cmd[*]}"
echo "# kernel $(uname -r), $(nproc) CPUs, extra load: ${load}, load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-8s %-12s %8s %8s %8s %8s\n' round tool p50_us p99_us max_us samples
for ((r = 1; r <= rounds; r++)); do
  "${loop_cmd[@]}" --histogram "${work}/loop_${r}.hist" > "${work}/loop_${r}.txt"
  read -r p50 p99 max n < <(stats "${work}/loop_${r}.hist")
  printf '%-8s %-12s %8s %8s %8s %8s\n' "${r}" loop "${p50}" "${p99}" "${max}" "${n}"
  loop_p99_round="${p99}"
  "${cyclic_cmd[@]}" > "${work}/cyclic_${r}.hist" 2>&1
  read -r p50 p99 max n < <(stats "${work}/cyclic_${r}.hist")
  printf '%-8s %-12s %8s %8s %8s %8s\n' "${r}" cyclictest "${p50}" "${p99}" "${max}" "${n}"
  awk -v a="${loop_p99_round}" -v b="${p99}" 'BEGIN { if (a ~ /^[0-9]+$/ && b ~ /^[0-9]+$/ && b > 0) printf "%.3f\n", a / b }' >> "${work}/ratios.txt"
done

echo "# load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
read -r lp50 lp99 lmax ln < <(stats "${work}"/loop_*.hist)
read -r cp50 cp99 cmax cn < <(stats "${work}"/cyclic_*.hist)
printf '%-8s %-12s %8s %8s %8s %8s\n' all loop "${lp50}" "${lp99}" "${lmax}" "${ln}"
printf '%-8s %-12s %8s %8s %8s %8s\n' all cyclictest "${cp50}" "${cp99}" "${cmax}" "${cn}"
overruns=$(awk '{ for (i = 1; i <= NF; i++) if ($i ~ /^overruns=/) { split($i, a, "="); s += a[2] } } END { print s + 0 }' "${work}"/loop_*.txt)
ratio=$(awk -v a="${lp99}" -v b="${cp99}" 'BEGIN { if (b + 0 > 0) printf "%.2f", a / b; else print "n/a" }')
ratio50=$(awk -v a="${lp50}" -v b="${cp50}" 'BEGIN { if (b + 0 > 0) printf "%.2f", a / b; else print "n/a" }')
# The per-round p99 ratios: median, quartiles, range.
read -r rn rmin rq1 rmed rq3 rmax < <(sort -n "${work}/ratios.txt" | awk '
  { v[NR] = $1 }
  function q(p,   i) { i = int(p * (NR - 1)) + 1; return v[i] }
  END { if (NR == 0) { print "0 n/a n/a n/a n/a n/a"; exit } med = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2
        printf "%d %.2f %.2f %.2f %.2f %.2f\n", NR, v[1], q(0.25), med, q(0.75), v[NR] }')
echo "per-round p99 ratio (loop/cyclictest) over ${rn} rounds: median ${rmed}, quartiles ${rq1} .. ${rq3}, range ${rmin} .. ${rmax}"
echo "result loop_p50_us=${lp50} loop_p99_us=${lp99} loop_max_us=${lmax} loop_overruns=${overruns}" \
     "cyclictest_p50_us=${cp50} cyclictest_p99_us=${cp99} cyclictest_max_us=${cmax}" \
     "p50_ratio=${ratio50} p99_ratio=${ratio} round_p99_ratio_median=${rmed} round_p99_ratio_q1=${rq1} round_p99_ratio_q3=${rq3}" \
     "target_p99_ratio<=1.2"
