#!/usr/bin/env bash
# Drives a square through the REST API with world-frame twists, closing the
# loop on the odometry pose from GET /api/v1/state, and prints the final pose.
# Needs only curl, sed and awk, and a running mecanumd:
#
#   make run                       # in another terminal
#   examples/drive_square.sh       # 0.5 m square, counter-clockwise
#
# Environment:
#   MECANUMD_URL    server (default http://127.0.0.1:8080)
#   MECANUMD_TOKEN  API token, if the server has one
#   SIDE_M          side of the square in metres (default 0.5)
#
# How: for each corner the script sends a world-frame twist pointing at it,
# plus a yaw rate that holds the start heading, and reads the pose back in the
# same curl call; a corner counts as reached within TOLERANCE_M = 0.005 m.
# The speed is 0.25 * distance / dt, between 0.03 and 0.4 m/s (below 0.03
# only where 0.25 * distance / dt is), where dt is the measured time of one
# iteration (curl's and awk's start-up are most of it: ~50 ms on an idle
# machine, several times that on a busy one). The pose a command is computed
# from is one iteration old by the time the command lands, and the command
# holds until the next one, so this bound keeps each iteration's travel to
# about half the remaining distance: the robot closes in without overshooting,
# on a slow machine just more slowly. Commands repeat well inside the 0.5 s
# watchdog (if they did not, the robot would stop, not run away). Needs bash
# >= 5 (EPOCHREALTIME).
set -euo pipefail

URL="${MECANUMD_URL:-http://127.0.0.1:8080}"
SIDE_M="${SIDE_M:-0.5}"
TOLERANCE_M=0.005
LEG_TIMEOUT_S=15
AUTH=()
if [ -n "${MECANUMD_TOKEN:-}" ]; then AUTH=(-H "Authorization: Bearer ${MECANUMD_TOKEN}"); fi

# curl options shared by every transfer.
OPTS=(-sS --fail-with-body "${AUTH[@]}")

# Reads a state JSON on stdin and prints "x y theta" of its pose.
pose_of() {
  awk '{ if (!match($0, /"pose":\{[^}]*\}/)) exit 1
         n = split(substr($0, RSTART + 8, RLENGTH - 9), kv, /[,:]/)
         for (i = 1; i < n; i += 2) { k = kv[i]; gsub(/"/, "", k); v[k] = kv[i + 1] }
         print v["x"], v["y"], v["theta"] }'
}

state() { curl "${OPTS[@]}" "$URL/api/v1/state"; }

# Sends a world-frame twist "vx vy wz" and prints the state right after it.
twist_then_state() {
  curl "${OPTS[@]}" -o /dev/null -H 'Content-Type: application/json' \
    -d "{\"vx\":$1,\"vy\":$2,\"wz\":$3,\"frame\":\"world\"}" "$URL/api/v1/cmd/twist" \
    --next "${OPTS[@]}" "$URL/api/v1/state"
}

stop() { curl -sS -o /dev/null "${AUTH[@]}" -X POST "$URL/api/v1/cmd/stop" || true; }
trap stop EXIT

read -r x0 y0 theta0 < <(state | pose_of) || true
if [ -z "${theta0:-}" ]; then echo "drive_square: cannot read the pose from $URL/api/v1/state (is mecanumd running?)" >&2; exit 1; fi
echo "start pose: x=$x0 y=$y0 theta=$theta0"

# Reads a state JSON on stdin; prints the twist "vx vy wz" toward (tx, ty), or
# "done" within the tolerance. One awk per iteration: process start-up is the
# slow part of this loop.
step() {
  awk -v tx="$1" -v ty="$2" -v th0="$theta0" -v tol="$TOLERANCE_M" -v dt="$3" '{
    if (!match($0, /"pose":\{[^}]*\}/)) exit 1
    n = split(substr($0, RSTART + 8, RLENGTH - 9), kv, /[,:]/)
    for (i = 1; i < n; i += 2) { k = kv[i]; gsub(/"/, "", k); p[k] = kv[i + 1] }
    dx = tx - p["x"]; dy = ty - p["y"]; d = sqrt(dx * dx + dy * dy)
    if (d < tol) { print "done"; exit }
    v = 0.25 * d / dt; if (v > 0.4) v = 0.4; if (v < 0.03) v = 0.03
    if (v > 0.25 * d / dt) v = 0.25 * d / dt
    e = p["theta"] - th0; pi = atan2(0, -1); while (e > pi) e -= 2 * pi; while (e < -pi) e += 2 * pi
    printf "%.6f %.6f %.6f\n", v * dx / d, v * dy / d, -2 * e }'
}

now_us() { echo "${EPOCHREALTIME/./}"; }

current=$(state)
for corner in "1 0" "1 1" "0 1" "0 0"; do
  read -r cx cy <<< "$corner"
  tx=$(awk -v a="$x0" -v c="$cx" -v s="$SIDE_M" 'BEGIN { print a + c * s }')
  ty=$(awk -v a="$y0" -v c="$cy" -v s="$SIDE_M" 'BEGIN { print a + c * s }')
  deadline=$((SECONDS + LEG_TIMEOUT_S))
  last_us=$(now_us)
  dt=0.1
  while true; do
    cmd=$(printf '%s\n' "$current" | step "$tx" "$ty" "$dt")
    [ "$cmd" = "done" ] && break
    if [ "$SECONDS" -ge "$deadline" ]; then
      echo "drive_square: corner ($tx, $ty) not reached within ${LEG_TIMEOUT_S} s" >&2
      exit 1
    fi
    # shellcheck disable=SC2086
    current=$(twist_then_state $cmd)
    # dt: one whole iteration, the time this command will hold before the next.
    t_us=$(now_us)
    dt_us=$((t_us - last_us)); last_us=$t_us
    [ "$dt_us" -lt 10000 ] && dt_us=10000
    dt="0.$(printf '%06d' $((dt_us % 1000000)))"; dt="$((dt_us / 1000000))${dt#0}"
  done
  echo "corner: x=$tx y=$ty reached"
done

stop
sleep 0.3  # let the stop ramp finish before reading the pose
read -r x y theta < <(state | pose_of)
echo "final pose: x=$x y=$y theta=$theta"
