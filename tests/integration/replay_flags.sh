#!/usr/bin/env bash
# The replay engine flags (docs/configuration.md, "replay"): a bad value is a usage error (exit 2)
# naming the flag and what it takes, and writes nothing; each good value reaches the engine, so
# the fused fixes change (and --imu off drops the IMU filter for the range-only one), and the
# effective configuration printed on stderr shows it.
set -euo pipefail
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
"$bin" simulate --scenario paper --seed 1 --out "$tmp/r.jsonl" >/dev/null

# bad values: exit 2, the message, no output file
expect_usage() {  # expected-message args...
  local want=$1; shift
  set +e
  "$bin" replay --in "$tmp/r.jsonl" --out "$tmp/bad.csv" "$@" 2>"$tmp/err" >/dev/null
  local rc=$?
  set -e
  if [ "$rc" -ne 2 ] || ! grep -qF -- "$want" "$tmp/err" || [ -e "$tmp/bad.csv" ]; then
    echo "FAIL: replay $* -> exit $rc, stderr: $(cat "$tmp/err") (wanted exit 2 and: $want)"
    fail=1
  fi
}
# An output that is a recording, the input itself or another one, is refused and left as it was.
for target in "$tmp/r.jsonl" "$tmp/r2.jsonl"; do
  cp "$tmp/r.jsonl" "$tmp/r2.jsonl"
  before=$(sha256sum "$target" | cut -c1-64)
  set +e
  "$bin" replay --in "$tmp/r.jsonl" --out "$target" 2>"$tmp/err" >/dev/null
  rc=$?
  set -e
  after=$(sha256sum "$target" | cut -c1-64)
  if [ "$rc" -ne 2 ] || [ "$before" != "$after" ] || ! grep -qE 'is the recording itself|exists and is a recording' "$tmp/err"; then
    echo "FAIL: replay --out $(basename "$target") -> exit $rc, changed: $([ "$before" = "$after" ] && echo no || echo yes), stderr: $(cat "$tmp/err")"
    fail=1
  fi
done
expect_usage '--coupling is gone: every filter now takes each raw range' --coupling tight
expect_usage '--zupt takes on or off, not "yes"' --zupt yes
expect_usage '--imu takes on or off, not "1"' --imu 1
expect_usage '--imu needs a value' --imu
expect_usage '--imu-time-offset takes on or off, not "auto"' --imu-time-offset auto
expect_usage '--robust takes on or off, not "huber"' --robust huber
expect_usage '--first-path takes on or off, not "1"' --first-path 1
expect_usage '--tag-height' --tag-height 5e3
expect_usage '--tag-height' --tag-height abc
expect_usage '--range-offset takes on or off, not "maybe"' --range-offset maybe
expect_usage 'unknown option --bias' --bias on
expect_usage '--anchor-bias takes on or off, not "yes"' --anchor-bias yes
expect_usage '--anchor-bias-sigma' --anchor-bias on --anchor-bias-sigma 0
expect_usage '--lever-arm: expected three numbers X,Y,Z' --lever-arm 0.1,0.2
expect_usage '--lever-arm: expected three numbers X,Y,Z' --lever-arm 0.1,0.2,abc
expect_usage '--lever-arm: expected three numbers X,Y,Z' --lever-arm 0.1,0.2,30
expect_usage '--anchor-plane-side takes floor (the floor'"'"'s side, see --floor-z), below or above (the anchors'"'"' plane), not "up"' \
  --anchor-plane-side up
expect_usage '--anchor-plane-side takes floor' --anchor-plane-side Floor
expect_usage '--anchor-plane-side needs a value' --anchor-plane-side
expect_usage '--floor-z: expected a number from -1000' --floor-z abc
expect_usage '--floor-z: expected a number from -1000' --floor-z 2000
expect_usage '--floor-z needs a value' --floor-z

# the effective configuration: one line on stderr, valid JSON, with each flag's value; stdout is
# only the summary, as before
estimator() {  # replay options... -> the estimator JSON printed on stderr
  "$bin" replay --in "$tmp/r.jsonl" --out "$tmp/cfg.csv" "$@" 2>"$tmp/cfg.err" >"$tmp/cfg.out"
  grep '^replay: estimator ' "$tmp/cfg.err" | sed 's/^replay: estimator //'
}
estimator > "$tmp/cfg_default.json"
estimator --anchor-plane-side above --floor-z 0.25 --tag-height 0.5 --imu off --lever-arm 0.1,0,0 > "$tmp/cfg_set.json"
estimator --robust off --first-path off > "$tmp/cfg_robust.json"
if [ "$(grep -c '^replay: ' "$tmp/cfg.out")" -ne 1 ]; then
  echo "FAIL: replay stdout is not just the summary line: $(cat "$tmp/cfg.out")"; fail=1
fi
python3 - "$tmp/cfg_default.json" "$tmp/cfg_set.json" "$tmp/cfg_robust.json" <<'PY' || fail=1
import json, sys
lines = [open(p).read().splitlines() for p in sys.argv[1:3]]
if any(len(l) != 1 for l in lines):
    sys.exit(f"FAIL: replay printed {[len(l) for l in lines]} estimator lines, wanted one each")
default, changed = (json.loads(l[0]) for l in lines)
want_default = {"anchor_plane_side": "floor", "floor_z_m": 0, "tag_height_m": None, "use_imu": True}
want_changed = {"anchor_plane_side": "above", "floor_z_m": 0.25, "tag_height_m": 0.5, "use_imu": False}
for name, got, want in (("default", default, want_default), ("flags", changed, want_changed)):
    for k, v in want.items():
        if got.get(k) != v:
            sys.exit(f"FAIL: replay estimator line ({name}): {k} = {got.get(k)!r}, wanted {v!r}")
robust = json.loads(open(sys.argv[3]).read().splitlines()[0])["robust"]
if robust["use_first_path"] is not False or robust["huber_k_sigmas"] is not None or robust["reject_nu_sigmas"] is not None:
    sys.exit(f"FAIL: --robust off --first-path off printed robust = {robust}")
if default["robust"]["use_first_path"] is not True or default["robust"]["huber_k_sigmas"] != 2.0:
    sys.exit(f"FAIL: default robust settings printed as {default['robust']}")
if changed["imu"]["lever_arm_m"] != [0.1, 0, 0]:
    sys.exit(f"FAIL: --lever-arm 0.1,0,0 printed as {changed['imu']['lever_arm_m']}")
PY
# the defaults spelled out change nothing
"$bin" replay --in "$tmp/r.jsonl" --out "$tmp/mirror_default.csv" --anchor-plane-side floor --floor-z 0 2>/dev/null >/dev/null

# good values: each changes the fused fixes (the uwb rows may move too: where a cycle's ranges fit
# two positions, the one nearest the track is picked)
"$bin" replay --in "$tmp/r.jsonl" --out "$tmp/default.csv" >/dev/null 2>&1
fused() { grep ',fused,' "$1" | md5sum | cut -d' ' -f1; }
for opts in "--zupt off" "--imu off" "--range-offset off" "--lever-arm 0.1,0,0" "--anchor-bias off" \
    "--anchor-bias-sigma 0.05" "--imu-time-offset off"; do
  name=$(echo "$opts" | tr -d ' ,.-')
  # shellcheck disable=SC2086
  "$bin" replay --in "$tmp/r.jsonl" --out "$tmp/$name.csv" $opts >/dev/null 2>&1
  if [ "$(fused "$tmp/$name.csv")" = "$(fused "$tmp/default.csv")" ]; then
    echo "FAIL: replay $opts gives the same fused fixes as the default"
    fail=1
  fi
done
# --robust off and --first-path off reach the filters: the handheld scenario has NLOS outliers and
# first-path powers (the paper's ranges have neither)
"$bin" simulate --scenario handheld --seed 2 --duration 20 --out "$tmp/hh.jsonl" >/dev/null
for opts in "" "--robust off" "--first-path off"; do
  # shellcheck disable=SC2086
  "$bin" replay --in "$tmp/hh.jsonl" --out "$tmp/hh$(echo "$opts" | tr -d ' -').csv" $opts >/dev/null 2>&1
done
for flag in robust first-path; do
  if [ "$(fused "$tmp/hh$(echo "$flag" | tr -d -)off.csv")" = "$(fused "$tmp/hh.csv")" ]; then
    echo "FAIL: replay --$flag off gives the same fused fixes as the default on the handheld scenario"; fail=1
  fi
done
# the defaults spelled out are the defaults
"$bin" replay --in "$tmp/r.jsonl" --out "$tmp/explicit.csv" --zupt on --imu on --range-offset on \
  --anchor-bias on --imu-time-offset on --robust on --first-path on >/dev/null 2>&1
cmp -s "$tmp/explicit.csv" "$tmp/default.csv" || { echo "FAIL: the defaults spelled out (--zupt on ... --first-path on) differ from the default"; fail=1; }
cmp -s "$tmp/mirror_default.csv" "$tmp/default.csv" || { echo "FAIL: --anchor-plane-side floor --floor-z 0 differs from the default"; fail=1; }
# the prior sigma matters only with the biases on
"$bin" replay --in "$tmp/r.jsonl" --out "$tmp/sigma_off.csv" --anchor-bias off --anchor-bias-sigma 0.05 >/dev/null 2>&1
cmp -s "$tmp/sigma_off.csv" "$tmp/anchorbiasoff.csv" || { echo "FAIL: --anchor-bias-sigma with --anchor-bias off changed the fixes"; fail=1; }
# --imu off: no IMU filter, so its fixes carry no ZUPT difference: --zupt off changes nothing
"$bin" replay --in "$tmp/r.jsonl" --out "$tmp/imuoff_zuptoff.csv" --imu off --zupt off >/dev/null 2>&1
cmp -s "$tmp/imuoff_zuptoff.csv" "$tmp/imuoff.csv" || { echo "FAIL: --zupt off changed a replay without IMU"; fail=1; }
# --tag-height moves the 2D solutions to that height
"$bin" replay --in "$tmp/r.jsonl" --out "$tmp/h.csv" --tag-height 0.5 >/dev/null 2>&1
python3 - "$tmp/h.csv" <<'PY' || fail=1
import csv, sys
zs = [float(r["z"]) for r in csv.DictReader(open(sys.argv[1])) if r["source"] == "uwb"]
if not zs or any(abs(z - 0.5) > 1e-9 for z in zs):
    sys.exit(f"FAIL: --tag-height 0.5: uwb z from {min(zs)} to {max(zs)} m, not 0.5 m")
PY
[ "$fail" -eq 0 ] && echo "replay flags: usage errors and effects as documented"
exit "$fail"
