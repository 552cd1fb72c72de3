#!/usr/bin/env bash
# Runs examples/drive_square.sh against a live server and checks that the
# square closes: the final pose is within 0.02 m and 0.05 rad of the start.
#
# Why 0.02 m: the script counts a corner as reached within 0.005 m, then
# stops. The simulated drive has no noise and the odometry integrates the
# measured wheel speeds exactly, so what is left is that tolerance plus the
# distance covered between the last pose read and the stop taking effect: at
# the script's slowest approach speed (0.03 m/s) and a generous 0.2 s for two
# curl calls on a loaded CI machine, 0.006 m; the stop ramp itself adds < 1 mm
# (120 rad/s^2). Worst case ~0.012 m; 0.02 m leaves margin for scheduling
# hiccups without hiding a broken world frame (a wrong heading would miss by
# decimetres). Heading: held at the start heading by the script, 0.05 rad.
#
#   run_drive_square.sh MECANUMD_BINARY
set -euo pipefail
BIN="$1"
ROOT="$(cd "$(dirname "$0")/../../.." && pwd)"
cd "$ROOT"
source "$ROOT/tests/server/rest/server_lib.sh"
start_mecanumd "$BIN" --config config/paper_mecanum.json

out=$(examples/drive_square.sh)
echo "$out"
start=$(echo "$out" | sed -n 's/^start pose: //p')
final=$(echo "$out" | sed -n 's/^final pose: //p')
[ -n "$start" ] && [ -n "$final" ] || { echo "no start/final pose line"; exit 1; }
[ "$(echo "$out" | grep -c '^corner: ')" -eq 4 ] || { echo "expected 4 corners"; exit 1; }
awk -v s="$start" -v f="$final" 'BEGIN {
  split(s, a, /[ =]/); split(f, b, /[ =]/)   # x= X y= Y theta= T
  dx = b[2] - a[2]; dy = b[4] - a[4]; dt = b[6] - a[6]
  d = sqrt(dx * dx + dy * dy)
  printf "closing error: %.4f m, %.4f rad\n", d, dt
  if (d > 0.02 || dt > 0.05 || dt < -0.05) exit 1
}'
