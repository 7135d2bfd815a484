#!/usr/bin/env bash
# `uwbfuse calibrate-delays` on a recording whose delays are known (delayed_recording.py: five
# anchors with 5, -3, 12, 2, 7 cm, tag T0 with 25 cm, 2 cm range noise): every delay comes back
# within 3 of its reported sigmas and within 1 cm; the written configuration keeps the input's
# fields and loads; replaying with its delays (replay --delays) improves the UWB-only fixes'
# error against truth; --stops finds the tag's reference stop in the truth lines and gives the same
# delay. Bad options are named (status 2); nothing determined is status 3.
set -euo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
bad() { echo "FAIL $*"; fail=1; }

truth=$(python3 "$src/tests/integration/delayed_recording.py" "$tmp/rec.jsonl" "$tmp/site.json")
python3 - "$tmp/site.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); d["floor_z"] = 0.0; json.dump(d, open(sys.argv[1], "w"))
PY
"$bin" calibrate-delays --in "$tmp/rec.jsonl" --config "$tmp/site.json" --out "$tmp/out.json" \
  --tag T0 --at 3,2,1 --from 0.5 --to 9.5 > "$tmp/cal.log" 2>&1 || { cat "$tmp/cal.log"; bad "calibrate-delays failed"; }
cat "$tmp/cal.log"
grep -qF "T0's antenna delay is +25." "$tmp/cal.log" || bad "no verdict in words for T0"
python3 - "$tmp/out.json" "$truth" <<'PY' || fail=1
import json, sys
out = json.load(open(sys.argv[1])); truth = json.loads(sys.argv[2])
assert out["floor_z"] == 0.0 and len(out["anchors"]) == 5, "the input's fields are kept"
bad = 0
for kind in ("anchors", "tags"):
    for dev, want in truth[kind].items():
        e = out["antenna_delays"][kind][dev]
        err = abs(e["delta_m"] - want)
        ok = err < 0.01 and err <= 3 * e["sigma_m"] and abs(e["ticks"] * 0.0046917 - e["delta_m"]) < 0.0005
        print("%s %s: %.4f m, want %.4f m, sigma %.4f m, %s" % (kind, dev, e["delta_m"], want, e["sigma_m"], "ok" if ok else "FAIL"))
        bad += not ok
sys.exit(1 if bad else 0)
PY

# Replayed with and without the delays: the UWB-only fixes' 3D RMSE against truth.
"$bin" replay --in "$tmp/rec.jsonl" --out "$tmp/raw.csv" > /dev/null 2>&1 || bad "replay without delays"
"$bin" replay --in "$tmp/rec.jsonl" --out "$tmp/cal.csv" --delays "$tmp/out.json" > /dev/null 2>&1 || bad "replay --delays"
python3 - "$tmp/rec.jsonl" "$tmp/raw.csv" "$tmp/cal.csv" <<'PY' || fail=1
import bisect, csv, json, math, sys
truth = [json.loads(l) for l in open(sys.argv[1]) if '"truth"' in l]
ts = [t["t"] for t in truth]
def rmse(path, source):
    e2 = []
    for r in csv.DictReader(open(path)):
        if r["source"] != source: continue
        t = float(r["t"]); i = bisect.bisect_left(ts, t)
        if i == 0 or i >= len(ts): continue
        a, b = truth[i - 1], truth[i]; w = (t - a["t"]) / (b["t"] - a["t"])
        e2.append(sum((float(r[k]) - (a[k] + w * (b[k] - a[k]))) ** 2 for k in "xyz"))
    return math.sqrt(sum(e2) / len(e2)), len(e2)
for source in ("uwb", "fused"):
    (raw, n1), (cal, n2) = rmse(sys.argv[2], source), rmse(sys.argv[3], source)
    print("%s fixes 3D RMSE: %.3f m without the delays (%d), %.3f m with them (%d)" % (source, raw, n1, cal, n2))
    if source == "uwb" and not cal < raw: sys.exit("FAIL the delays do not improve the UWB-only fixes")
    if source == "fused" and not cal <= raw + 0.01: sys.exit("FAIL the delays make the fused fixes worse")
PY

# The reference stops of the recording's truth instead of --at/--from/--to: T0 stood on (3, 2, 1)
# for its first 10 s (one stop), then walked; the same 25 cm comes back, within 1 cm and 3 sigma.
"$bin" calibrate-delays --in "$tmp/rec.jsonl" --config "$tmp/site.json" --out "$tmp/stops.json" --tag T0 --stops \
  > "$tmp/stops.log" 2>&1 || { cat "$tmp/stops.log"; bad "calibrate-delays --stops failed"; }
cat "$tmp/stops.log"
grep -qF "tag T0: 1 reference stops in its truth" "$tmp/stops.log" || bad "--stops: not exactly the one stop"
grep -qE "stop 1, 0\.0-(9\.9|10\.0) s at \(3\.000, 2\.000, 1\.000\) m" "$tmp/stops.log" || bad "--stops: the stop's time or point"
python3 - "$tmp/stops.json" "$truth" <<'PY' || fail=1
import json, sys
e = json.load(open(sys.argv[1]))["antenna_delays"]["tags"]["T0"]; want = json.loads(sys.argv[2])["tags"]["T0"]
err = abs(e["delta_m"] - want)
print("--stops: T0 %.4f m, want %.4f m, sigma %.4f m, source %s" % (e["delta_m"], want, e["sigma_m"], e["source"]))
sys.exit(0 if err < 0.01 and err <= 3 * e["sigma_m"] and "over 1 reference stops" in e["source"] else 1)
PY
status=0; "$bin" calibrate-delays --in "$tmp/rec.jsonl" --config "$tmp/site.json" --out "$tmp/x.json" --tag T0 --stops --at 3,2,1 > "$tmp/e0.log" 2>&1 || status=$?
[ "$status" -eq 2 ] && grep -qF -- "not both" "$tmp/e0.log" || { cat "$tmp/e0.log"; bad "--stops with --at: status $status"; }

# Bad options and inputs.
status=0; "$bin" calibrate-delays --in "$tmp/rec.jsonl" --config "$tmp/site.json" --out "$tmp/x.json" --tag T0 > "$tmp/e1.log" 2>&1 || status=$?
[ "$status" -eq 2 ] && grep -qF -- "--tag goes with --at X,Y,Z (m, the point it stood on) or --stops" "$tmp/e1.log" || { cat "$tmp/e1.log"; bad "--tag without --at: status $status"; }
grep -v anchor_range "$tmp/rec.jsonl" > "$tmp/noaa.jsonl"
status=0; "$bin" calibrate-delays --in "$tmp/noaa.jsonl" --config "$tmp/site.json" --out "$tmp/x.json" > "$tmp/e2.log" 2>&1 || status=$?
[ "$status" -eq 3 ] && grep -qF "nothing determined" "$tmp/e2.log" && [ ! -e "$tmp/x.json" ] || { cat "$tmp/e2.log"; bad "no anchor ranges: status $status"; }
status=0; "$bin" calibrate-delays --in "$tmp/rec.jsonl" --config "$tmp/missing.json" --out "$tmp/x.json" > "$tmp/e3.log" 2>&1 || status=$?
[ "$status" -eq 2 ] && grep -qF "cannot read the configuration" "$tmp/e3.log" || { cat "$tmp/e3.log"; bad "missing config: status $status"; }
exit $fail
