#!/usr/bin/env bash
# Installs the Debian packages mecanumd needs to build, test and benchmark,
# then the dashboard's pinned JS packages (scripts/fetch-web-deps.sh: uPlot
# for web/, playwright-core for the browser tests in tests/web/).
# Idempotent: packages already present are not touched, apt-get runs only when
# something is missing, and npm ci only when a lock file changed. Needs root
# (or sudo) only when it has to install Debian packages.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libcpp-httplib-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev libboost-dev
  libssl-dev zlib1g-dev libbrotli-dev
  curl rt-tests wrk procps
  clang libclang-rt-dev llvm
  chromium fonts-dejavu-core
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# node and npm: any Node >= 18 with npm will do (this machine has NodeSource's
# nodejs, which carries npm); Debian's own are nodejs + npm.
if ! command -v npm >/dev/null 2>&1; then missing+=(nodejs npm); fi

if [ ${#missing[@]} -eq 0 ]; then
  exec "$here/fetch-web-deps.sh"
fi

echo "install-deps: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps: missing packages (${missing[*]}) and not root; run as root or install them" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
exec "$here/fetch-web-deps.sh"
