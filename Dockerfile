# mecanumd container image: a build stage with the README's Debian packages and
# CMake preset, and a small runtime stage with the binary, config/ and web/.
#
#   podman build --format docker -t mecanumd .      (or: docker build -t mecanumd .)
#   podman run --rm -p 8080:8080 -p 8081:8081 -e MECANUMD_TOKEN=secret mecanumd
#
# Real time needs --cap-add SYS_NICE --cap-add IPC_LOCK (and --cpu-rt-runtime on
# cgroup v1 hosts); SocketCAN needs --network host. See docs/deploy.md.

FROM debian:bookworm-slim AS build
ARG JOBS=2
WORKDIR /src
# The package list first, so the apt layer is reused until it changes.
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN scripts/install-deps.sh build \
 && apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends ccache
# Only what the binary is built from: docs, tests and web/ changes do not rebuild it.
COPY CMakeLists.txt CMakePresets.json ./
COPY core core
COPY server server
COPY cli cli
# ccache in a build cache mount: a rebuild after a source change recompiles only
# what changed (the layer cache alone would recompile everything).
RUN --mount=type=cache,target=/root/.cache/ccache \
    CMAKE_CXX_COMPILER_LAUNCHER=ccache cmake --preset release -DMECANUMD_BUILD_TESTS=OFF -DMECANUMD_BUILD_BENCH=OFF >/dev/null \
 && cmake --build --preset release -j "$JOBS" --target mecanumd \
 && strip build/release/server/mecanumd

FROM debian:bookworm-slim
# The shared libraries the binary links (Debian's cpp-httplib, spdlog and fmt are
# shared libraries; OpenSSL, brotli and zlib come with cpp-httplib's package;
# libmosquitto1 is the MQTT client of the VDA 5050 adapter, docs/fleet.md).
# The container test runs ldd in the image, so a missing one fails there.
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      libcpp-httplib0.11 libspdlog1.10 libfmt9 libmosquitto1 \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/cache/apt/archives/*.deb \
 && useradd --system --uid 10001 --user-group --no-create-home --home-dir /opt/mecanumd --shell /usr/sbin/nologin mecanumd
WORKDIR /opt/mecanumd
COPY --from=build /src/build/release/server/mecanumd /usr/local/bin/mecanumd
COPY deploy/container-entrypoint.sh /usr/local/bin/mecanumd-entrypoint
COPY deploy/container-healthcheck.sh /usr/local/bin/mecanumd-healthcheck
COPY config config
COPY web web
USER mecanumd:mecanumd
EXPOSE 8080 8081
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 CMD ["/usr/local/bin/mecanumd-healthcheck"]
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/mecanumd-entrypoint"]
