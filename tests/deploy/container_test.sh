#!/usr/bin/env bash
# The container image, built and run for real with podman (ctest label
# "container"). It builds the Dockerfile (scripts/podman-build.sh: the base
# image is made offline once, later runs reuse it and the layer cache), then:
#   - the image: under 150 MB, no missing shared library, a non-root user;
#   - a start on 0.0.0.0 without a token is refused, saying how to pass one;
#   - a container with the token in a mounted secret file (MECANUMD_TOKEN_FILE),
#     ports published on 127.0.0.1: GET /api/v1/state, the token enforced, a
#     twist that moves the simulated robot, the e-stop latch, WebSocket
#     telemetry (ws_probe), the dashboard page and its files, the HEALTHCHECK,
#     no real time without the capabilities (realtime false, the warning names
#     the flags), a clean exit on `podman stop`;
#   - with --cap-add SYS_NICE --cap-add IPC_LOCK (and an RT budget on cgroup v1)
#     the loop runs SCHED_FIFO: realtime true.
# Without podman it installs it (scripts/install-deps.sh deploy), and fails if
# that is impossible: this is the only check of the Dockerfile.
#
#   container_test.sh WS_PROBE JSON_CHECK
set -euo pipefail
WS_PROBE="$1"
JSON_CHECK="$2"
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
T_START=$SECONDS

fail() { echo "FAIL: $*"; exit 1; }
[ "$(id -u)" -eq 0 ] || fail "needs root (rootful podman); run the tests as root"

# shellcheck source=../../scripts/podman-build.sh
source "$ROOT/scripts/podman-build.sh"
podman_setup || fail "podman is missing and scripts/install-deps.sh deploy could not install it"

# One image and one set of containers per checkout, so two checkouts on one machine do not collide.
TAG="$(basename "$ROOT" | tr -c 'a-z0-9_.\n-' '-')-$(printf '%s' "$ROOT" | sha1sum | cut -c1-8)"
IMAGE="localhost/mecanumd-test:$TAG"
CTR="mecanumd-test-$TAG"
SCRATCH=$(mktemp -d /tmp/mecanumd_container_XXXXXX)
remove_containers() { for c in "$CTR" "$CTR-rt" "$CTR-refused"; do "${PODMAN[@]}" rm -f -t 2 "$c" >/dev/null 2>&1 || true; done; }
trap 'remove_containers; rm -rf "$SCRATCH"' EXIT
remove_containers   # leftovers of an interrupted run

t=$SECONDS
ensure_base_image || fail "could not make the debian:bookworm-slim base image"
T_BASE=$((SECONDS - t))
t=$SECONDS
build_image "$IMAGE" >"$SCRATCH/build.log" 2>&1 || { tail -n 40 "$SCRATCH/build.log"; fail "podman build failed"; }
T_BUILD=$((SECONDS - t))
echo "image $IMAGE built in ${T_BUILD} s (base image step ${T_BASE} s)"

# ---------------------------------------------------------------- the image
size_bytes=$("${PODMAN[@]}" image inspect -f '{{.Size}}' "$IMAGE")
size_mb=$(( (size_bytes + 500000) / 1000000 ))
echo "image size: ${size_mb} MB"
[ "$size_mb" -lt 150 ] || fail "image is ${size_mb} MB, over the 150 MB target"

missing=$("${PODMAN[@]}" run --rm "${PODMAN_RUN_LIMITS[@]}" --entrypoint ldd "$IMAGE" /usr/local/bin/mecanumd 2>/dev/null | grep 'not found' || true)
[ -z "$missing" ] || fail "shared libraries missing in the image: $missing"

user=$("${PODMAN[@]}" image inspect -f '{{.Config.User}}' "$IMAGE")
uid=$("${PODMAN[@]}" run --rm "${PODMAN_RUN_LIMITS[@]}" --entrypoint id "$IMAGE" -u 2>/dev/null)
echo "image user: $user (uid $uid)"
[ -n "$user" ] && [ "$uid" != 0 ] || fail "the image runs as root (USER '$user', uid $uid)"

# -------------------------------------------- no token on 0.0.0.0: refused
set +e
refused=$("${PODMAN[@]}" run --name "$CTR-refused" "${PODMAN_RUN_LIMITS[@]}" "$IMAGE" 2>&1)
refused_rc=$?
set -e
"${PODMAN[@]}" rm -f "$CTR-refused" >/dev/null 2>&1 || true
echo "start without a token: exit $refused_rc: $(grep -v "^time=" <<<"$refused")"
[ "$refused_rc" -ne 0 ] || fail "a start without a token on 0.0.0.0 was not refused"
for want in "refusing to listen on 0.0.0.0 without an API token" "MECANUMD_TOKEN" "in a container: run -e MECANUMD_TOKEN=" "MECANUMD_TOKEN_FILE"; do
  [[ "$refused" == *"$want"* ]] || fail "the refusal does not say \"$want\""
done

# ------------------------------------- the main container, token from a file
TOKEN="container-test-$RANDOM$RANDOM"
mkdir -p "$SCRATCH/secrets"
printf '%s\n' "$TOKEN" >"$SCRATCH/secrets/token"
chmod 0644 "$SCRATCH/secrets/token"   # the container's user must read it; $SCRATCH itself is 0700

# run_container NAME ARGS...: starts it with both ports published on free
# 127.0.0.1 ports; sets HTTP_PORT and WS_PORT; waits for /healthz.
run_container() {
  local name="$1"; shift
  # stderr to a file: without systemd, podman complains that it cannot schedule
  # the HEALTHCHECK timer (the check itself still runs with `podman healthcheck run`).
  "${PODMAN[@]}" run -d --name "$name" "${PODMAN_RUN_LIMITS[@]}" -p 127.0.0.1::8080 -p 127.0.0.1::8081 "$@" \
      >/dev/null 2>"$SCRATCH/run-$name.log" || { cat "$SCRATCH/run-$name.log"; fail "podman run $name failed"; }
  HTTP_PORT=$("${PODMAN[@]}" port "$name" 8080/tcp | head -n1 | sed 's/.*://')
  WS_PORT=$("${PODMAN[@]}" port "$name" 8081/tcp | head -n1 | sed 's/.*://')
  [ -n "$HTTP_PORT" ] && [ -n "$WS_PORT" ] || fail "no published ports for $name"
  local deadline=$((SECONDS + 60))
  until curl -sf -m 2 -o /dev/null "http://127.0.0.1:$HTTP_PORT/healthz"; do
    if [ "$("${PODMAN[@]}" inspect -f '{{.State.Running}}' "$name")" != true ]; then
      "${PODMAN[@]}" logs "$name" 2>&1 | tail -n 20
      fail "$name stopped during start-up"
    fi
    [ $SECONDS -lt $deadline ] || { "${PODMAN[@]}" logs "$name" 2>&1 | tail -n 20; fail "$name: no /healthz answer within 60 s"; }
    sleep 0.5
  done
}
URL() { echo "http://127.0.0.1:$HTTP_PORT$1"; }
# http METHOD PATH [BODY] [AUTH]: prints "STATUS BODY"
http() {
  local args=(-s -m 5 -o "$SCRATCH/body" -w '%{http_code}' -X "$1")
  [ -n "${3:-}" ] && args+=(-H 'Content-Type: application/json' -d "$3")
  [ -n "${4:-}" ] && args+=(-H "Authorization: Bearer $4")
  local code
  code=$(curl "${args[@]}" "$(URL "$2")") || true
  echo "$code $(cat "$SCRATCH/body" 2>/dev/null)"
}
expect_status() {  # expect_status WANT "STATUS BODY" WHAT
  [ "${2%% *}" = "$1" ] || fail "$3: expected HTTP $1, got: $2"
}
state() { curl -sf -m 5 "$(URL /api/v1/state)" | "$JSON_CHECK" "$1"; }
# wait_state POINTER VALUE: the loop applies a command at its next cycle, and at
# normal priority on a loaded machine that may take a while: up to 5 s.
wait_state() {
  local deadline=$((SECONDS + 5))
  until [ "$(state "$1")" = "$2" ]; do
    [ $SECONDS -lt $deadline ] || return 1
    sleep 0.05
  done
}

t=$SECONDS
run_container "$CTR" -v "$SCRATCH/secrets/token:/run/secrets/mecanumd_token:ro" \
  -e MECANUMD_TOKEN_FILE=/run/secrets/mecanumd_token "$IMAGE"
echo "container up in $((SECONDS - t)) s (http 127.0.0.1:$HTTP_PORT, ws 127.0.0.1:$WS_PORT)"

r=$(http GET /api/v1/state)
expect_status 200 "$r" "GET /api/v1/state"
[ "$(state /backend/kind)" = sim ] || fail "backend is not the simulated drive"
[ "$(state /mode)" = idle ] || fail "a fresh container is not idle: $(state /mode)"

r=$(http POST /api/v1/cmd/twist '{"vx":0.2}')
expect_status 401 "$r" "a twist without the token from MECANUMD_TOKEN_FILE"

x0=$(state /pose/x)
for _ in 1 2 3 4 5 6; do   # hold the command past the 0.5 s watchdog for ~1.2 s
  r=$(http POST /api/v1/cmd/twist '{"vx":0.2}' "$TOKEN")
  expect_status 200 "$r" "POST /api/v1/cmd/twist"
  sleep 0.2
done
x1=$(state /pose/x)
mode=$(state /mode)
echo "twist vx=0.2 m/s for ~1.2 s: pose.x $x0 -> $x1, mode $mode"
awk -v a="$x0" -v b="$x1" 'BEGIN { exit !(b - a > 0.05) }' || fail "the twist did not move the simulated robot (x $x0 -> $x1)"

r=$(http POST /api/v1/estop "" "$TOKEN")
expect_status 200 "$r" "POST /api/v1/estop"
wait_state /estop true || fail "the e-stop is not latched in the state"
r=$(http POST /api/v1/cmd/twist '{"vx":0.2}' "$TOKEN")
expect_status 409 "$r" "a twist while the e-stop is latched"
[[ "$r" == *estop_latched* ]] || fail "the refused twist does not say estop_latched: $r"
r=$(http DELETE /api/v1/estop "" "$TOKEN")
expect_status 200 "$r" "DELETE /api/v1/estop"
wait_state /estop false || fail "the e-stop did not clear"
echo "e-stop: latched, motion refused with 409 estop_latched, cleared"

"$WS_PROBE" "$WS_PORT" "$TOKEN" || fail "WebSocket telemetry from the container"

r=$(http GET /)
expect_status 200 "$r" "the dashboard page GET /"
page="${r#* }"
[[ "$page" == *"<title>"* ]] || fail "GET / is not the dashboard page"
# Every file the page refers to by a relative path is served (scripts, styles, web/node_modules packages).
assets=$(printf '%s' "$page" | grep -oE '(src|href)="[^"#?]+"' | sed -E 's/^(src|href)="//; s/"$//' | grep -vE '^([a-z]+:|//)' | sort -u || true)
n_assets=0
for a in $assets; do
  case "$a" in /*) path="$a" ;; *) path="/$a" ;; esac
  code=$(curl -s -m 5 -o /dev/null -w '%{http_code}' "$(URL "$path")")
  [ "$code" = 200 ] || fail "the dashboard's $path answers $code"
  n_assets=$((n_assets + 1))
done
echo "dashboard: GET / and its $n_assets linked files answer 200"

"${PODMAN[@]}" healthcheck run "$CTR" >/dev/null 2>&1 || fail "the image's HEALTHCHECK does not pass on a healthy container"
echo "HEALTHCHECK: healthy"

proc_uid=$("${PODMAN[@]}" exec "$CTR" awk '/^Uid:/ { print $2 }' /proc/1/status)
[ "$proc_uid" != 0 ] || fail "mecanumd runs as root in the container"
echo "mecanumd runs as uid $proc_uid"

[ "$(state /loop/realtime)" = false ] || fail "realtime is true without --cap-add SYS_NICE"
logs=$("${PODMAN[@]}" logs "$CTR" 2>&1)
[[ "$logs" == *"in a container add --cap-add SYS_NICE"* ]] || fail "no start-up warning naming --cap-add SYS_NICE: $(grep -m1 real-time <<<"$logs")"
[[ "$logs" == *"--cap-add IPC_LOCK"* ]] || fail "no start-up warning naming --cap-add IPC_LOCK"
echo "without capabilities: realtime false, warned: $(grep -o 'in a container add[^.]*' <<<"$logs" | head -n1)"

"${PODMAN[@]}" stop -t 10 "$CTR" >/dev/null
rc=$("${PODMAN[@]}" inspect -f '{{.State.ExitCode}}' "$CTR")
[ "$rc" = 0 ] || fail "mecanumd exited $rc on podman stop (SIGTERM), not 0"
"${PODMAN[@]}" logs "$CTR" 2>&1 | grep -q 'stopped' || fail "no clean shutdown in the logs"
echo "podman stop: clean exit 0"
"${PODMAN[@]}" rm -f "$CTR" >/dev/null

# -------------------------------------------------- real time in a container
RT_ARGS=(--cap-add SYS_NICE --cap-add IPC_LOCK)
# cgroup v1 with RT group scheduling: a new cgroup has no RT budget
# (cpu.rt_runtime_us = 0) and SCHED_FIFO fails even with CAP_SYS_NICE; podman's
# default parent has none to hand out, so the container hangs off the root.
if [ -f /sys/fs/cgroup/cpu/cpu.rt_runtime_us ]; then
  RT_ARGS+=(--cgroup-parent=/ --cpu-rt-period=1000000 --cpu-rt-runtime=500000)
fi
run_container "$CTR-rt" "${RT_ARGS[@]}" -e MECANUMD_TOKEN="$TOKEN" "$IMAGE"
rt=$(state /loop/realtime)
logs=$("${PODMAN[@]}" logs "$CTR-rt" 2>&1)
echo "with ${RT_ARGS[*]}: realtime $rt; $(grep -o 'loop [0-9]* Hz, [^,]*, memory [a-z ]*' <<<"$logs" | head -n1)"
[ "$rt" = true ] || { grep real-time <<<"$logs" || true; fail "realtime is not true with ${RT_ARGS[*]}"; }
[[ "$logs" != *"real-time setup incomplete"* ]] || fail "real-time warning despite the capabilities: $(grep -m1 real-time <<<"$logs")"

echo "PASS: image ${size_mb} MB, build ${T_BUILD} s, whole test $((SECONDS - T_START)) s"
