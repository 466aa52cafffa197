#!/usr/bin/env bash
# Installs what vsearch needs from Debian 12's packages (only what is missing; safe to re-run)
# and builds the tree in build/. Used by tools/run.sh; run it alone to set up a machine.
set -euo pipefail
cd "$(dirname "$0")/.."
. tools/lib/packages.sh

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libeigen3-dev liboctomap-dev libopencv-dev libpcl-dev nlohmann-json3-dev
  libwebsocketpp-dev libasio-dev   # the live view's Foxglove WebSocket server (common/live)
  libgtest-dev libgmock-dev libbenchmark-dev
  iproute2 procps openssl libssl-dev zlib1g-dev libzstd-dev python3 python3-zstandard
  docker-compose
  clang-14 libclang-rt-14-dev   # the fuzz targets (tools/fuzz/run.sh, the suite's fuzz_bounded)
)

ensure_packages setup "${PACKAGES[@]}"

JOBS=${VSEARCH_JOBS:-$(nproc)}
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=${VSEARCH_BUILD_TYPE:-Release} >/dev/null
cmake --build build -j "$JOBS" ${VSEARCH_TARGETS:+--target $VSEARCH_TARGETS}

# The live view's test client (tests/live: Foxglove's @foxglove/ws-protocol and OMG IDL decoder,
# pinned by its package-lock.json): for the test suite only, not for an image (VSEARCH_TARGETS).
if [ -z "${VSEARCH_TARGETS:-}" ]; then
  command -v npm > /dev/null || ensure_packages setup nodejs npm
  [ -d tests/live/node_modules/@foxglove/ws-protocol ] || npm ci --prefix tests/live --no-audit --no-fund --loglevel=error
fi
