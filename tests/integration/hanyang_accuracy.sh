#!/usr/bin/env bash
# The real-data accuracy target, as a user runs it: convert the Hanyang dynamic recording
# (Trajectory_A/Case_1: 4 clustered anchors, the tag up to 50 m away, RTK-GNSS truth), replay it
# (no IMU: the range-only filter), score every fix in the truth span in 2D with the project's judge
# and require 2D RMSE <= 0.5 m, with no fix withheld and the per-cycle LS rows bounded. The
# converter's default --range-delay 0.2 s (the UWB stamps' lag behind the RTK clock) applies.
set -euo pipefail
bin=$1
src=$2
shared="$src/../shared"
case_dir="$shared/datasets/hanyang-outdoor/Dynamic_measurements/LOS/Trajectory_A/Case_1"
scorer="$shared/tools/score-fixes.py"
if [ ! -d "$case_dir" ] || [ ! -f "$scorer" ]; then
  echo "SKIP: $case_dir or $scorer is missing (the shared/ folder beside the checkout)"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 "$src/tools/hanyang-to-jsonl.py" "$case_dir" "$tmp/h.jsonl" --authors-out "$tmp"
"$bin" replay --in "$tmp/h.jsonl" --out "$tmp/f.csv"
python3 "$scorer" --truth "$tmp/h.jsonl" --dims 2 "$tmp/f.csv" > "$tmp/s.json"
python3 "$scorer" --truth "$tmp/h.jsonl" --dims 2 "$tmp/LS.csv" > "$tmp/ls.json"
python3 - "$tmp/s.json" "$tmp/ls.json" "$tmp/h.jsonl" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); ls = json.load(open(sys.argv[2]))["ls"]
range_lines = [json.loads(line) for line in open(sys.argv[3]) if '"type":"range"' in line]
ranges = len(range_lines)
# The converter's receive powers (field.rssi, field.rssi_fp), dBm, on every range line.
powered = sum(1 for r in range_lines if all(isinstance(r.get(k), float) and -130 < r[k] < -30 for k in ("rssi", "fp_rssi")))
f, u = s["fused"], s["uwb"]
print(f"fused: 2D RMSE {f['rmse']:.3f} m, mean {f['mean']:.3f} m, max {f['max']:.3f} m, n {f['n']} "
      f"(of {ranges} ranges); uwb (per-cycle LS): RMSE {u['rmse']:.3f} m, max {u['max']:.3f} m, n {u['n']}; "
      f"authors' LS rescored: RMSE {ls['rmse']:.3f} m, n {ls['n']} (published 1.038 m)")
# The gates are the targets; docs/benchmarks.md has the values measured.
checks = [
    ("fused 2D RMSE <= 0.50 m", f["rmse"] <= 0.50),
    ("fused beats the authors' LS (1.038 m published, rescored here)", f["rmse"] < min(ls["rmse"], 1.038)),
    ("a fused fix for nearly every range (none withheld)", f["n"] >= 0.99 * ranges),
    ("fused max bounded (no divergence): < 3 m", f["max"] < 3.0),
    ("per-cycle LS: at least 1500 fixes, RMSE below the authors' LS", u["n"] >= 1500 and u["rmse"] < ls["rmse"]),
    ("every range line carries rssi and fp_rssi in dBm", powered == ranges),
]
bad = [name for name, ok in checks if not ok]
for name in bad:
    print("FAIL:", name)
sys.exit(1 if bad else 0)
PY

# Offline, without any help from the truth: the UWB stamps as recorded (--range-delay 0, no
# latency fitted to the RTK track) and `replay --smooth` (RTS over the range-only track).
python3 "$src/tools/hanyang-to-jsonl.py" "$case_dir" "$tmp/h0.jsonl" --range-delay 0
"$bin" replay --in "$tmp/h0.jsonl" --out "$tmp/f0.csv"
"$bin" replay --in "$tmp/h0.jsonl" --out "$tmp/f0s.csv" --smooth
python3 "$scorer" --truth "$tmp/h0.jsonl" --dims 2 "$tmp/f0.csv" > "$tmp/s0.json"
python3 "$scorer" --truth "$tmp/h0.jsonl" --dims 2 "$tmp/f0s.csv" > "$tmp/s0s.json"
python3 - "$tmp/s0.json" "$tmp/s0s.json" <<'PY'
import json, sys
f, s = (json.load(open(p))["fused"] for p in sys.argv[1:3])
print(f"stamps as recorded: filtered 2D RMSE {f['rmse']:.3f} m (n {f['n']}); smoothed {s['rmse']:.3f} m "
      f"(max {s['max']:.3f} m, n {s['n']})")
checks = [
    ("smoothed 2D RMSE <= 0.50 m without the truth-fitted delay", s["rmse"] <= 0.50),
    ("smoothing beats the forward filter", s["rmse"] < f["rmse"]),
    ("the smoother keeps every fused fix", s["n"] == f["n"]),
]
bad = [name for name, ok in checks if not ok]
for name in bad:
    print("FAIL:", name)
sys.exit(1 if bad else 0)
PY
