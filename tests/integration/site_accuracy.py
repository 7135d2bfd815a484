#!/usr/bin/env python3
"""Accuracy and uncertainty of replayed fixes on the 3D sites (docs/benchmarks.md, "Sites").

usage: site_accuracy.py SCORER RECORDING FIXES.csv NAME [GATE=VALUE ...]

The errors are the project's judge's (score-fixes.py --dims 2 and --dims 3); coverage is the
share of fused fixes whose horizontal error is within 3 sqrt(sxx + syy) -- the reported
uncertainty covers the error -- computed here with the judge's truth interpolation (linear,
gaps over 0.5 s skipped). Gates: rmse2 / rmse3 (m, upper), cov (fraction, lower), below_uwb
(1: fused 2D RMSE below the UWB-only one), degraded (fraction of fused fixes marked degraded or
reinit, lower), nees (mean e^2 / (sxx + syy) over the fused fixes, upper: 1 for an uncertainty
that is right on average, above it overconfident), better_than (another fixes CSV of the same
recording: the fused 2D RMSE below its one).
"""
import bisect
import csv
import json
import math
import subprocess
import sys


def judge(scorer, truth, fixes, dims):
    out = subprocess.run([sys.executable, scorer, "--truth", truth, "--dims", str(dims), fixes],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def coverage(truth_path, fixes_path):
    truth = []
    for line in open(truth_path):
        m = json.loads(line)
        if m.get("type") == "truth":
            truth.append((m["t"], m["x"], m["y"]))
    truth.sort()
    tt = [r[0] for r in truth]
    n = covered = not_ok = 0
    nees = 0.0
    for r in csv.DictReader(open(fixes_path)):
        if r["source"] != "fused":
            continue
        t = float(r["t"])
        if t < tt[0] or t > tt[-1]:
            continue
        i = min(max(bisect.bisect_left(tt, t), 1), len(tt) - 1)
        p, q = truth[i - 1], truth[i]
        if q[0] - p[0] > 0.5:
            continue
        w = 0.0 if q[0] == p[0] else (t - p[0]) / (q[0] - p[0])
        e = math.hypot(float(r["x"]) - (p[1] + w * (q[1] - p[1])), float(r["y"]) - (p[2] + w * (q[2] - p[2])))
        n += 1
        var = float(r["sxx"]) + float(r["syy"])
        covered += e <= 3.0 * math.sqrt(var)
        nees += e * e / var if var > 0 else float("inf")
        not_ok += r["quality"] != "ok"
    return covered / max(n, 1), not_ok / max(n, 1), nees / max(n, 1), n


def main():
    scorer, truth, fixes, name = sys.argv[1:5]
    gates = dict(g.split("=") for g in sys.argv[5:])
    s2, s3 = judge(scorer, truth, fixes, 2), judge(scorer, truth, fixes, 3)
    cov, degraded, nees, n = coverage(truth, fixes)
    f2, f3, u2 = s2["fused"]["rmse"], s3["fused"]["rmse"], s2.get("uwb", {}).get("rmse", float("nan"))
    print(f"{name}: fused 2D RMSE {f2:.3f} m, 3D RMSE {f3:.3f} m (n {n}); UWB-only 2D RMSE {u2:.3f} m; "
          f"3-sigma coverage {100 * cov:.1f} %, mean e^2/(sxx+syy) {nees:.2f}; degraded or reinit {100 * degraded:.1f} %")
    bad = []
    for k, v in gates.items():
        if k == "better_than":
            other = judge(scorer, truth, v, 2)["fused"]["rmse"]
            print(f"{name}: against {v}: fused 2D RMSE {f2:.3f} m vs {other:.3f} m")
            if not f2 < other: bad.append(f"fused 2D RMSE {f2:.3f} m not below {other:.3f} m of {v}")
            continue
        v = float(v)
        if k == "rmse2" and not f2 <= v: bad.append(f"fused 2D RMSE {f2:.3f} m > {v} m")
        elif k == "rmse3" and not f3 <= v: bad.append(f"fused 3D RMSE {f3:.3f} m > {v} m")
        elif k == "cov" and not cov >= v: bad.append(f"coverage {100 * cov:.1f} % < {100 * v:.0f} %")
        elif k == "below_uwb" and not f2 < u2: bad.append(f"fused 2D RMSE {f2:.3f} m not below UWB-only {u2:.3f} m")
        elif k == "degraded" and not degraded >= v: bad.append(f"only {100 * degraded:.1f} % marked degraded (want >= {100 * v:.0f} %)")
        elif k == "nees" and not nees <= v: bad.append(f"mean e^2/(sxx+syy) {nees:.2f} > {v}: overconfident")
        elif k not in ("rmse2", "rmse3", "cov", "below_uwb", "degraded", "nees"): bad.append(f"unknown gate {k}")
    for b in bad:
        print(f"FAIL {name}: {b}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
