#!/usr/bin/env bash
# Builds the parser fuzz targets with clang++ -fsanitize=fuzzer,address,undefined and runs each
# for N seconds (default 20), starting from encoder output and the real TREK1000 captures.
# Usage: tests/fuzz/run.sh [SECONDS] [TARGET...]     (targets: trek1000 sc_ahrs dwm1001
# witmotion raw_twr jsonl config; default all; config = the live configuration, noise-file and
# .calib readers, seeded from the examples in docs/). Work dir: build-fuzz/ (override with FUZZ_DIR).
# Exit status is non-zero if any target found a crash; its reproducer is in FUZZ_DIR/crashes/.
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
SECONDS_EACH=${1:-20}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] && TARGETS=(trek1000 sc_ahrs dwm1001 witmotion raw_twr jsonl config)
DIR=${FUZZ_DIR:-$ROOT/build-fuzz}
DATASETS=${UWBFUSE_DATASETS_DIR:-$ROOT/../shared/datasets}
CXX=${CXX_FUZZ:-clang++}

command -v "$CXX" >/dev/null || { echo "run.sh: $CXX not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }

COMMON=(-std=c++20 -O1 -g -I"$ROOT" -I/usr/include/eigen3 -Wall -Wextra)
SRCS=(drivers/parsers/trek1000_parser.cpp drivers/parsers/sc_ahrs_parser.cpp drivers/parsers/dwm1001_parser.cpp
      drivers/parsers/witmotion_parser.cpp drivers/parsers/raw_twr_parser.cpp drivers/parsers/parser_registry.cpp
      drivers/recording/jsonl_reader.cpp fusion/twr/time_of_flight.cpp)
# The configuration target also needs what a configuration refers to (transports, the reference
# experiment's defaults) and the calibration / noise readers.
CONFIG_SRCS=(server/pipeline/live_config.cpp server/pipeline/tag_settings.cpp server/pipeline/storage_config.cpp server/pipeline/http_config.cpp server/pipeline/imu_files.cpp drivers/parsers/sc_ahrs_commands.cpp
      drivers/parsers/dwm1001_commands.cpp drivers/sim/paper_devices.cpp drivers/sim/trek1000_encoder.cpp
      drivers/sim/sc_ahrs_encoder.cpp fusion/sim/paper_scenario.cpp fusion/sim/trajectory.cpp
      drivers/transport/transport_spec.cpp drivers/transport/serial_transport.cpp drivers/transport/serial_ports.cpp
      drivers/transport/tcp_transport.cpp drivers/transport/file_transport.cpp drivers/transport/stdin_transport.cpp)
CONFIG_SRCS+=(drivers/transport/mqtt_transport.cpp server/pipeline/shard.cpp)  # "mqtt", "shard", mqtt:// sources
CONFIG_SRCS+=(server/pipeline/anchor_monitor_config.cpp)  # the "anchor_monitor" object
CONFIG_SRCS+=(server/pipeline/antenna_delays.cpp)  # the "antenna_delays" object
mkdir -p "$DIR/obj" "$DIR/crashes"

# Sources are compiled once with coverage instrumentation, then linked into the targets.
compile_objs() {  # compile_objs SRC... -> appends the objects to the array `out`
  out=()
  for s in "$@"; do
    o="$DIR/obj/$(echo "$s" | tr / _).o"
    if [ ! -f "$o" ] || [ "$ROOT/$s" -nt "$o" ] || [ -n "$(find "$ROOT/drivers" "$ROOT/server/pipeline" "$ROOT/server/cli" -name '*.h' -newer "$o")" ]; then
      echo "compile $s"
      "$CXX" "${COMMON[@]}" -fsanitize=fuzzer-no-link,address,undefined -c "$ROOT/$s" -o "$o"
    fi
    out+=("$o")
  done
}
compile_objs "${SRCS[@]}"
objs=("${out[@]}")
config_objs=()
for t in "${TARGETS[@]}"; do
  if [ "$t" = config ]; then
    compile_objs "${CONFIG_SRCS[@]}"
    config_objs=("${out[@]}")
  fi
done

echo "seeds"
"$CXX" -std=c++20 -O1 -I"$ROOT" -I/usr/include/eigen3 "$ROOT/tests/fuzz/make_seeds.cpp" \
  "$ROOT/drivers/parsers/witmotion_parser.cpp" "$ROOT/drivers/sim/trek1000_encoder.cpp" "$ROOT/drivers/sim/sc_ahrs_encoder.cpp" \
  -o "$DIR/make_seeds"
"$DIR/make_seeds" "$DIR/seeds"
if [ -d "$DATASETS/trek1000-capture" ]; then
  cp "$DATASETS"/trek1000-capture/*.txt "$DIR/seeds/trek1000/"
else
  echo "note: $DATASETS/trek1000-capture not found; trek1000 starts from encoder output only"
fi

# Configuration seeds: every JSON example of the docs (configuration, noise file), and a .calib.
mkdir -p "$DIR/seeds/config"
awk -v dir="$DIR/seeds/config" '
  /^```json/ { n++; f = sprintf("%s/doc_%s_%d.json", dir, FILENAME ~ /allan/ ? "allan" : "config", n); on = 1; next }
  /^```/ { on = 0; next }
  on { print > f }' "$ROOT/docs/configuration.md" "$ROOT/docs/allan.md"
printf '1 0.01 -0.02\n0 1 0.003\n0 0 1\n\n1.01 0 0\n0 0.99 0\n0 0 1.002\n\n0.05\n-0.1\n0.2\n' > "$DIR/seeds/config/acc.calib"

status=0
for t in "${TARGETS[@]}"; do
  echo "== fuzz_$t: build"
  extra=()
  [ "$t" = config ] && extra=("${config_objs[@]}" -lserialport -lmosquitto)
  "$CXX" "${COMMON[@]}" -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
    "$ROOT/tests/fuzz/fuzz_$t.cpp" "${objs[@]}" "${extra[@]}" -o "$DIR/fuzz_$t"
  mkdir -p "$DIR/corpus/$t"
  echo "== fuzz_$t: run ${SECONDS_EACH}s"
  if ! UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 "$DIR/fuzz_$t" -max_total_time="$SECONDS_EACH" \
      -max_len=4096 -timeout=10 -rss_limit_mb=1024 -print_final_stats=1 \
      -artifact_prefix="$DIR/crashes/${t}-" "$DIR/corpus/$t" "$DIR/seeds/$t" > "$DIR/fuzz_$t.log" 2>&1; then
    echo "!! fuzz_$t found a problem: see $DIR/fuzz_$t.log and $DIR/crashes/"
    status=1
  fi
  grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|cov: " "$DIR/fuzz_$t.log" | tail -3 || true
done
exit $status
