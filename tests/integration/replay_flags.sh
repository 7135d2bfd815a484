#!/usr/bin/env bash
# The replay engine flags (docs/configuration.md, "replay"): a bad value is a usage error (exit 2)
# naming the flag and what it takes, and writes nothing; each good value reaches the engine, so
# the fused fixes change (and --imu off drops the IMU filter for the range-only one).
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
expect_usage '--coupling takes loose (the UWB-only fix) or tight (each range), not "medium"' --coupling medium
expect_usage '--zupt takes on or off, not "yes"' --zupt yes
expect_usage '--imu takes on or off, not "1"' --imu 1
expect_usage '--imu needs a value' --imu
expect_usage '--tag-height' --tag-height 5e3
expect_usage '--tag-height' --tag-height abc
expect_usage '--range-offset takes on or off, not "maybe"' --range-offset maybe
expect_usage 'unknown option --bias' --bias on
expect_usage '--anchor-bias takes on or off, not "yes"' --anchor-bias yes
expect_usage '--anchor-bias-sigma' --anchor-bias on --anchor-bias-sigma 0
expect_usage '--smooth does not support --anchor-bias on' --anchor-bias on --smooth
expect_usage '--lever-arm: expected three numbers X,Y,Z' --lever-arm 0.1,0.2
expect_usage '--lever-arm: expected three numbers X,Y,Z' --lever-arm 0.1,0.2,abc
expect_usage '--lever-arm: expected three numbers X,Y,Z' --lever-arm 0.1,0.2,30

# good values: each changes the fused fixes; the uwb rows stay the same
"$bin" replay --in "$tmp/r.jsonl" --out "$tmp/default.csv" >/dev/null
fused() { grep ',fused,' "$1" | md5sum | cut -d' ' -f1; }
uwb() { grep ',uwb,' "$1" | md5sum | cut -d' ' -f1; }
for opts in "--coupling loose" "--zupt off" "--imu off" "--range-offset off" "--lever-arm 0.1,0,0" "--anchor-bias on" \
    "--anchor-bias on --anchor-bias-sigma 0.05"; do
  name=$(echo "$opts" | tr -d ' ,.-')
  # shellcheck disable=SC2086
  "$bin" replay --in "$tmp/r.jsonl" --out "$tmp/$name.csv" $opts >/dev/null
  if [ "$(fused "$tmp/$name.csv")" = "$(fused "$tmp/default.csv")" ]; then
    echo "FAIL: replay $opts gives the same fused fixes as the default"
    fail=1
  fi
  if [ "$(uwb "$tmp/$name.csv")" != "$(uwb "$tmp/default.csv")" ]; then
    echo "FAIL: replay $opts changed the UWB-only fixes"
    fail=1
  fi
done
# the defaults spelled out are the defaults
"$bin" replay --in "$tmp/r.jsonl" --out "$tmp/explicit.csv" --coupling tight --zupt on --imu on --range-offset on \
  --anchor-bias off >/dev/null
cmp -s "$tmp/explicit.csv" "$tmp/default.csv" || { echo "FAIL: --coupling tight --zupt on --imu on --range-offset on --anchor-bias off differs from the default"; fail=1; }
# the prior sigma matters only with the biases on
"$bin" replay --in "$tmp/r.jsonl" --out "$tmp/sigma_only.csv" --anchor-bias-sigma 0.05 >/dev/null
cmp -s "$tmp/sigma_only.csv" "$tmp/default.csv" || { echo "FAIL: --anchor-bias-sigma without --anchor-bias on changed the fixes"; fail=1; }
if cmp -s "$tmp/anchorbiason.csv" "$tmp/anchorbiasonanchorbiassigma005.csv"; then
  echo "FAIL: --anchor-bias-sigma 0.05 did not reach the engine"; fail=1
fi
# --imu off: no IMU filter, so its fixes carry no ZUPT difference: --zupt off changes nothing
"$bin" replay --in "$tmp/r.jsonl" --out "$tmp/imuoff_zuptoff.csv" --imu off --zupt off >/dev/null
cmp -s "$tmp/imuoff_zuptoff.csv" "$tmp/imuoff.csv" || { echo "FAIL: --zupt off changed a replay without IMU"; fail=1; }
# --tag-height moves the 2D solutions to that height
"$bin" replay --in "$tmp/r.jsonl" --out "$tmp/h.csv" --tag-height 0.5 >/dev/null
python3 - "$tmp/h.csv" <<'PY' || fail=1
import csv, sys
zs = [float(r["z"]) for r in csv.DictReader(open(sys.argv[1])) if r["source"] == "uwb"]
if not zs or any(abs(z - 0.5) > 1e-9 for z in zs):
    sys.exit(f"FAIL: --tag-height 0.5: uwb z from {min(zs)} to {max(zs)} m, not 0.5 m")
PY
[ "$fail" -eq 0 ] && echo "replay flags: usage errors and effects as documented"
exit "$fail"
