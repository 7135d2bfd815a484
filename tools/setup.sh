#!/usr/bin/env bash
# Installs what is missing (Debian 12, as root), then configures and builds uwbfuse into build/.
# Sourced by tools/run.sh and tools/test.sh; safe to run again (does only what is needed).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

packages=(build-essential cmake pkg-config git python3
          libeigen3-dev libboost-dev libboost-system-dev nlohmann-json3-dev
          libsqlite3-dev sqlite3 libserialport-dev catch2
          libdragonbox-dev libfast-float-dev  # double <-> decimal (CSV export, JSONL recordings)
          libssl-dev openssl  # TLS (serve --tls-cert); the openssl tool makes the tests' certificates
          libvalijson-dev  # JSON Schema validation of real responses in the tests (header-only)
          libmosquitto-dev  # the MQTT client (sources on a broker, serve --mqtt)
          libpq-dev)  # the PostgreSQL client (serve --db postgresql://...)
# The test command also needs the browser test's Chromium and Node, and clang for the fuzzers.
if [ "${UWBFUSE_WITH_BROWSER:-0}" = 1 ]; then
  packages+=(chromium clang libclang-rt-14-dev
             prometheus  # promtool checks a live /metrics
             mosquitto mosquitto-clients  # the broker the MQTT tests start, and its clients
             postgresql-15)  # the throw-away clusters the PostgreSQL tests start (initdb, pg_ctl)
  # Node and npm may come from outside Debian (as on the developers' machines): any working pair.
  command -v node >/dev/null && command -v npm >/dev/null || packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  if [ "$(id -u)" != 0 ]; then
    echo "setup: need root to install packages: run as root, or install them: apt-get install ${missing[*]}" >&2
    exit 1
  fi
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

build_type=${UWBFUSE_BUILD_TYPE:-Release}
cmake -S . -B build -DCMAKE_BUILD_TYPE="$build_type" ${UWBFUSE_CMAKE_ARGS:-} >/dev/null
echo "setup: building (${build_type}, $(nproc) jobs)..."
# tools/run.sh builds only the server (UWBFUSE_BUILD_TARGET=uwbfuse); tools/test.sh builds all.
cmake --build build -j"$(nproc)" ${UWBFUSE_BUILD_TARGET:+--target "$UWBFUSE_BUILD_TARGET"}
