#!/usr/bin/env bash
# Builds the mecanumd image with podman on a machine without a registry (only
# the Debian mirror that apt uses):
#
#   scripts/podman-build.sh [IMAGE]        default IMAGE: localhost/mecanumd:latest
#
# 1. installs podman and debootstrap if missing (scripts/install-deps.sh deploy);
# 2. if podman has no debian:bookworm-slim, makes it: debootstrap --variant=minbase
#    from apt's Debian mirror, slimmed like the official image, with this host's
#    Debian apt sources, imported under the official name (done once);
# 3. podman build --format docker (so HEALTHCHECK is kept) --pull=never.
#
# Where a registry is reachable, plain `podman build --format docker -t mecanumd .`
# or `docker build -t mecanumd .` does the same. Needs root (rootful podman).
# Environment: JOBS (compile jobs inside the build, default 2).
#
# Sourced (tests/deploy), it only defines PODMAN (podman with the flags this
# host needs), PODMAN_RUN_LIMITS and the functions below.
set -euo pipefail

MECANUMD_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BASE_IMAGE=docker.io/library/debian:bookworm-slim

# The mirror's host name stays out of the logs we keep and print.
redact() { sed -E 's#([a-z]+://)[^/[:space:]"]+#\1<mirror>#g'; }

podman_setup() {
  if ! command -v podman >/dev/null || ! command -v debootstrap >/dev/null || ! command -v runc >/dev/null; then
    "$MECANUMD_ROOT/scripts/install-deps.sh" deploy
  fi
  command -v podman >/dev/null || { echo "podman-build: podman is not installed and could not be installed" >&2; return 1; }
  PODMAN=(podman)
  # bookworm's crun 1.8 refuses cgroup v1/v2 hybrid hosts; runc copes.
  if command -v runc >/dev/null; then PODMAN+=(--runtime runc); fi
  grep -qw overlay /proc/filesystems || PODMAN+=(--storage-driver vfs)
  # podman's default RLIMIT_NOFILE (1048576) cannot be set without
  # CAP_SYS_RESOURCE (as in some CI sandboxes): ask for what we have.
  PODMAN_RUN_LIMITS=()
  local capeff
  capeff=$(awk '/^CapEff/ {print $2}' /proc/self/status)
  if (( (16#${capeff:-0} >> 24) % 2 == 0 )); then
    local nproc
    nproc=$(ulimit -Hu); if [ "$nproc" = unlimited ] || [ "$nproc" -gt 32768 ]; then nproc=32768; fi
    PODMAN_RUN_LIMITS=(--ulimit "nofile=$(ulimit -Hn):$(ulimit -Hn)" --ulimit "nproc=$nproc:$nproc")
  fi
}

# Debian bookworm suites of this host's apt configuration, as sources.list lines.
host_debian_sources() {
  apt-get indextargets --format '$(REPO_URI) $(RELEASE) $(COMPONENT)' 'Identifier: Packages' 2>/dev/null |
    awk '$2 ~ /^bookworm(-updates|-security)?$/ { print "deb [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] " $1 " " $2 " " $3 }' |
    sort -u
}

make_base_image() {
  local mirror work root t0
  mirror=$(apt-get indextargets --format '$(REPO_URI) $(RELEASE)' 'Identifier: Packages' 2>/dev/null | awk '$2 == "bookworm" { print $1; exit }')
  [ -n "$mirror" ] || { echo "podman-build: apt has no Debian bookworm source to debootstrap from" >&2; return 1; }
  work=$(mktemp -d /var/tmp/mecanumd-base.XXXXXX)
  root="$work/rootfs"
  t0=$SECONDS
  echo "podman-build: making $BASE_IMAGE with debootstrap (once) ..." >&2
  if ! debootstrap --variant=minbase bookworm "$root" "$mirror" 2>&1 | redact >"$work/debootstrap.log"; then
    tail -n 20 "$work/debootstrap.log" >&2
    base_cleanup "$work"
    echo "podman-build: debootstrap failed" >&2
    return 1
  fi
  # Slim like the official -slim image: no docs, man pages or translations, now and in later apt installs.
  mkdir -p "$root/etc/dpkg/dpkg.cfg.d" "$root/etc/apt/apt.conf.d"
  printf '%s\n' 'path-exclude /usr/share/doc/*' 'path-include /usr/share/doc/*/copyright' 'path-exclude /usr/share/man/*' \
    'path-exclude /usr/share/info/*' 'path-exclude /usr/share/locale/*' 'path-exclude /usr/share/groff/*' \
    'path-exclude /usr/share/lintian/*' >"$root/etc/dpkg/dpkg.cfg.d/slim"
  # ... and no apt package caches (pkgcache.bin, srcpkgcache.bin: ~80 MB in every layer that runs apt).
  printf '%s\n' 'Acquire::Languages "none";' 'APT::Install-Recommends "false";' 'Dir::Cache::pkgcache "";' \
    'Dir::Cache::srcpkgcache "";' >"$root/etc/apt/apt.conf.d/slim"
  find "$root/usr/share/doc" -mindepth 1 ! -name copyright ! -type d -delete
  rm -rf "$root"/usr/share/{man,info,locale,groff,lintian}/* "$root"/var/lib/apt/lists/* "$root"/var/cache/apt/*.bin \
         "$root"/var/cache/apt/archives/*.deb "$root"/var/log/* "$root"/etc/hostname "$root"/etc/resolv.conf
  # apt inside the build uses the same mirror, with the same index checks (a dated snapshot has an expired Valid-Until).
  host_debian_sources >"$root/etc/apt/sources.list"
  apt-config dump | grep -E '^Acquire::(Check-Valid-Until|Check-Date) ' >"$root/etc/apt/apt.conf.d/90host" || true
  : >"$root/etc/machine-id"
  if ! tar --numeric-owner -C "$root" --exclude='./proc/*' --exclude='./sys/*' --exclude='./dev/*' -c . |
       "${PODMAN[@]}" import --change 'CMD ["bash"]' - "$BASE_IMAGE" >/dev/null; then
    base_cleanup "$work"
    echo "podman-build: podman import of the base image failed" >&2
    return 1
  fi
  base_cleanup "$work"
  echo "podman-build: $BASE_IMAGE made in $((SECONDS - t0)) s" >&2
}

base_cleanup() {  # unmount whatever debootstrap left mounted before deleting
  findmnt -rn -o TARGET | awk -v d="$1/" 'index($0, d) == 1' | sort -r | xargs -r -n1 umount -l
  rm -rf --one-file-system "$1"
}

ensure_base_image() {
  (
    flock 9
    "${PODMAN[@]}" image exists "$BASE_IMAGE" || make_base_image
  ) 9>/var/lock/mecanumd-podman-base.lock
}

# build_image IMAGE: podman build of the project's Dockerfile; drops the image the tag had before.
build_image() {
  local image="$1" old new t0=$SECONDS
  old=$("${PODMAN[@]}" image inspect -f '{{.Id}}' "$image" 2>/dev/null || true)
  # The image carries web/node_modules from the checkout (no npm inside the build).
  if [ -x "$MECANUMD_ROOT/scripts/fetch-web-deps.sh" ]; then "$MECANUMD_ROOT/scripts/fetch-web-deps.sh" web; fi
  echo "podman-build: building $image ..." >&2
  if ! "${PODMAN[@]}" build --pull=never --format docker --network host --build-arg "JOBS=${JOBS:-2}" \
      -t "$image" "$MECANUMD_ROOT" 2>&1 | redact; then
    echo "podman-build: podman build failed" >&2
    return 1
  fi
  new=$("${PODMAN[@]}" image inspect -f '{{.Id}}' "$image")
  # Only if nothing else names it (rmi by id would untag another tag's image too).
  if [ -n "$old" ] && [ "$old" != "$new" ] && [ "$("${PODMAN[@]}" image inspect -f '{{len .RepoTags}}' "$old" 2>/dev/null)" = 0 ]; then
    "${PODMAN[@]}" rmi "$old" >/dev/null 2>&1 || true
  fi
  echo "podman-build: built $image in $((SECONDS - t0)) s" >&2
}

if [[ "${BASH_SOURCE[0]}" == "$0" ]]; then
  [ "$(id -u)" -eq 0 ] || { echo "podman-build: run as root (rootful podman)" >&2; exit 1; }
  podman_setup
  ensure_base_image
  build_image "${1:-localhost/mecanumd:latest}"
fi
