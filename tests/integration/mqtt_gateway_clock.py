#!/usr/bin/env python3
"""A JSONL gateway on MQTT with its own clock (issue 15): fixes as good as a replay of its lines.

A real Mosquitto on a free loopback port; `serve --config site.json` whose source is
`jsonl@mqtt://127.0.0.1:PORT/gw/lines`. A gateway publishes a simulated recording (the paper
experiment) as a gateway does: every 100 ms one message with what was measured meanwhile, the IMU
lines first, then the range lines, each stamped by the gateway's own clock, once 1000 s ahead of
the server's and once 5 s behind it (plus serve's uptime). Checked, for both: every range epoch
reaches the engine (but 2 %, late on a loaded machine), and the number of fused fixes and their 2D RMSE
against the recording's truth equal those of a plain `uwbfuse replay` of the same lines, within
2 % and 10 % (+2 mm); the fixes carry the gateway's stamps.

Usage: mqtt_gateway_clock.py UWBFUSE_BIN REPO_ROOT
"""
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mosquitto_helper import Broker, Gateway  # noqa: E402
from serve_helper import Serve, check, failures, paper_recording, poll, rmse2  # noqa: E402

BIN, ROOT = sys.argv[1], sys.argv[2]
SPAN_S = 20.0
BATCH_S = 0.1


def replay(tmp, anchors, lines):
    path = os.path.join(tmp, "lines.jsonl")
    with open(path, "w") as f:
        for m in anchors + lines:
            f.write(json.dumps(m) + "\n")
    out = os.path.join(tmp, "replay.csv")
    subprocess.run([BIN, "replay", "--in", path, "--out", out], check=True, capture_output=True)
    return [{"t": float(r["t"]), "x": float(r["x"]), "y": float(r["y"])} for r in csv.DictReader(open(out)) if r["source"] == "fused"]


def batches(lines, ahead_s):
    """One payload per 100 ms: its IMU lines, then its range lines, stamped by the gateway's clock."""
    out = []
    for k in range(int(SPAN_S / BATCH_S)):
        inside = [m for m in lines if k * BATCH_S <= m["t"] < (k + 1) * BATCH_S]
        ordered = [m for m in inside if m["type"] == "imu"] + [m for m in inside if m["type"] == "range"]
        out.append("".join(json.dumps(dict(m, t=m["t"] + ahead_s)) + "\n" for m in ordered).encode())
    return out


def range_epochs(lines):
    """How many range reports the JSONL reader makes of the batches: consecutive range lines of one t."""
    n, last = 0, None
    for payload in batches(lines, 0.0):
        for line in payload.decode().splitlines():
            m = json.loads(line)
            t = m["t"] if m["type"] == "range" else None
            n += t is not None and t != last
            last = t
    return n


def run_gateway(tmp, anchors, lines, truth, expected, ahead_s):
    what = f"gateway clock {'%+g' % ahead_s} s"
    with Broker() as broker:
        site = {"version": 1, "anchors": [{"id": a["id"], "x": a["x"], "y": a["y"], "z": a["z"]} for a in anchors],
                # The window spans a batch's age; the capacity holds the whole run, so nothing leaves
                # for lack of room: only by when it happened.
                "reorder": {"window_s": 0.25, "capacity": 65536},
                "sources": [{"name": "gw", "parser": "jsonl", "transport": f"mqtt://127.0.0.1:{broker.port}/gw/lines"}]}
        config = os.path.join(tmp, "site.json")
        json.dump(site, open(config, "w"))
        with Serve(BIN, ROOT, config=config) as s:
            h = poll(lambda: s.get_json("/api/v1/health")[1], lambda h: h["sources"][0]["state"] == "running", 10)
            check(h["sources"][0]["state"] == "running", f"{what}: the MQTT source is subscribed")
            gw = Gateway(broker.port)
            start = time.time()
            for k, payload in enumerate(batches(lines, ahead_s)):
                # A batch goes out when its 100 ms are over.
                wait = start + (k + 1) * BATCH_S - time.time()
                if wait > 0:
                    time.sleep(wait)
                gw.publish("gw/lines", payload)
            gw.close()
            # Everything has arrived once the source has parsed every line and the buffer is empty.
            n_messages = sum(1 for m in lines if m["type"] == "imu") + range_epochs(lines)
            h = poll(lambda: s.get_json("/api/v1/health")[1],
                     lambda h: h["sources"][0]["messages"] >= n_messages and h["pipeline"]["reorder"]["waiting"] == 0, 15)
            p = h["pipeline"]
            check(h["sources"][0]["messages"] == n_messages and h["sources"][0]["bad_frames"] == 0,
                  f"{what}: {h['sources'][0]['messages']} of {n_messages} measurements parsed")
            check(p["reorder"]["waiting"] == 0, f"{what}: the reorder buffer emptied ({p['reorder']['waiting']} waiting)")
            n_epochs = n_messages - sum(1 for m in lines if m["type"] == "imu")
            # A reader or fusion thread stalled longer than the window on a loaded machine may let
            # one epoch come late; the old behaviour lost every epoch here (or held all of them).
            lost = n_epochs - p["fusion"]["range_epochs"]
            check(lost <= 0.02 * n_epochs and p["fusion"]["out_of_order"] <= 0.02 * n_epochs,
                  f"{what}: {p['fusion']['range_epochs']} of {n_epochs} range epochs fused, "
                  f"{p['fusion']['out_of_order']} out of order, {p['reorder']['late']} late")
            time.sleep(0.5)  # the writer's last batch
            fixes = [f for f in s.fixes_pages({"tag": "T0"})[0] if f["source"] == "fused"]
            check(fixes and all(ahead_s - 1 < f["t"] < ahead_s + SPAN_S + 1 for f in fixes),
                  f"{what}: the fixes carry the gateway's stamps ({fixes[0]['t'] if fixes else None} ..)")
            live = [dict(f, t=f["t"] - ahead_s) for f in fixes]
            check(abs(len(live) - len(expected)) <= 0.02 * len(expected),
                  f"{what}: {len(live)} fused fixes, the replay of the same lines {len(expected)}")
            e_live, e_replay = rmse2(live, truth), rmse2(expected, truth)
            check(e_live <= 1.1 * e_replay + 0.002 and e_replay <= 1.1 * e_live + 0.002,
                  f"{what}: fused 2D RMSE {100 * e_live:.2f} cm live, {100 * e_replay:.2f} cm replay")


def main():
    tmp = tempfile.mkdtemp(prefix="uwbfuse-gwclock-")
    try:
        anchors, lines, truth = paper_recording(BIN, tmp, 3, SPAN_S)
        expected = replay(tmp, anchors, lines)
        check(len(expected) > 100, f"the replay has {len(expected)} fused fixes")
        for ahead_s in (1000.0, -5.0):
            run_gateway(tmp, anchors, lines, truth, expected, ahead_s)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("mqtt gateway clock: all checks passed" if not failures else f"mqtt gateway clock: {len(failures)} check(s) failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
