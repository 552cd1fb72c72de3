#!/usr/bin/env bash
# deploy/mecanumd.service passes `systemd-analyze verify` with nothing to say:
# systemd only warns about unknown keys and bad values (and still exits 0), so
# any output is a failure. The unit is checked as installed, under a scratch
# root holding the systemd units of this host and the built binary at the
# unit's ExecStart path, and a deliberately broken copy must be caught.
#
#   systemd_unit_test.sh MECANUMD_BINARY
set -euo pipefail
BIN="$1"
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
UNIT="$ROOT/deploy/mecanumd.service"
command -v systemd-analyze >/dev/null || "$ROOT/scripts/install-deps.sh" deploy
command -v systemd-analyze >/dev/null || { echo "FAIL: systemd-analyze missing and scripts/install-deps.sh deploy did not install it"; exit 1; }

scratch=$(mktemp -d /tmp/mecanumd_unit_XXXXXX)
trap 'rm -rf "$scratch"' EXIT
mkdir -p "$scratch/etc/systemd/system" "$scratch/usr/lib/systemd"
cp -a /usr/lib/systemd/system "$scratch/usr/lib/systemd/"
exec_path=$(sed -n 's/^ExecStart=\([^ ]*\).*/\1/p' "$UNIT")
[ -n "$exec_path" ] || { echo "FAIL: no ExecStart in $UNIT"; exit 1; }
mkdir -p "$scratch$(dirname "$exec_path")"
cp "$BIN" "$scratch$exec_path"

verify() {  # verify NAME: prints systemd-analyze's complaints, fails on any
  local out
  out=$(systemd-analyze verify --man=no --root="$scratch" "$1" 2>&1) || { echo "$out"; return 1; }
  [ -z "$out" ] || { echo "$out"; return 1; }
}

cp "$UNIT" "$scratch/etc/systemd/system/mecanumd.service"
if ! verify mecanumd.service; then echo "FAIL: systemd-analyze verify deploy/mecanumd.service"; exit 1; fi
echo "systemd-analyze verify deploy/mecanumd.service: clean"

# The check itself must bite: a misspelt sandboxing key is caught.
sed 's/^ProtectSystem=/ProtectSytem=/' "$UNIT" >"$scratch/etc/systemd/system/broken.service"
if verify broken.service >/dev/null; then echo "FAIL: a misspelt key went unnoticed"; exit 1; fi

# The settings the deploy docs promise are really in the unit.
for want in 'AmbientCapabilities=CAP_SYS_NICE CAP_IPC_LOCK' 'LimitRTPRIO=' 'LimitMEMLOCK=' 'LoadCredential=token:' \
            'Restart=on-failure' 'ProtectSystem=strict' 'NoNewPrivileges=yes' 'DynamicUser=yes'; do
  grep -q "^$want" "$UNIT" || { echo "FAIL: $UNIT lacks $want"; exit 1; }
done

# For the record: systemd's own exposure score of the sandbox (lower is safer).
systemd-analyze security --offline=yes --root="$scratch" mecanumd.service 2>/dev/null | tail -n 1 || true
echo "PASS"
