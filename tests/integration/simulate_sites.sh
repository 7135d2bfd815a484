#!/usr/bin/env bash
# `uwbfuse simulate --scenario NAME` for every site scenario (docs/simulator.md, "Site scenarios"):
# the recording is well formed (anchor lines first, then every line in time order, the expected
# line types), `uwbfuse replay` reads it without a malformed line and makes fixes, the same seed
# gives the same file and another seed a different one; the flags do what they say; bad values
# and unknown scenarios are usage errors (exit 2) that name the valid choices.
set -euo pipefail
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

check_recording() {  # name file
  python3 - "$1" "$2" <<'PY'
import json, sys
name, path = sys.argv[1], sys.argv[2]
lines = [json.loads(l) for l in open(path)]
types = [l["type"] for l in lines]
n_anchor = types.count("anchor")
errors = []
if types[:n_anchor] != ["anchor"] * n_anchor or n_anchor < 4:
    errors.append(f"{n_anchor} anchor lines, not all first")
ts = [l["t"] for l in lines if "t" in l]
if any(b < a for a, b in zip(ts, ts[1:])):
    errors.append("lines out of time order")
for t in ("truth", "imu", "range", "anchor_range"):
    if types.count(t) < 100:
        errors.append(f"only {types.count(t)} {t} lines")
ranges = [l for l in lines if l["type"] == "range"]
if len({l["t"] for l in ranges}) != len(ranges):
    errors.append("two ranges share a stamp (TDMA: one anchor at a time)")
if not all("rssi" in l for l in ranges):
    errors.append("a range without rssi")
gaps = [l["rssi"] - l["fp_rssi"] for l in ranges if "fp_rssi" in l]  # once the writer has fp_rssi
if any(g <= 0 for g in gaps):
    errors.append("fp_rssi above rssi")
truth_t = [l["t"] for l in lines if l["type"] == "truth"]
if any(abs(b - a - 0.02) > 1e-9 for a, b in zip(truth_t, truth_t[1:])):
    errors.append("truth not at 50 Hz")
if errors:
    sys.exit(f"FAIL: {name}: " + "; ".join(errors))
PY
}

for name in ceiling-cart drone hall corridor handheld; do
  "$bin" simulate --scenario "$name" --seed 3 --out "$tmp/$name.jsonl" >"$tmp/sim.txt"
  grep -q "simulate: $name scenario, seed 3" "$tmp/sim.txt" || { echo "FAIL: $name: $(cat "$tmp/sim.txt")"; fail=1; }
  check_recording "$name" "$tmp/$name.jsonl" || fail=1
  "$bin" replay --in "$tmp/$name.jsonl" --out "$tmp/$name.csv" >"$tmp/replay.txt" 2>&1
  if grep -q "malformed\|dropped" "$tmp/replay.txt"; then
    echo "FAIL: $name: replay: $(cat "$tmp/replay.txt")"
    fail=1
  fi
  rows=$(($(wc -l <"$tmp/$name.csv") - 1))
  [ "$rows" -gt 1000 ] || { echo "FAIL: $name: replay made $rows fixes"; fail=1; }
  "$bin" simulate --scenario "$name" --seed 3 --out "$tmp/again.jsonl" >/dev/null
  cmp -s "$tmp/$name.jsonl" "$tmp/again.jsonl" || { echo "FAIL: $name: seed 3 twice gives different files"; fail=1; }
  "$bin" simulate --scenario "$name" --seed 4 --out "$tmp/other.jsonl" >/dev/null
  if cmp -s "$tmp/$name.jsonl" "$tmp/other.jsonl"; then echo "FAIL: $name: seeds 3 and 4 give the same file"; fail=1; fi
done

# Flags: --imu off drops the imu lines and nothing else; --duration; --imu-time-offset moves only
# the imu lines; --anchor-ranges off; --nlos off changes ranges.
lines_of() { grep "\"type\":\"$1\"" "$2" || true; }
"$bin" simulate --scenario handheld --seed 3 --imu off --out "$tmp/noimu.jsonl" >/dev/null
[ -z "$(lines_of imu "$tmp/noimu.jsonl")" ] || { echo "FAIL: --imu off wrote imu lines"; fail=1; }
cmp -s <(grep -v '"type":"imu"' "$tmp/handheld.jsonl") "$tmp/noimu.jsonl" ||
  { echo "FAIL: --imu off changed the other lines"; fail=1; }
"$bin" simulate --scenario hall --duration 20 --out "$tmp/short.jsonl" >/dev/null
python3 - "$tmp/short.jsonl" <<'PY' || fail=1
import json, sys
t = max(json.loads(l).get("t", 0) for l in open(sys.argv[1]))
if not 19.9 <= t <= 20.0:
    sys.exit(f"FAIL: --duration 20: last stamp {t}")
PY
"$bin" simulate --scenario handheld --seed 3 --imu-time-offset 0.05 --out "$tmp/offset.jsonl" >/dev/null
cmp -s <(grep -v '"type":"imu"' "$tmp/handheld.jsonl") <(grep -v '"type":"imu"' "$tmp/offset.jsonl") ||
  { echo "FAIL: --imu-time-offset changed non-imu lines"; fail=1; }
if cmp -s <(lines_of imu "$tmp/handheld.jsonl") <(lines_of imu "$tmp/offset.jsonl"); then
  echo "FAIL: --imu-time-offset did not move the imu lines"; fail=1
fi
"$bin" simulate --scenario drone --seed 3 --anchor-ranges off --out "$tmp/noar.jsonl" >/dev/null
[ -z "$(lines_of anchor_range "$tmp/noar.jsonl")" ] || { echo "FAIL: --anchor-ranges off wrote anchor_range lines"; fail=1; }
"$bin" simulate --scenario drone --seed 3 --nlos off --out "$tmp/nonlos.jsonl" >/dev/null
if cmp -s <(lines_of range "$tmp/drone.jsonl") <(lines_of range "$tmp/nonlos.jsonl"); then
  echo "FAIL: --nlos off did not change the ranges"; fail=1
fi

# Usage errors: exit 2, a message naming what is valid, no output file.
expect_usage() {  # expected-message args...
  local want=$1; shift
  set +e
  "$bin" simulate "$@" --out "$tmp/bad.jsonl" 2>"$tmp/err" >/dev/null
  local rc=$?
  set -e
  if [ "$rc" -ne 2 ] || ! grep -qF -- "$want" "$tmp/err" || [ -e "$tmp/bad.jsonl" ]; then
    echo "FAIL: simulate $* -> exit $rc, stderr: $(cat "$tmp/err") (wanted exit 2 and: $want)"
    fail=1
  fi
  rm -f "$tmp/bad.jsonl"
}
expect_usage "unknown scenario 'warehouse'; the scenarios are paper, ceiling-cart, drone, hall, corridor, handheld" \
  --scenario warehouse
expect_usage '--imu takes on or off, not "maybe"' --scenario drone --imu maybe
expect_usage '--duration: expected a number' --scenario drone --duration 0
expect_usage '--imu-time-offset: expected a number' --scenario handheld --imu-time-offset 5
expect_usage 'unknown option --duration' --scenario paper --duration 10

[ "$fail" -eq 0 ] && echo "simulate sites: recordings well formed and replayable, deterministic, flags as documented"
exit "$fail"
