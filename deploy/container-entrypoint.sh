#!/bin/sh
# The image's entrypoint: mecanumd with the flags given to `run`, listening on
# all of the container's interfaces (a published port is useless otherwise).
# A --bind in the flags wins, since the last --bind counts.
#
# Token: MECANUMD_TOKEN, or MECANUMD_TOKEN_FILE naming a file that holds it (a
# mounted secret, e.g. /run/secrets/mecanumd_token); MECANUMD_TOKEN wins.
set -eu
if [ -n "${MECANUMD_TOKEN_FILE:-}" ] && [ -z "${MECANUMD_TOKEN:-}" ]; then
  if [ ! -r "$MECANUMD_TOKEN_FILE" ]; then
    echo "mecanumd: MECANUMD_TOKEN_FILE: cannot read \"$MECANUMD_TOKEN_FILE\" as uid $(id -u) (mount the secret file readable by it)" >&2
    exit 2
  fi
  # $(...) drops the file's trailing newlines.
  MECANUMD_TOKEN=$(cat "$MECANUMD_TOKEN_FILE")
  if [ -z "$MECANUMD_TOKEN" ]; then
    echo "mecanumd: MECANUMD_TOKEN_FILE: \"$MECANUMD_TOKEN_FILE\" is empty" >&2
    exit 2
  fi
  export MECANUMD_TOKEN
fi
exec /usr/local/bin/mecanumd --bind 0.0.0.0 "$@"
