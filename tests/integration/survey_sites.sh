#!/usr/bin/env bash
# `uwbfuse survey` on recorded data (../shared/datasets): the synthetic-3d warehouse and drone pad
# with their anchor lines removed (so no x, y reach the survey) and every height given with
# --height, scored against the original anchor lines (tests/integration/survey_check.py: within
# 3 cm / 5 cm horizontally, each axis within 4 sigma + 1 cm); and the real TREK1000 capture's `ma`
# lines, whose three pairs fix a triangle exactly, checked against the triangle computed here
# from the raw hex. Skips (77) without ../shared.
set -euo pipefail
bin=$1
src=$2
data="$src/../shared/datasets"
if [ ! -d "$data/synthetic-3d" ] || [ ! -f "$data/trek1000-capture/anchor0_capture.txt" ]; then
  echo "SKIP: $data/synthetic-3d or $data/trek1000-capture is missing (the shared/ folder beside the checkout)"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

site() {  # name tolerance-cm
  local name=$1 tol=$2 rec="$data/synthetic-3d/$1.jsonl"
  # The anchor lines go; their heights come back as --height ID=Z.
  grep -v '"type": *"anchor",' "$rec" > "$tmp/$name.jsonl"
  if grep -q '"type": *"anchor",' "$tmp/$name.jsonl"; then echo "FAIL $name: anchor lines left in the input"; fail=1; return; fi
  local heights=()
  while read -r h; do heights+=(--height "$h"); done < <(python3 -c '
import json, sys
for line in open(sys.argv[1]):
    d = json.loads(line)
    if d.get("type") == "anchor":
        print("%s=%r" % (d["id"], d["z"]))' "$rec")
  [ "${#heights[@]}" -ge 6 ] || { echo "FAIL $name: no anchor heights found in $rec"; fail=1; return; }
  if ! "$bin" survey --in "$tmp/$name.jsonl" --out "$tmp/$name-site.json" "${heights[@]}" > "$tmp/$name.out" 2>&1; then
    cat "$tmp/$name.out"; echo "FAIL $name: survey failed"; fail=1; return
  fi
  cat "$tmp/$name.out"
  grep -q "rms residual .* m (.* cm)" "$tmp/$name.out" || { echo "FAIL $name: no rms residual in the summary"; fail=1; }
  # The files are in the survey's frame (first anchor at the origin, second on +x, third y > 0):
  # compared untransformed, and the check fails if they are not.
  python3 "$src/tests/integration/survey_check.py" "$tmp/$name-site.json" "$rec" "$name" --tol-cm "$tol" --frame-as-is ||
    fail=1
  # The output is a configuration file whose every height is the one given.
  python3 - "$tmp/$name-site.json" "$rec" <<'EOF' || fail=1
import json, sys
site = json.load(open(sys.argv[1]))
truth = {d["id"]: d for d in map(json.loads, open(sys.argv[2])) if d.get("type") == "anchor"}
bad = [a["id"] for a in site["anchors"] if abs(a["z"] - truth[a["id"]]["z"]) > 1e-4 or a["sigma"]["z"] != 0]
s = site["survey"]
if bad or set(s["z_from"].values()) != {"--height"} or len(s["pairs"]) != len(truth) * (len(truth) - 1) // 2:
    sys.exit(f"FAIL: heights not as given ({bad}), z_from {s['z_from']}, {len(s['pairs'])} pairs")
EOF
}

site warehouse 3
site drone-pad 5

# The TREK1000 capture: 4 `ma` lines, the last truncated (skipped, named by its line number).
cap="$data/trek1000-capture/anchor0_capture.txt"
status=0
"$bin" survey --in "trek1000@file:$cap" --out "$tmp/trek.json" --height A0=0 --height A1=0 --height A2=0 \
  > "$tmp/trek.out" 2> "$tmp/trek.err" || status=$?
cat "$tmp/trek.out" "$tmp/trek.err"
if [ "$status" -ne 0 ]; then
  echo "FAIL trek1000: survey exited $status"; fail=1
else
  grep -q "line 11: not a complete TREK1000 report" "$tmp/trek.err" || { echo "FAIL trek1000: the truncated line 11 is not reported"; fail=1; }
  grep -q "1 line skipped" "$tmp/trek.out" || { echo "FAIL trek1000: the skipped line is not counted"; fail=1; }
  python3 - "$tmp/trek.json" "$cap" <<'EOF' || fail=1
import json, math, statistics, sys
site = json.load(open(sys.argv[1]))
# The pairs from the raw lines: `ma MASK R0 R1 R2 R3 ...`, R1 = A0-A1, R2 = A0-A2, R3 = A1-A2 (mm, hex).
d = {1: [], 2: [], 3: []}
for line in open(sys.argv[2]):
    t = line.split()
    if len(t) == 10 and t[0] == "ma":
        mask = int(t[1], 16)
        for k in (1, 2, 3):
            if mask & (1 << k):
                d[k].append(int(t[2 + k], 16) / 1000)
m01, m02, m12 = (statistics.median(d[k]) for k in (1, 2, 3))
# Exactly determined: A1 = (m01, 0), A2 from the two circles, y > 0.
x2 = (m02 ** 2 - m12 ** 2 + m01 ** 2) / (2 * m01)
want = {"A0": (0, 0), "A1": (m01, 0), "A2": (x2, math.sqrt(m02 ** 2 - x2 ** 2))}
s = site["survey"]
errs = []
for a in site["anchors"]:
    wx, wy = want[a["id"]]
    errs.append(math.hypot(a["x"] - wx, a["y"] - wy))
    print(f"  trek1000 {a['id']}: x {a['x']:.4f} m, y {a['y']:.4f} m (from the medians: {wx:.4f}, {wy:.4f} m)")
for p in s["pairs"]:
    print(f"  trek1000 {p['from']}-{p['to']}: {p['count']} samples, median {p['median_m']:.3f} m, "
          f"residual {p['residual_m'] * 100:+.2f} cm")
problems = []
if [a["id"] for a in site["anchors"]] != ["A0", "A1", "A2"]:
    problems.append("anchors are not A0, A1, A2")
if max(errs) > 0.002:
    problems.append(f"layout {max(errs) * 100:.2f} cm off the triangle of the medians")
if len(s["pairs"]) != 3 or any(p["count"] != 3 for p in s["pairs"]):
    problems.append("expected 3 pairs of 3 samples")
if s["bias_estimated"]:
    problems.append("a bias was estimated from 3 pairs (no redundancy)")
if max(abs(p["residual_m"]) for p in s["pairs"]) > 0.001:
    problems.append("residuals of an exactly determined layout are not ~0")
if problems:
    sys.exit("FAIL trek1000: " + "; ".join(problems))
print("ok trek1000: 3 anchors, 3 pairs, exactly determined (no bias estimated)")
EOF
fi
[ "$fail" -eq 0 ] && echo "survey sites: every check holds"
exit "$fail"
