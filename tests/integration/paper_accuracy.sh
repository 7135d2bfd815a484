#!/usr/bin/env bash
# The reference experiment's acceptance check, exactly as a user runs it: simulate the reference experiment, replay
# it, score the fixes over the stops with the project's judge (../shared/tools/score-fixes.py).
# UWB-only must match the paper (14.82 cm mean, 26.40 cm max): the simulator's range error is
# dominated by the tag's common range offset c (an uncalibrated antenna delay, ~12 cm), so the
# UWB-only error is a per-stop bias (max/mean ~1.8, as the paper's) -- docs/simulator.md. Replayed
# with the table's known setup (the tag at 0.3 m, the kit's anchors calibrated to 1 cm:
# docs/fusion.md, "The reference experiment") the fused solution, c estimated as a filter state,
# must stay far below the paper's EKF (10.33 / 13.68 cm): mean <= 3 cm, max <= 11 cm (the worst
# fixes are the track's first second, while c is still unknown; seed 3 reaches 10.0 cm there).
set -euo pipefail
bin=$1
src=$2
scorer="$src/../shared/tools/score-fixes.py"
if [ ! -f "$scorer" ]; then
  echo "SKIP: the scorer $scorer is missing (the shared/ folder beside the checkout)"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
status=0
replay() { "$bin" replay --tag-height 0.3 --anchor-bias-sigma 0.01 "$@" 2>/dev/null; }
for seed in 1 2 3; do
  "$bin" simulate --scenario paper --seed "$seed" --out "$tmp/r$seed.jsonl" >/dev/null
  replay --in "$tmp/r$seed.jsonl" --out "$tmp/f$seed.csv" >/dev/null
  python3 "$scorer" --truth "$tmp/r$seed.jsonl" --stops "$tmp/f$seed.csv" > "$tmp/s$seed.json"
  python3 - "$tmp/s$seed.json" "$seed" <<'PY' || status=1
import json, sys
s = json.load(open(sys.argv[1])); seed = sys.argv[2]
u, f = s["uwb"], s["fused"]
print(f"seed {seed}: uwb mean {u['mean']*100:.2f} cm max {u['max']*100:.2f} cm (n {u['n']}); "
      f"fused mean {f['mean']*100:.2f} cm max {f['max']*100:.2f} cm (n {f['n']})")
checks = [
    ("uwb-only mean near the paper's 14.82 cm (12..18 cm)", 0.12 <= u["mean"] <= 0.18),
    ("uwb-only max near the paper's 26.40 cm (20..35 cm)", 0.20 <= u["max"] <= 0.35),
    ("fused mean <= 3 cm", f["mean"] <= 0.03),
    ("fused max <= 11 cm", f["max"] <= 0.11),
    ("at least 1000 fixes of each source over the stops", u["n"] >= 1000 and f["n"] >= 1000),
]
bad = [name for name, ok in checks if not ok]
for name in bad:
    print(f"FAIL seed {seed}: {name}")
sys.exit(1 if bad else 0)
PY
done

# The antenna 16 cm off the IMU (simulate --lever-arm; the vehicle's turns in place swing it
# around): replayed with --lever-arm the fused fixes still meet the targets; replayed without,
# they miss them (so the check can fail).
"$bin" simulate --scenario paper --seed 1 --lever-arm 0.15,0.05,0 --out "$tmp/lever.jsonl" >/dev/null
replay --in "$tmp/lever.jsonl" --out "$tmp/lever_on.csv" --lever-arm 0.15,0.05,0 >/dev/null
replay --in "$tmp/lever.jsonl" --out "$tmp/lever_off.csv" >/dev/null
python3 "$scorer" --truth "$tmp/lever.jsonl" --stops "$tmp/lever_on.csv" > "$tmp/lever_on.json"
python3 "$scorer" --truth "$tmp/lever.jsonl" --stops "$tmp/lever_off.csv" > "$tmp/lever_off.json"
python3 - "$tmp/lever_on.json" "$tmp/lever_off.json" <<'PY' || status=1
import json, sys
on, off = (json.load(open(p))["fused"] for p in sys.argv[1:3])
print(f"lever arm 16 cm, seed 1: fused mean {on['mean']*100:.2f} cm max {on['max']*100:.2f} cm with "
      f"--lever-arm; mean {off['mean']*100:.2f} cm max {off['max']*100:.2f} cm without")
if not (on["mean"] <= 0.03 and on["max"] <= 0.10 and off["max"] > 0.15 and on["n"] >= 1000):
    sys.exit("FAIL: --lever-arm: wanted fused mean <= 3 cm, max <= 10 cm with it and max > 15 cm without")
PY
exit $status
