#!/usr/bin/env python3
"""A recording whose antenna delays are known (docs/commissioning.md, "Antenna-delay calibration").

usage: delayed_recording.py OUT.jsonl SITE.json [--tag-delay M] [--seed N] [--duration S] [--static]
                             [--source TRANSPORT] [--anchor-delays]

Five anchors range each other (every pair at 2 Hz); tag T0 stands on (3, 2, 1) m for the first
10 s, then walks a 1.5 m circle around it (--static: it stays on the point). Every range is the true distance plus the two devices'
delays (anchors 5, -3, 12, 2, 7 cm; the tag --tag-delay, default 25 cm) plus Gaussian noise of
2 cm; truth lines every 0.1 s. SITE.json gets the anchors (their delays too with --anchor-delays): what `serve --config` and
`calibrate-delays --config` read. The delays are printed as JSON on stdout for the checks.
"""
import argparse
import json
import math
import random

ANCHORS = {"A0": (0.0, 0.0, 2.5), "A1": (8.0, 0.0, 2.4), "A2": (8.0, 6.0, 2.6), "A3": (0.0, 6.0, 2.45), "A4": (5.0, 4.0, 0.3)}
ANCHOR_DELAY = {"A0": 0.05, "A1": -0.03, "A2": 0.12, "A3": 0.02, "A4": 0.07}
POINT = (3.0, 2.0, 1.0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("site")
    ap.add_argument("--tag-delay", type=float, default=0.25)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--static", action="store_true")
    ap.add_argument("--anchor-delays", action="store_true")
    ap.add_argument("--source", help="a jsonl source for SITE.json, e.g. file:OUT.jsonl?pace=device")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    ids = sorted(ANCHORS)

    def dist(p, q):
        return math.sqrt(sum((x - y) ** 2 for x, y in zip(p, q)))

    def tag_at(t):
        if t < 10.0 or a.static:
            return POINT
        w = 2 * math.pi / 20.0
        return (POINT[0] + 1.5 * math.sin(w * (t - 10)), POINT[1] + 1.5 * (1 - math.cos(w * (t - 10))), POINT[2])

    lines = [json.dumps({"type": "anchor", "id": i, "x": ANCHORS[i][0], "y": ANCHORS[i][1], "z": ANCHORS[i][2]}) for i in ids]
    steps = int(a.duration * 10)
    for s in range(steps):
        t = round(s * 0.1, 3)
        p = tag_at(t)
        lines.append(json.dumps({"type": "truth", "t": t, "tag": "T0", "x": p[0], "y": p[1], "z": p[2]}))
        for k, i in enumerate(ids):
            d = dist(p, ANCHORS[i]) + ANCHOR_DELAY[i] + a.tag_delay + rng.gauss(0, 0.02)
            lines.append(json.dumps({"type": "range", "t": round(t + 0.001 * (k + 1), 4), "tag": "T0", "anchor": i, "d": round(d, 4)}))
        if s % 5 == 0:
            for x in range(len(ids)):
                for y in range(x + 1, len(ids)):
                    i, j = ids[x], ids[y]
                    d = dist(ANCHORS[i], ANCHORS[j]) + ANCHOR_DELAY[i] + ANCHOR_DELAY[j] + rng.gauss(0, 0.02)
                    lines.append(json.dumps({"type": "anchor_range", "t": round(t + 0.05, 3), "from": i, "to": j, "d": round(d, 4)}))
    with open(a.out, "w") as f:
        f.write("\n".join(lines) + "\n")
    site = {"version": 1, "anchors": [{"id": i, "x": ANCHORS[i][0], "y": ANCHORS[i][1], "z": ANCHORS[i][2]} for i in ids],
            "tags": [{"id": "T0"}],
            "reference_points": [{"name": "P1", "x": POINT[0], "y": POINT[1], "z": POINT[2]}]}
    if a.anchor_delays:
        site["antenna_delays"] = {"anchors": {i: {"delta_m": ANCHOR_DELAY[i], "sigma_m": 0.003} for i in ids}}
    if a.source:
        site["sources"] = [{"name": "rec", "parser": "jsonl", "transport": a.source}]
    with open(a.site, "w") as f:
        json.dump(site, f, indent=2)
    print(json.dumps({"anchors": ANCHOR_DELAY, "tags": {"T0": a.tag_delay}, "point": POINT}))


if __name__ == "__main__":
    main()
