# Shared by the bench scripts (sourced): ports, state fields, cyclictest's p99.

# wait_port LOGFILE -> prints the port of mecanumd's (or bare_httplib's) "listening http=HOST:PORT".
wait_port() {
  local i
  for i in $(seq 1 200); do
    if grep -q 'listening http=' "$1"; then grep -o 'listening http=[^ ]*' "$1" | head -1 | sed 's/.*://'; return; fi
    sleep 0.05
  done
  echo "no listening line in $1" >&2; cat "$1" >&2; exit 1
}

# wait_ws_port LOGFILE -> the WebSocket port of mecanumd's start-up line.
wait_ws_port() { grep -o 'ws=[^ ]*' "$1" | head -1 | sed 's/.*://'; }

# loop_p99_us STATE_URL -> the loop's wake-up p99 (us) over the last 1 s window.
# (curl's output has no final newline, so the value is echoed on a line of its own)
loop_p99_us() {
  curl -s "$1" | sed -n 's/.*"latency_us":{\([^}]*\)}.*/\1/p' | sed -n 's/.*"p99":\([0-9.e+-]*\).*/\1/p'
}

# cyclic_p99_us FILE -> the p99 (us) of a cyclictest -h run's histogram, overflows counted.
cyclic_p99_us() {
  awk '
    /^# Histogram Overflows:/ { over += $4; next } /^#/ { next }
    NF == 2 { h[$1 + 0] += $2; n += $2 }
    END { n += over; r = int(0.99 * n); if (r < 0.99 * n) r++; s = 0
          for (v = 0; v <= 20000; v++) { if (!(v in h)) continue; s += h[v]; if (s >= r) { print v; exit } } print 20000 }' "$1"
}

# median: of the numbers on stdin.
median() { grep . | sort -n | awk '{ v[NR] = $1 } END { if (NR == 0) print "nan"; else printf "%.1f\n", v[int((NR + 1) / 2)] }'; }

# nanosleep_flag: cyclictest's -n where this version still takes it.
nanosleep_flag() { if cyclictest --help 2>&1 | grep -q -- '--nanosleep'; then echo "-n"; fi; }

# cyclic_window_p99s FILE -> from a cyclictest -v run at 1 kHz (lines "thread: loop: latency"),
# the p99 (us) of each 1 s window (1000 samples), one per line: comparable with the
# loop's own 1 s windows (GET /api/v1/state loop.latency_us.p99).
cyclic_window_p99s() {
  awk '$1 == "0:" && NF == 3 { print int($2 / 1000), $3 + 0 }' "$1" | sort -k1,1n -k2,2n | awk '
    function emit() { if (m >= 500) { r = int(0.99 * m); if (r < 0.99 * m) r++; print a[r] } }  # a partial last window is left out
    $1 != w { if (NR > 1) emit(); w = $1; m = 0 }
    { a[++m] = $2 }
    END { if (NR > 0) emit() }'
}
