#!/usr/bin/env python3
"""Scores a `uwbfuse survey` output (SITE.json) against the true anchors of a recording.

usage: survey_check.py SITE.json TRUTH.jsonl NAME --tol-cm T [--frame-as-is]

The truth is the recording's `anchor` lines. The survey's frame (docs/commissioning.md): the
first anchor of SITE.json at x = y = 0, the second on the +x axis, the third at y > 0. The truth
is put into that frame (translated, rotated about z, mirrored in y if needed) before comparing;
with --frame-as-is the truth must already be in it (checked: exit 1 if it is not) and is compared
untransformed. Checks per anchor: the horizontal error |dx, dy| <= T cm, and each axis's error
within 4 of its reported 1-sigmas + 1 cm (the sigmas are not absurd). Prints every anchor's
errors in cm. Exit 0 when every check holds.
"""
import argparse
import json
import math
import sys


def truth_anchors(path):
    out = {}
    with open(path) as f:
        for line in f:
            if '"anchor"' not in line:
                continue
            d = json.loads(line)
            if d.get("type") == "anchor":
                out[d["id"]] = (float(d["x"]), float(d["y"]), float(d["z"]))
    return out


def to_frame(truth, order):
    """The truth's x, y in the survey frame defined by the anchors in `order`."""
    x0, y0, _ = truth[order[0]]
    x1, y1, _ = truth[order[1]]
    ang = math.atan2(y1 - y0, x1 - x0)
    c, s = math.cos(-ang), math.sin(-ang)
    moved = {}
    for k, (x, y, z) in truth.items():
        dx, dy = x - x0, y - y0
        moved[k] = (c * dx - s * dy, s * dx + c * dy, z)
    if moved[order[2]][1] < 0:
        moved = {k: (x, -y, z) for k, (x, y, z) in moved.items()}
    return moved


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("site")
    ap.add_argument("truth")
    ap.add_argument("name")
    ap.add_argument("--tol-cm", type=float, required=True)
    ap.add_argument("--frame-as-is", action="store_true")
    a = ap.parse_args()

    site = json.load(open(a.site))
    anchors = site["anchors"]
    order = [x["id"] for x in anchors]
    truth = truth_anchors(a.truth)
    missing = [k for k in order if k not in truth]
    if missing or len(truth) != len(order):
        print(f"FAIL {a.name}: survey anchors {order}, truth anchors {sorted(truth)}")
        return 1
    framed = to_frame(truth, order)
    ok = True
    if a.frame_as_is:
        worst = max(math.hypot(truth[k][0] - framed[k][0], truth[k][1] - framed[k][1]) for k in order)
        if worst > 1e-9:
            print(f"FAIL {a.name}: the truth is not in the survey frame ({order[0]} at the origin, {order[1]} on +x, "
                  f"{order[2]} at y > 0): it moves by up to {worst:.3f} m when put there")
            ok = False
        framed = truth
    errs = []
    for x in anchors:
        k = x["id"]
        tx, ty, tz = framed[k]
        ex, ey, ez = x["x"] - tx, x["y"] - ty, x["z"] - tz
        sx, sy, sz = x["sigma"]["x"], x["sigma"]["y"], x["sigma"]["z"]
        h = math.hypot(ex, ey)
        errs.append(h)
        line = (f"  {a.name} {k}: error x {ex * 100:+.2f} cm, y {ey * 100:+.2f} cm, z {ez * 100:+.2f} cm, "
                f"horizontal {h * 100:.2f} cm; 1-sigma x {sx * 100:.2f} cm, y {sy * 100:.2f} cm, z {sz * 100:.2f} cm")
        bad = []
        if h > a.tol_cm / 100:
            bad.append(f"horizontal error over {a.tol_cm} cm")
        for axis, e, s in (("x", ex, sx), ("y", ey, sy), ("z", ez, sz)):
            if abs(e) > 4 * s + 0.01:
                bad.append(f"{axis} error over 4 sigma + 1 cm")
        if bad:
            ok = False
            line += "  <- " + "; ".join(bad)
        print(line)
    rms = math.sqrt(sum(e * e for e in errs) / len(errs))
    print(f"{'ok' if ok else 'FAIL'} {a.name}: {len(order)} anchors, horizontal error max {max(errs) * 100:.2f} cm, "
          f"rms {rms * 100:.2f} cm (gate {a.tol_cm} cm); bias {site['survey']['bias_m'] * 100:+.2f} cm, "
          f"rms residual {site['survey']['rms_residual_m'] * 100:.2f} cm")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
