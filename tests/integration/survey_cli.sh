#!/usr/bin/env bash
# `uwbfuse survey` as a user runs it, on the project's own simulator and on recordings made here:
# - the site scenarios' anchor ranges (common bias, NLOS, dropouts; docs/simulator.md) surveyed
#   with the heights given (--height, or the recording's anchor lines, whose x, y are not used),
#   scored against the scenario's anchors put into the survey's frame (survey_check.py);
# - the corridor (anchors 1-4 cm off one line) and constructed degenerate inputs: a verdict,
#   exit status 3, nothing written;
# - bad input: each skipped line named and counted, bad options named (status 2), unreadable
#   files (status 1); progress on stderr for a large input.
set -euo pipefail
bin=$1
src=$2
check="$src/tests/integration/survey_check.py"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
bad() { echo "FAIL $*"; fail=1; }

# expect STATUS NAME -- survey args...: runs survey, stdout+stderr in $tmp/NAME.log.
expect() {
  local want=$1 name=$2; shift 3
  local status=0
  "$bin" survey "$@" > "$tmp/$name.log" 2>&1 || status=$?
  if [ "$status" -ne "$want" ]; then
    cat "$tmp/$name.log"; bad "$name: exit status $status, expected $want"; return 1
  fi
}
# has NAME TEXT: the log of NAME holds TEXT (a fixed string).
has() { grep -qF -- "$2" "$tmp/$1.log" || { cat "$tmp/$1.log"; bad "$1: no \"$2\" in the output"; }; }

heights_of() {  # the --height options of a recording's anchor lines
  python3 -c '
import json, sys
for line in open(sys.argv[1]):
    d = json.loads(line)
    if d.get("type") == "anchor":
        print("--height=%s=%r" % (d["id"], d["z"]))' "$1"
}

# ---- the simulator's sites ----
for s in hall ceiling-cart drone corridor; do
  "$bin" simulate --scenario "$s" --seed 1 --imu off --anchor-ranges on --out "$tmp/$s.jsonl" > /dev/null
done

# hall: anchor lines removed, every height from --height. 13 of 21 pairs are ranged (racks in
# the way), A4 in only two of them: two mirror places fit, so the whole hall gets a verdict that
# names A4; without A4 the other six are surveyed.
grep -v '"type":"anchor",' "$tmp/hall.jsonl" > "$tmp/hall-noanchors.jsonl"
mapfile -t hall_heights < <(heights_of "$tmp/hall.jsonl")
if expect 3 hall -- --in "$tmp/hall-noanchors.jsonl" --out "$tmp/hall-site.json" "${hall_heights[@]}"; then
  has hall "the ranges do not determine the layout: anchor A4 has 2 measured pair(s)"
  [ ! -e "$tmp/hall-site.json" ] || bad "hall: a site file was written"
fi
grep -v '"A4"' "$tmp/hall-noanchors.jsonl" > "$tmp/hall6.jsonl"
grep -v '"A4"' "$tmp/hall.jsonl" > "$tmp/hall6-truth.jsonl"
mapfile -t hall6_heights < <(heights_of "$tmp/hall6-truth.jsonl")
if expect 0 hall6 -- --in "$tmp/hall6.jsonl" --out "$tmp/hall6-site.json" "${hall6_heights[@]}"; then
  cat "$tmp/hall6.log"
  python3 "$check" "$tmp/hall6-site.json" "$tmp/hall6-truth.jsonl" hall-without-A4 --tol-cm 5 || fail=1
fi

# ceiling-cart: the recording as it is; its anchor lines give the heights.
if expect 0 ceiling-cart -- --in "$tmp/ceiling-cart.jsonl" --out "$tmp/cart-site.json"; then
  has ceiling-cart "anchor line"
  python3 "$check" "$tmp/cart-site.json" "$tmp/ceiling-cart.jsonl" ceiling-cart --tol-cm 3 || fail=1
fi

# drone: --height wins over an anchor line; A2's anchor line says 9.99 m, --height the truth.
sed 's/"id":"A2","x":\([^,]*\),"y":\([^,]*\),"z":[^}]*/"id":"A2","x":\1,"y":\2,"z":9.99/' "$tmp/drone.jsonl" > "$tmp/drone-wrong.jsonl"
grep -qF '"id":"A2"' "$tmp/drone-wrong.jsonl" && grep -qF '"z":9.99' "$tmp/drone-wrong.jsonl" || bad "drone: the test's sed did not apply"
a2_height=$(heights_of "$tmp/drone.jsonl" | grep -- '--height=A2=')
if expect 0 drone -- --in "$tmp/drone-wrong.jsonl" --out "$tmp/drone-site.json" "$a2_height"; then
  python3 "$check" "$tmp/drone-site.json" "$tmp/drone.jsonl" drone --tol-cm 3 || fail=1
  python3 - "$tmp/drone-site.json" <<'EOF' || fail=1
import json, sys
s = json.load(open(sys.argv[1]))["survey"]["z_from"]
if s != {"A0": "anchor line", "A1": "anchor line", "A2": "--height", "A3": "anchor line"}:
    sys.exit(f"FAIL drone: z_from {s}")
EOF
fi

# corridor: eight anchors within 4 cm of one 43 m line: a verdict, not a guess.
if expect 3 corridor -- --in "$tmp/corridor.jsonl" --out "$tmp/corridor-site.json"; then
  has corridor "the ranges do not determine the layout:"
  has corridor "nothing written"
  [ ! -e "$tmp/corridor-site.json" ] || bad "corridor: a site file was written"
  grep "do not determine" "$tmp/corridor.log"
fi

# ---- constructed degenerate inputs ----
python3 - "$tmp" <<'EOF'
import json, math, os, random, sys
out = sys.argv[1]
rng = random.Random(7)
def write(name, anchors, pairs, samples=20, extra=()):
    with open(os.path.join(out, name), "w") as f:
        for line in extra:
            f.write(line + "\n")
        t = 0.0
        for _ in range(samples):
            for i, j in pairs:
                a, b = anchors[i], anchors[j]
                d = math.dist(a, b) + 0.03 + rng.gauss(0, 0.02)
                t += 0.01
                f.write(json.dumps({"type": "anchor_range", "t": round(t, 3), "from": i, "to": j, "d": round(d, 4)}) + "\n")
def all_pairs(ids):
    return [(a, b) for k, a in enumerate(ids) for b in ids[k + 1:]]
two = {"A0": (0, 0, 2), "A1": (6, 0, 2)}
write("two.jsonl", two, all_pairs(list(two)))
line = {f"A{k}": (5.0 * k, 0.0, 2.5) for k in range(5)}
write("line.jsonl", line, all_pairs(list(line)))
split = {"A0": (0, 0, 2), "A1": (8, 0, 2), "A2": (4, 6, 2), "B0": (20, 0, 2), "B1": (24, 3, 2)}
write("split.jsonl", split, all_pairs(["A0", "A1", "A2"]) + [("B0", "B1")])
with open(os.path.join(out, "none.jsonl"), "w") as f:
    for k, p in enumerate([(0, 0, 2), (6, 0, 2), (0, 5, 2)]):
        f.write(json.dumps({"type": "anchor", "id": f"A{k}", "x": p[0], "y": p[1], "z": p[2]}) + "\n")
    for k in range(50):
        f.write(json.dumps({"type": "range", "t": k * 0.1, "tag": "T0", "anchor": "A0", "d": 2.0}) + "\n")
tri = {"A0": (0, 0, 2.5), "A1": (7, 0, 2.4), "A2": (3, 5, 2.6), "A3": (-1, 6, 2.5)}
write("triangle.jsonl", tri, all_pairs(list(tri)))
EOF
heights=(--height A0=2 --height A1=2 --height A2=2)
for name in two line split; do
  expect 3 "$name" -- --in "$tmp/$name.jsonl" --out "$tmp/$name-site.json" --height A0=2 --height A1=2 || continue
  has "$name" "the ranges do not determine the layout:"
  [ ! -e "$tmp/$name-site.json" ] || bad "$name: a site file was written"
  grep "do not determine" "$tmp/$name.log"
done
if expect 3 none -- --in "$tmp/none.jsonl" --out "$tmp/none-site.json"; then
  has none "no verdict possible"
  has none "no \`anchor_range\` lines"
  has none "53 lines read: 0 anchor-to-anchor ranges, 3 anchor lines"
  [ ! -e "$tmp/none-site.json" ] || bad "none: a site file was written"
fi
: > "$tmp/empty.jsonl"
expect 3 empty -- --in "$tmp/empty.jsonl" --out "$tmp/empty-site.json" && has empty "no verdict possible"

# ---- bad lines: named on stderr with their line numbers, counted, the rest surveyed ----
{
  head -n 10 "$tmp/triangle.jsonl"
  echo '{"type":"anchor_range","t":1,"from":"A0","to":"A1","d":-2.5}'
  echo '{"type":"anchor_range","t":1,"from":"A2","to":"A2","d":1.0}'
  echo 'not json at all'
  echo '{"type":"anchor_range","t":1,"from":"A0","d":1.0}'
  tail -n +11 "$tmp/triangle.jsonl"
} > "$tmp/dirty.jsonl"
if expect 0 dirty -- --in "$tmp/dirty.jsonl" --out "$tmp/dirty-site.json" --height A0=2.5 --height A1=2.4 --height A2=2.6 --height A3=2.5; then
  has dirty "line 11: distance out of range: d must be from 0 to 1000 m, got -2.5 m (line skipped)"
  has dirty "line 12: an anchor ranged to itself: from and to are both A2 (line skipped)"
  has dirty "line 13: "
  has dirty "line 14: \"anchor_range\" line is missing field \"to\" (line skipped)"
  has dirty "4 lines skipped ("
  has dirty "; listed on stderr)"
  [ -s "$tmp/dirty-site.json" ] || bad "dirty: no site file"
fi

# ---- bad options and files ----
if expect 2 unknown-id -- --in "$tmp/triangle.jsonl" --out "$tmp/x.json" --height A9=1; then
  has unknown-id "--height A9=...: "
  has unknown-id "has no anchor-to-anchor range of anchor A9 (its anchors: A0, A1, A2, A3); check the id"
fi
expect 2 bad-height -- --in "$tmp/triangle.jsonl" --out "$tmp/x.json" --height A0 && has bad-height "--height A0: expected ID=Z"
expect 2 bad-height2 -- --in "$tmp/triangle.jsonl" --out "$tmp/x.json" --height A0=2m && has bad-height2 "--height A0=2m: expected ID=Z"
expect 2 twice -- --in "$tmp/triangle.jsonl" --out "$tmp/x.json" --height A0=1 --height=A0=2 && has twice "--height: anchor A0 given twice"
expect 2 no-out -- --in "$tmp/triangle.jsonl" && has no-out "--out is required"
expect 2 unknown-option -- --in "$tmp/triangle.jsonl" --out "$tmp/x.json" --bias 0 && has unknown-option "unknown option --bias"
expect 2 parser -- --in "dwm1001@file:$tmp/triangle.jsonl" --out "$tmp/x.json" && has parser "not \"dwm1001\""
expect 2 serial -- --in "trek1000@serial:/dev/ttyACM0" --out "$tmp/x.json" && has serial "the survey reads files only"
expect 1 missing -- --in "$tmp/nothing-here.jsonl" --out "$tmp/x.json" && has missing "cannot open $tmp/nothing-here.jsonl"
# Checked before the input is read: a long survey does not fail at its end.
expect 1 bad-out -- --in "$tmp/nothing-here.jsonl" --out "$tmp/no/such/dir/x.json" &&
  has bad-out "cannot write $tmp/no/such/dir/x.json: the folder $tmp/no/such/dir does not exist (--out)"
cp "$tmp/triangle.jsonl" "$tmp/keep.jsonl"
expect 2 out-is-in -- --in "$tmp/keep.jsonl" --out "$tmp/keep.jsonl" --height A0=2.5 --height A1=2.4 --height A2=2.6 --height A3=2.5 &&
  has out-is-in "is the input (--in): choose another file"
cmp -s "$tmp/triangle.jsonl" "$tmp/keep.jsonl" || bad "out-is-in: the recording was changed"
expect 3 none-height -- --in "$tmp/none.jsonl" --out "$tmp/x.json" --height A0=1 && has none-height "no verdict possible"
[ ! -e "$tmp/x.json" ] || bad "a failed run left $tmp/x.json"

# ---- --no-bias; jsonl@file: spelling ----
if expect 0 nobias -- --in "jsonl@file:$tmp/triangle.jsonl" --out "$tmp/nobias.json" --no-bias "${heights[@]}" --height A3=2.5; then
  python3 -c '
import json, sys
s = json.load(open(sys.argv[1]))["survey"]
sys.exit(0 if s["bias_estimated"] is False and s["bias_m"] == 0 else "FAIL nobias: %r" % s)' "$tmp/nobias.json" || fail=1
fi

# ---- progress on stderr for a large input (over 16 MB) ----
for _ in $(seq 8); do cat "$tmp/hall6-truth.jsonl"; done > "$tmp/big.jsonl"
status=0
"$bin" survey --in "$tmp/big.jsonl" --out "$tmp/big.json" > "$tmp/big.out" 2> "$tmp/big.err" || status=$?
[ "$status" -eq 0 ] || { cat "$tmp/big.out" "$tmp/big.err"; bad "big: exit status $status"; }
grep -q "^survey: 50 % (.* of .* MB, .* lines read, .* anchor ranges)" "$tmp/big.err" || { cat "$tmp/big.err"; bad "big: no progress on stderr"; }
grep -q "^survey: 100 %" "$tmp/big.err" || bad "big: progress does not reach 100 %"
grep -q "%" "$tmp/big.out" && grep -q "^survey: [0-9]* %" "$tmp/big.out" && bad "big: progress on stdout"

[ "$fail" -eq 0 ] && echo "survey cli: every check holds"
exit "$fail"
