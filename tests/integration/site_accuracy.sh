#!/usr/bin/env bash
# Accuracy and uncertainty on real site layouts, as a user runs it: replay each recording with the
# defaults (nothing told about the site beyond the anchors), score it with the project's judge
# (../shared/tools/score-fixes.py, 2D and 3D) and check the reported uncertainty covers the error
# (tests/integration/site_accuracy.py). Recordings: synthetic-3d/ (an independent model: ceiling
# office, warehouse, drone pad), then our own site scenarios (seed 1). Gates sit above the
# measured values (docs/benchmarks.md, "Sites") by a margin for other seeds and builds; the
# known shortfalls are printed and gated where they stand (docs/fusion.md, "Known limits").
set -euo pipefail
bin=$1
src=$2
shared="$src/../shared"
scorer="$shared/tools/score-fixes.py"
data="$shared/datasets/synthetic-3d"
if [ ! -f "$scorer" ] || [ ! -d "$data" ]; then
  echo "SKIP: $scorer or $data is missing (the shared/ folder beside the checkout)"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() {  # recording name [replay flags] -- gates
  local rec=$1 name=$2; shift 2
  local flags=()
  while [ "$1" != "--" ]; do flags+=("$1"); shift; done
  shift
  "$bin" replay --in "$rec" --out "$tmp/$name.csv" "${flags[@]}" >/dev/null 2>&1 ||
    { echo "FAIL $name: replay failed"; fail=1; return; }
  python3 "$src/tests/integration/site_accuracy.py" "$scorer" "$rec" "$tmp/$name.csv" "$name" "$@" || fail=1
}

# The independent 3D recordings, with the IMU and without it (the range-only track).
check "$data/office-ceiling.jsonl" office-ceiling -- rmse2=0.045 rmse3=0.11 cov=0.95 nees=1.5 below_uwb=1
check "$data/office-ceiling.jsonl" office-ceiling-noimu --imu off -- rmse2=0.15 rmse3=0.35 cov=0.95 below_uwb=1
check "$data/warehouse.jsonl" warehouse -- rmse2=0.045 rmse3=0.08 cov=0.95 nees=1.5 below_uwb=1
# Without the IMU the warehouse's NLOS bursts pull the track further than its covariance says.
check "$data/warehouse.jsonl" warehouse-noimu --imu off -- rmse2=0.40 cov=0.80 below_uwb=1
check "$data/drone-pad.jsonl" drone-pad -- rmse2=0.03 rmse3=0.15 cov=0.95 nees=1.5 below_uwb=1
# Without the IMU the take-off and the landing read as bounces off the anchors' plane; the floor
# rule puts the track back above the floor once it is clearly under it (3D RMSE ~0.5 m; the
# landing stays mirrored).
check "$data/drone-pad.jsonl" drone-pad-noimu --imu off -- rmse2=0.12 rmse3=0.58 cov=0.95 below_uwb=1

# Our own site scenarios.
for s in ceiling-cart drone hall corridor handheld; do
  "$bin" simulate --scenario "$s" --seed 1 --out "$tmp/$s.jsonl" >/dev/null
done
check "$tmp/ceiling-cart.jsonl" ceiling-cart -- rmse2=0.045 rmse3=0.07 cov=0.95 nees=1.5 below_uwb=1
check "$tmp/drone.jsonl" drone -- rmse2=0.03 rmse3=0.2 cov=0.95 nees=1.5 below_uwb=1
check "$tmp/hall.jsonl" hall -- rmse2=0.05 rmse3=0.09 cov=0.95 nees=2.5 below_uwb=1
# Anchors almost on a line: position across the line is barely observable; every fix says so.
check "$tmp/corridor.jsonl" corridor -- cov=0.90 degraded=0.90 below_uwb=1
# The waving handheld rig: the IMU must beat the range-only track. Its covariance is
# overconfident (3-sigma coverage ~76 %: its 0.177 m lever arm is not configured), a known limit:
# not gated.
check "$tmp/handheld.jsonl" handheld-noimu --imu off -- rmse2=0.12 cov=0.95 below_uwb=1
check "$tmp/handheld.jsonl" handheld -- rmse2=0.10 below_uwb=1 better_than="$tmp/handheld-noimu.csv"
[ "$fail" -eq 0 ] && echo "site accuracy: every recording within its gates"
exit "$fail"
