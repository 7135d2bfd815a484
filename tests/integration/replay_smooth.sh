#!/usr/bin/env bash
# `uwbfuse replay --smooth` end to end, exactly as a user runs it: simulate the reference
# experiment, replay it forward and smoothed, score both over the stops with the project's judge
# (../shared/tools/score-fixes.py) and require: the smoothed fused error below the forward one
# (mean and RMSE), the UWB-only rows byte for byte unchanged, the same number of fused rows, the
# last fused row equal to the filter's, and a second smoothed replay identical byte for byte
# (also when smoothed in small bounded windows).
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
"$bin" simulate --scenario paper --seed 4 --out "$tmp/r.jsonl" >/dev/null
# the table's known setup (docs/fusion.md, "The reference experiment")
replay() { "$bin" replay --tag-height 0.3 --anchor-bias-sigma 0.01 "$@"; }
replay --in "$tmp/r.jsonl" --out "$tmp/forward.csv" >/dev/null 2>&1
replay --in "$tmp/r.jsonl" --out "$tmp/smooth.csv" --smooth | tee "$tmp/smooth.log"
replay --in "$tmp/r.jsonl" --out "$tmp/smooth2.csv" --smooth >/dev/null
replay --in "$tmp/r.jsonl" --out "$tmp/win.csv" --smooth --smooth-window-mb 2 | tee "$tmp/win.log"
replay --in "$tmp/r.jsonl" --out "$tmp/win2.csv" --smooth --smooth-window-mb 2 >/dev/null
cmp "$tmp/smooth.csv" "$tmp/smooth2.csv"
cmp "$tmp/win.csv" "$tmp/win2.csv"
grep -q "in 1 window(s)" "$tmp/smooth.log"
if grep -q "in 1 window(s)" "$tmp/win.log"; then echo "FAIL: 2 MB windows should split the run"; exit 1; fi
# A bad window size is refused with a message that names the option.
if replay --in "$tmp/r.jsonl" --out "$tmp/bad.csv" --smooth --smooth-window-mb 0 2>"$tmp/bad.err"; then
  echo "FAIL: --smooth-window-mb 0 was accepted"; exit 1
fi
grep -q "smooth-window-mb" "$tmp/bad.err"
if replay --in "$tmp/r.jsonl" --out "$tmp/bad.csv" --smooth-window-mb 8 2>"$tmp/bad.err"; then
  echo "FAIL: --smooth-window-mb without --smooth was accepted"; exit 1
fi
grep -q "only applies with --smooth" "$tmp/bad.err"
for f in forward smooth win; do
  python3 "$scorer" --truth "$tmp/r.jsonl" --stops "$tmp/$f.csv" > "$tmp/$f.json"
done
python3 - "$tmp" <<'PY'
import csv, json, sys
tmp = sys.argv[1]
fw, sm, wi = (json.load(open(f"{tmp}/{n}.json")) for n in ("forward", "smooth", "win"))
for name, s in (("forward", fw), ("smoothed", sm), ("smoothed, 2 MB windows", wi)):
    print(f"{name}: fused mean {s['fused']['mean']*100:.2f} cm max {s['fused']['max']*100:.2f} cm "
          f"rmse {s['fused']['rmse']*100:.2f} cm (n {s['fused']['n']}); uwb mean {s['uwb']['mean']*100:.2f} cm")
rows = {n: list(csv.DictReader(open(f"{tmp}/{n}.csv"))) for n in ("forward", "smooth", "win")}
uwb = {n: [r for r in rs if r["source"] == "uwb"] for n, rs in rows.items()}
fused = {n: [r for r in rs if r["source"] == "fused"] for n, rs in rows.items()}
checks = [
    ("smoothed fused mean below the forward one", sm["fused"]["mean"] < fw["fused"]["mean"]),
    ("smoothed fused rmse below the forward one", sm["fused"]["rmse"] < fw["fused"]["rmse"]),
    ("windowed smoothed fused mean below the forward one", wi["fused"]["mean"] < fw["fused"]["mean"]),
    ("uwb rows unchanged", uwb["smooth"] == uwb["forward"] and uwb["win"] == uwb["forward"]),
    ("same rows in the same order (t, tag, source)",
     all([(r["t"], r["tag"], r["source"]) for r in rows[n]] == [(r["t"], r["tag"], r["source"]) for r in rows["forward"]]
         for n in ("smooth", "win"))),
    ("fused rows changed by smoothing", sum(a != b for a, b in zip(fused["smooth"], fused["forward"])) > len(fused["forward"]) // 2),
    ("last fused row is the filter's", fused["smooth"][-1] == fused["forward"][-1]),
    ("same scored count", sm["fused"]["n"] == fw["fused"]["n"] and sm["uwb"] == fw["uwb"]),
]
bad = [name for name, ok in checks if not ok]
for name in bad:
    print(f"FAIL: {name}")
sys.exit(1 if bad else 0)
PY
