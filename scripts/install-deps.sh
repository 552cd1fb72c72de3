#!/usr/bin/env bash
# Installs the Debian packages mecanumd needs to build, test and benchmark.
#   scripts/install-deps.sh            build, test and benchmark packages
#   scripts/install-deps.sh build      only what compiling mecanumd needs (the Dockerfile's build stage)
#   scripts/install-deps.sh deploy     everything, plus podman, debootstrap and systemd-analyze for
#                                      the deploy tests (tests/deploy) and scripts/podman-build.sh
# Then (except in build mode) the dashboard's pinned JS packages
# (scripts/fetch-web-deps.sh: uPlot for web/, playwright-core for tests/web/,
# ajv and @redocly/cli for tests/contract/). prometheus is there for promtool,
# which lints /metrics (Debian ships promtool only inside it; only promtool is used).
# Idempotent: packages already present are not touched, apt-get runs only when
# something is missing, and npm ci only when a lock file changed. Needs root
# (or sudo) only when it has to install.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

BUILD_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libcpp-httplib-dev nlohmann-json3-dev libspdlog-dev libfmt-dev libboost-dev
  libssl-dev zlib1g-dev libbrotli-dev
  libmosquitto-dev
)
TEST_PACKAGES=(
  git libgtest-dev libgmock-dev libbenchmark-dev
  curl rt-tests wrk procps
  clang libclang-rt-dev llvm
  chromium fonts-dejavu-core
  prometheus
  mosquitto mosquitto-clients
)
# runc: bookworm's crun refuses cgroup v1/v2 hybrid hosts; debootstrap makes the
# debian:bookworm-slim base image where no registry is reachable; systemd has
# systemd-analyze, which checks deploy/mecanumd.service.
DEPLOY_PACKAGES=(podman runc netavark aardvark-dns iptables debootstrap systemd)

case "${1:-}" in
  "") PACKAGES=("${BUILD_PACKAGES[@]}" "${TEST_PACKAGES[@]}") ;;
  build) PACKAGES=("${BUILD_PACKAGES[@]}") ;;
  deploy) PACKAGES=("${BUILD_PACKAGES[@]}" "${TEST_PACKAGES[@]}" "${DEPLOY_PACKAGES[@]}") ;;
  *) echo "usage: $0 [build|deploy]" >&2; exit 2 ;;
esac

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# node and npm: any Node >= 18 with npm will do (this machine has NodeSource's
# nodejs, which carries npm); Debian's own are nodejs + npm. The image's build
# stage (build mode) needs neither: the web packages come in the build context.
web_deps() { if [ "${1:-}" != "build" ]; then exec "$here/fetch-web-deps.sh"; fi; }
if [ "${1:-}" != "build" ] && ! command -v npm >/dev/null 2>&1; then missing+=(nodejs npm); fi

if [ ${#missing[@]} -eq 0 ]; then
  web_deps "${1:-}"
  exit 0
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
web_deps "${1:-}"
