# Sourced by the shell tests: starts mecanumd on free ports and stops it on exit.
#   start_mecanumd BINARY [ARGS...]   sets MECANUMD_URL and SERVER_PID
start_mecanumd() {
  local bin="$1"; shift
  SERVER_LOG="$(mktemp /tmp/mecanumd_shell_XXXXXX.log)"
  "$bin" --port 0 --ws-port 0 "$@" >"$SERVER_LOG" 2>&1 &
  SERVER_PID=$!
  trap stop_mecanumd EXIT
  local line="" i
  for i in $(seq 1 200); do
    line=$(grep -o 'listening http=[^ ]*' "$SERVER_LOG" || true)
    [ -n "$line" ] && break
    if ! kill -0 "$SERVER_PID" 2>/dev/null; then cat "$SERVER_LOG" >&2; echo "mecanumd exited during start-up" >&2; exit 1; fi
    sleep 0.05
  done
  [ -n "$line" ] || { cat "$SERVER_LOG" >&2; echo "mecanumd printed no listening line" >&2; exit 1; }
  MECANUMD_URL="http://${line#listening http=}"
  export MECANUMD_URL
}

stop_mecanumd() {
  if [ -n "${SERVER_PID:-}" ] && kill -0 "$SERVER_PID" 2>/dev/null; then
    kill -TERM "$SERVER_PID"
    wait "$SERVER_PID" || { echo "mecanumd exited with $?" >&2; cat "$SERVER_LOG" >&2; }
  fi
  SERVER_PID=""
  rm -f "${SERVER_LOG:-}"
}
