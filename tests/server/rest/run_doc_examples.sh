#!/usr/bin/env bash
# Runs the shell examples of README.md and docs/api.md against a live server,
# so the docs cannot drift from the API.
#
#   run_doc_examples.sh MECANUMD_BINARY JSON_CHECK_BINARY [--print]
#
# Which blocks run: a ```sh fenced block directly after a line
#   <!-- test -->         must exit 0 and print JSON with no API error object
#   <!-- test: error -->  must exit 0 and print JSON that is an API error object
#   <!-- test: text -->   must exit 0 (non-JSON output such as /metrics)
# Blocks run in document order (README first), each with bash -euo pipefail,
# with http://127.0.0.1:8080 replaced by the test server's URL. --print shows
# each block's output (used to refresh the example outputs in the docs).
set -euo pipefail
BIN="$1"; JSON_CHECK="$2"; PRINT="${3:-}"
ROOT="$(cd "$(dirname "$0")/../../.." && pwd)"
cd "$ROOT"
source "$ROOT/tests/server/rest/server_lib.sh"
start_mecanumd "$BIN" --config config/paper_mecanum.json

# Emits NUL-separated records "FILE:LINE\tMODE\tSCRIPT" for the marked blocks.
extract() {
  awk -v file="$1" '
    /^<!-- test(: error|: text)? -->$/ { mode = ($0 ~ /error/) ? "error" : ($0 ~ /text/) ? "text" : "ok"; armed = 1; next }
    armed && /^```sh$/ { inblock = 1; start = NR; body = ""; armed = 0; next }
    inblock && /^```$/ { printf "%s:%d\t%s\t%s%c", file, start, mode, body, 0; inblock = 0; next }
    inblock { body = body $0 "\n"; next }
    { armed = 0 }
  ' "$1"
}

check_err="$(mktemp)"
count=0; failed=0
while IFS=$'\t' read -r -d '' where mode script; do
  count=$((count + 1))
  script="${script//http:\/\/127.0.0.1:8080/$MECANUMD_URL}"
  set +e
  output=$(bash -euo pipefail -c "$script" 2>&1)
  status=$?
  set -e
  verdict="ok"
  if [ $status -ne 0 ]; then
    verdict="exit status $status"
  elif [ "$mode" = "ok" ] && ! printf '%s' "$output" | "$JSON_CHECK" --no-error 2>"$check_err"; then
    verdict="$(cat "$check_err")"
  elif [ "$mode" = "error" ] && ! printf '%s' "$output" | "$JSON_CHECK" --error 2>"$check_err"; then
    verdict="$(cat "$check_err")"
  fi
  if [ "$verdict" != "ok" ]; then
    failed=$((failed + 1))
    printf 'FAIL %s: %s\n--- script\n%s--- output\n%s\n' "$where" "$verdict" "$script" "$output"
  else
    printf 'ok   %s\n' "$where"
  fi
  if [ "$PRINT" = "--print" ]; then printf '%s\n\n' "$output"; fi
done < <(extract README.md; extract docs/api.md)

rm -f "$check_err"
echo "$count doc examples, $failed failed"
[ "$count" -ge 10 ] || { echo "expected at least 10 marked examples"; exit 1; }
[ "$failed" -eq 0 ]
