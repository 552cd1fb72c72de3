#!/usr/bin/env bash
# Builds the libFuzzer targets (CMake preset "fuzz": clang, ASan + UBSan) and
# runs each for a fixed time, then prints per target the executions, exec/s,
# coverage (libFuzzer's cov: edges and ft: features) and what it found.
# Exits non-zero on any crash, leak, timeout or out-of-memory.
#
#   scripts/fuzz.sh                          # every target, 30 s each (make test runs this)
#   FUZZ_SECONDS=3600 scripts/fuzz.sh        # the long run: one hour per target
#   scripts/fuzz.sh fuzz_config              # one target
#
# Environment: FUZZ_SECONDS (per target, default 30), FUZZ_TIMEOUT (s per
# input, default 10), FUZZ_RSS_MB (default 2048), JOBS (build, default 2).
#
# Each target runs on a working corpus in build/fuzz/corpus/<target>: the
# committed seeds (tests/fuzz/corpus/<target>, never written to) are copied in,
# and what a run discovers stays there for the next run. Crash, leak and
# timeout inputs go to build/fuzz/artifacts/<target>/; reproduce one with
# build/fuzz/tests/fuzz/<target> FILE, and commit it as a seed once fixed
# (tests/fuzz/corpus/<target>/crash-NAME).
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_PER_TARGET=${FUZZ_SECONDS:-30}
TIMEOUT_S=${FUZZ_TIMEOUT:-10}
RSS_MB=${FUZZ_RSS_MB:-2048}
ALL_TARGETS=(fuzz_rest_bodies fuzz_config fuzz_ws_messages fuzz_can_frames fuzz_motion_requests)
if [ $# -gt 0 ]; then TARGETS=("$@"); else TARGETS=("${ALL_TARGETS[@]}"); fi

BUILD=build/fuzz
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j "${JOBS:-2}" --target "${TARGETS[@]}"

# Leaks count as failures; UBSan findings stop the run with a stack trace.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:symbolize=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"

failed=0
rows=()
for target in "${TARGETS[@]}"; do
  seeds=tests/fuzz/corpus/$target
  corpus=$BUILD/corpus/$target
  artifacts=$BUILD/artifacts/$target
  log=$BUILD/logs/$target.log
  mkdir -p "$corpus" "$artifacts" "$(dirname "$log")"
  cp -n "$seeds"/* "$corpus"/
  dict=()
  [ -f "tests/fuzz/$target.dict" ] && dict=(-dict="tests/fuzz/$target.dict")
  before=$(find "$artifacts" -type f | wc -l)

  echo "fuzz: $target for ${SECONDS_PER_TARGET} s (log $log)" >&2
  rc=0
  # CPU seconds (user + system) as well as wall time: on a shared machine
  # exec/s per wall-clock second understates the target.
  TIMEFORMAT='%U %S'
  { time "$BUILD/tests/fuzz/$target" "$corpus" "${dict[@]}" \
    -max_total_time="$SECONDS_PER_TARGET" -timeout="$TIMEOUT_S" -rss_limit_mb="$RSS_MB" \
    -detect_leaks=1 -print_final_stats=1 -artifact_prefix="$artifacts/" >"$log" 2>&1 || rc=$?; } 2>"$log.cpu"
  cpu=$(awk '{printf "%.0f", $1 + $2}' "$log.cpu")

  found=$(( $(find "$artifacts" -type f | wc -l) - before ))
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1)
  rss=$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | tail -n 1)
  # The last status line carries the coverage reached: "#N DONE cov: C ft: F corp: ..."
  status=$(grep -E '^#[0-9]+' "$log" | tail -n 1 || true)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$status")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$status")
  files=$(find "$corpus" -type f | wc -l)
  verdict=ok
  if [ "$rc" -ne 0 ] || [ "$found" -ne 0 ]; then
    verdict="FAILED (exit $rc, $found new artifact(s) in $artifacts)"
    failed=1
    grep -E 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error|FUZZ_CHECK|Test unit written' "$log" | head -n 8 >&2 || true
  fi
  rows+=("$(printf '%-18s %10s %8s %6s %6s %6s %7s %6s  %s' "$target" "${execs:-?}" "${rate:-?}" "${cov:-?}" "${ft:-?}" "$files" "${rss:-?}" "${cpu:-?}" "$verdict")")
done

printf '\n%-18s %10s %8s %6s %6s %6s %7s %6s  %s\n' target executions exec/s cov ft corpus rss_mb cpu_s result
printf '%s\n' "${rows[@]}"
printf '(%s s per target, -timeout=%s s, -rss_limit_mb=%s, leak detection on)\n' "$SECONDS_PER_TARGET" "$TIMEOUT_S" "$RSS_MB"
exit "$failed"
