#!/usr/bin/env python3
"""Provisional fixes (issue 15, point 6): a range epoch fixed on arrival, ahead of its IMU batch.

A real Mosquitto on a free loopback port; `serve --config site.json --mqtt ... --site s1
--provisional-fixes` whose source is `jsonl@mqtt://.../gw/lines`, with a 0.25 s reorder window. A
gateway publishes a simulated recording (the paper experiment) every 100 ms as the capacity
benchmark's generator does: the range lines of those 100 ms first, then their IMU lines. A
subscriber on uwbfuse/s1/tags/+/fix notes when each fix arrives. Checked:
- each fused range epoch gets a provisional fix ("provisional": true) before its time-ordered
  one, and the provisional one arrives a window sooner (median latency from the range's
  publication below half the time-ordered one's, and below 0.1 s);
- the provisional fixes' 2D RMSE against the truth is within 20 % (+5 mm) of the time-ordered
  ones', and their 3-sigma ellipses cover at least 90 % of their errors;
- every fix published has the fields docs/schemas/ws-fix.schema.json requires and no other;
- nothing provisional is stored: the REST history has exactly the time-ordered fused fixes;
- without --provisional-fixes none are published; --provisional-fixes without --mqtt is refused.

Usage: mqtt_provisional.py UWBFUSE_BIN REPO_ROOT
"""
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mosquitto_helper import Broker, Gateway, Subscriber  # noqa: E402
from serve_helper import Serve, check, failures, paper_recording, poll, rmse2  # noqa: E402

BIN, ROOT = sys.argv[1], sys.argv[2]
SPAN_S = 20.0
BATCH_S = 0.1
WINDOW_S = 0.25


def batches(lines):
    """One payload per 100 ms: its range lines, then its IMU lines (the harder order)."""
    out = []
    for k in range(int(SPAN_S / BATCH_S)):
        inside = [m for m in lines if k * BATCH_S <= m["t"] < (k + 1) * BATCH_S]
        ordered = [m for m in inside if m["type"] == "range"] + [m for m in inside if m["type"] == "imu"]
        out.append("".join(json.dumps(m) + "\n" for m in ordered).encode())
    return out


def covered(f, truth_xy):
    ex, ey = f["x"] - truth_xy[0], f["y"] - truth_xy[1]
    sxx, syy, sxy = f["sxx"], f["syy"], f["sxy"]
    det = sxx * syy - sxy * sxy
    if not det > 0:
        return False
    return (syy * ex * ex - 2 * sxy * ex * ey + sxx * ey * ey) / det <= 9.0


def nearest(truth, t):
    return min(truth, key=lambda r: abs(r[0] - t))[1:]


def site_config(tmp, anchors, port):
    site = {"version": 1, "anchors": [{"id": a["id"], "x": a["x"], "y": a["y"], "z": a["z"]} for a in anchors],
            "reorder": {"window_s": WINDOW_S, "capacity": 65536},
            "sources": [{"name": "gw", "parser": "jsonl", "transport": f"mqtt://127.0.0.1:{port}/gw/lines"}]}
    path = os.path.join(tmp, "site.json")
    json.dump(site, open(path, "w"))
    return path


def run(tmp, anchors, lines, truth, provisional):
    what = "with --provisional-fixes" if provisional else "without --provisional-fixes"
    with Broker() as broker:
        config = site_config(tmp, anchors, broker.port)
        args = ["--mqtt", f"mqtt://127.0.0.1:{broker.port}", "--site", "s1"] + (["--provisional-fixes"] if provisional else [])
        with Serve(BIN, ROOT, config=config, extra_args=args) as s:
            h = poll(lambda: s.get_json("/api/v1/health")[1], lambda h: h["sources"][0]["state"] == "running", 10)
            check(h["sources"][0]["state"] == "running", f"{what}: the MQTT source is subscribed")
            sub = Subscriber(broker.port, "uwbfuse/s1/tags/+/fix")
            time.sleep(0.5)  # the subscription is in place
            gw = Gateway(broker.port)
            start = time.time()
            sent = {}  # gateway t of a range line -> when its batch went out
            for k, payload in enumerate(batches(lines)):
                wait = start + (k + 1) * BATCH_S - time.time()
                if wait > 0:
                    time.sleep(wait)
                gw.publish("gw/lines", payload)
                now = time.time()
                for line in payload.decode().splitlines():
                    m = json.loads(line)
                    if m["type"] == "range":
                        sent.setdefault(m["t"], now)
            gw.close()
            h = poll(lambda: s.get_json("/api/v1/health")[1], lambda h: h["pipeline"]["reorder"]["waiting"] == 0, 15)
            time.sleep(1.0)  # the last fixes reach the subscriber and the writer's last batch the store
            sub.close()
            fixes = [(json.loads(p), at) for (_, p), at in zip(sub.messages, sub.times)]
            schema = json.load(open(os.path.join(ROOT, "docs", "schemas", "ws-fix.schema.json")))
            allowed, required = set(schema["properties"]), set(schema["required"])
            off = [f for f, _ in fixes if not required <= set(f) <= allowed or f.get("provisional", True) is not True]
            check(fixes and not off, f"{what}: {len(fixes)} fixes published, {len(off)} off ws-fix.schema.json's fields"
                  + (f" (e.g. {sorted(set(off[0]) ^ required)})" if off else ""))
            fused = [(f, at) for f, at in fixes if f["source"] == "fused"]
            final = [(f, at) for f, at in fused if not f.get("provisional")]
            prov = [(f, at) for f, at in fused if f.get("provisional")]
            stored = [f for f in s.fixes_pages({"tag": "T0"})[0] if f["source"] == "fused"]
            check(len(final) > 100 and abs(len(stored) - len(final)) <= 0.01 * len(final) + 1,
                  f"{what}: {len(final)} time-ordered fused fixes published, {len(stored)} stored")
            check(not any(f.get("provisional") for f in stored), f"{what}: nothing provisional is stored")
            if not provisional:
                check(not prov, f"{what}: {len(prov)} provisional fixes published")
                return
            # Gateway stamps equal the recording's: the JSONL source aligns the gateway's clock
            # and keeps its t.
            first_prov = {}
            for f, at in prov:
                first_prov.setdefault(f["t"], (f, at))
            paired = [(first_prov[f["t"]], (f, at)) for f, at in final if f["t"] in first_prov]
            check(len(paired) >= 0.9 * len(final), f"{what}: {len(paired)} of {len(final)} fused epochs had a provisional fix")
            ahead = sum(1 for (_, pa), (_, fa) in paired if pa <= fa)
            check(ahead >= 0.95 * len(paired), f"{what}: {ahead} of {len(paired)} provisional fixes came first")
            lat_prov = [pa - sent[f["t"]] for (f, pa), _ in paired if f["t"] in sent]
            lat_final = [fa - sent[f["t"]] for _, (f, fa) in paired if f["t"] in sent]
            if lat_prov and lat_final:
                mp, mf = statistics.median(lat_prov), statistics.median(lat_final)
                check(mp < 0.5 * mf and mp < 0.1,
                      f"{what}: median latency {1000 * mp:.1f} ms provisional, {1000 * mf:.1f} ms time-ordered")
            else:
                check(False, f"{what}: no latency measured")
            e_prov = rmse2([f for (f, _), _ in paired], truth)
            e_final = rmse2([f for _, (f, _) in paired], truth)
            check(e_prov <= 1.2 * e_final + 0.005,
                  f"{what}: 2D RMSE {100 * e_prov:.2f} cm provisional, {100 * e_final:.2f} cm time-ordered")
            cov = sum(covered(f, nearest(truth, f["t"])) for (f, _), _ in paired) / max(len(paired), 1)
            check(cov >= 0.9, f"{what}: provisional 3-sigma coverage {100 * cov:.1f} %")


def refused_without_broker(tmp, anchors):
    config = site_config(tmp, anchors, 1)
    r = subprocess.run([BIN, "serve", "--config", config, "--listen", "127.0.0.1:0", "--db", os.path.join(tmp, "x.db"),
                        "--provisional-fixes"], capture_output=True, text=True, timeout=30)
    check(r.returncode != 0 and "--provisional-fixes" in r.stderr and "--mqtt" in r.stderr,
          f"--provisional-fixes without --mqtt is refused (exit {r.returncode}: {r.stderr.strip()[:160]})")


def main():
    tmp = tempfile.mkdtemp(prefix="uwbfuse-provisional-")
    try:
        anchors, lines, truth = paper_recording(BIN, tmp, 2, SPAN_S)
        run(tmp, anchors, lines, truth, provisional=True)
        run(tmp, anchors, lines, truth, provisional=False)
        refused_without_broker(tmp, anchors)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("mqtt provisional: all checks passed" if not failures else f"mqtt provisional: {len(failures)} check(s) failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
