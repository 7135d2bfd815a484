#!/usr/bin/env python3
"""Two `serve --shard K/2` instances on one MQTT topic: each with its own SQLite
file, or (--postgres) both on one PostgreSQL database (a throw-away cluster, pg_cluster.py).

A real Mosquitto on a free loopback port; six simulated tags' recording lines (T0..T5, the paper
experiment with seeds 1..6) published as JSONL, one line per message, at their pace, all on one
topic (site/all/lines); two instances with the same sources (jsonl@mqtt://.../site/+/lines), `--shard 0/2` and
`--shard 1/2`, each with its own database, both publishing on uwbfuse/s1/. Checked:
- each tag is fused by exactly the instance FNV-1a-32(tag) mod 2 names (docs/scale-out.md): its
  fixes are stored there and nowhere else (SQLite), or all carry that instance's run (PostgreSQL,
  where either instance's history answers for every tag, the same fixes), and each instance
  counts the others' measurements;
- every tag's fixes are on MQTT, as many as the two stores hold together;
- each tag's stored fused fixes number within 10 % of a single offline `replay` of the same lines,
  and their 2D RMSE against the truth is within 20 % (+5 mm) of the replay's.

Usage: mqtt_shards.py UWBFUSE_BIN REPO_ROOT [--postgres]
"""
import csv
import io
import json
import os
import subprocess
import sys
import tempfile
import time
import urllib.parse

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mosquitto_helper import Broker, Subscriber, publish_paced  # noqa: E402
from pg_cluster import Cluster  # noqa: E402
from serve_helper import Serve, check, failures, poll, rmse2  # noqa: E402

BIN, ROOT = sys.argv[1], sys.argv[2]
POSTGRES = "--postgres" in sys.argv[3:]
TAGS = [f"T{i}" for i in range(6)]
SPAN_S = 6.0


def fnv1a32(s):
    h = 2166136261
    for c in s.encode():
        h = ((h ^ c) * 16777619) & 0xFFFFFFFF
    return h


def main():
    tmp = tempfile.mkdtemp(prefix="uwbfuse-shards-")
    anchors, lines, truth = [], [], {tag: [] for tag in TAGS}
    for seed, tag in enumerate(TAGS, start=1):
        path = os.path.join(tmp, f"r{seed}.jsonl")
        subprocess.run([BIN, "simulate", "--scenario", "paper", "--seed", str(seed), "--out", path], check=True, capture_output=True)
        for line in open(path):
            m = json.loads(line)
            if m["type"] == "anchor" and seed == 1:
                anchors.append(m)
            elif m["type"] in ("range", "imu", "truth") and m["t"] < SPAN_S:
                m["tag"] = tag
                if m["type"] == "truth":
                    truth[tag].append((m["t"], m["x"], m["y"]))
                else:
                    lines.append(m)
    lines.sort(key=lambda m: m["t"])
    merged = os.path.join(tmp, "merged.jsonl")
    with open(merged, "w") as f:
        for a in anchors:
            f.write(json.dumps(a) + "\n")
        for m in lines:
            f.write(json.dumps(m) + "\n")
    subprocess.run([BIN, "replay", "--in", merged, "--out", os.path.join(tmp, "replay.csv")], check=True, capture_output=True)
    replay = {tag: [] for tag in TAGS}
    for r in csv.DictReader(open(os.path.join(tmp, "replay.csv"))):
        if r["source"] == "fused":
            replay[r["tag"]].append({"t": float(r["t"]), "x": float(r["x"]), "y": float(r["y"])})

    pg = Cluster() if POSTGRES else None
    try:
        return with_broker(tmp, anchors, lines, truth, replay, pg)
    finally:
        if pg:
            pg.close()


def with_broker(tmp, anchors, lines, truth, replay, pg):
    with Broker() as broker:
        instances = []
        for k in range(2):
            site = {"version": 1, "anchors": [{"id": a["id"], "x": a["x"], "y": a["y"], "z": a["z"]} for a in anchors],
                    "sources": [{"name": "gw", "parser": "jsonl",
                                 "transport": f"mqtt://127.0.0.1:{broker.port}/site/+/lines?qos=1&client_id=uwbfuse-shard-{k}"}]}
            config = os.path.join(tmp, f"site{k}.json")
            json.dump(site, open(config, "w"))
            instances.append(Serve(BIN, ROOT, config=config, db=pg.uri if pg else None,
                                   extra_args=["--mqtt", f"mqtt://127.0.0.1:{broker.port}", "--site", "s1", "--shard", f"{k}/2"]))
        try:
            for s in instances:
                poll(lambda: s.get_json("/api/v1/health")[1],
                     lambda h: h["sources"][0]["state"] == "running" and h["mqtt"]["connected"], 10)
            sub = Subscriber(broker.port, "uwbfuse/s1/tags/+/fix")
            time.sleep(0.3)
            # One topic for all six, in the recording's order (a gateway's one stream): each epoch's
            # range lines stay together, as the JSONL reader groups them (docs/recording-format.md).
            publish_paced(broker.port, lambda line: "site/all/lines", [json.dumps(m) for m in lines])
            for s in instances:
                poll(lambda: s.get_json("/api/v1/health")[1]["pipeline"]["reorder"]["waiting"], lambda w: w == 0, 5)
            time.sleep(0.5)
            stored = [{tag: s.fixes_pages({"tag": tag})[0] for tag in TAGS} for s in instances]
            for k, s in enumerate(instances):
                h = s.get_json("/api/v1/health")[1]
                shard = h["pipeline"]["shard"]
                check(shard["index"] == k and shard["count"] == 2 and shard["other_measurements"] > 1000,
                      f"instance {k}/2 skipped {shard['other_measurements']} measurements of the other shard's tags")
                # The source skipped them itself, before the queue.
                check(h["sources"][0]["other_shard"] == shard["other_measurements"],
                      f"instance {k}/2: its source skipped {h['sources'][0]['other_shard']} of them")
            total = sum(len(stored[k][t]) for k in range(2) for t in TAGS)
            sub.wait(lambda m: len(m) >= total, 10)
            runs = [s.get_json("/api/v1/health")[1]["run"]["id"] for s in instances]
            for tag in TAGS:
                owner = fnv1a32(tag) % 2
                if pg:
                    # One database: both instances answer with every tag's fixes, the same ones, all
                    # made by the owner (its run); `here` counts them once.
                    same = [f["id"] for f in stored[0][tag]] == [f["id"] for f in stored[1][tag]]
                    by = {f["run"] for f in stored[0][tag]}
                    check(len(stored[0][tag]) > 50 and same and by == {runs[owner]},
                          f"{tag}: {len(stored[0][tag])} fixes, the same from both instances, all of run "
                          f"{runs[owner]} (instance {owner}; runs found {sorted(by)})")
                    for k, s in enumerate(instances):  # and the CSV export, from both
                        status, _, body = s.get("/api/v1/fixes.csv?" + urllib.parse.urlencode({"tag": tag}))
                        rows = list(csv.DictReader(io.StringIO(body.decode())))
                        check(status == 200 and [int(r["id"]) for r in rows] == [f["id"] for f in stored[0][tag]],
                              f"{tag}: instance {k}'s fixes.csv has the {len(rows)} fixes, in order")
                    stored[1 - owner][tag] = []
                here = [len(stored[k][tag]) for k in range(2)]
                check(here[owner] > 50 and here[1 - owner] == 0,
                      f"{tag}: fused by instance {owner} only (stored {here[0]} / {here[1]})")
                on_mqtt = len(sub.on(f"uwbfuse/s1/tags/{tag}/fix"))
                check(on_mqtt == sum(here), f"{tag}: {on_mqtt} fixes on MQTT, {sum(here)} stored")
                fused = [f for f in stored[owner][tag] if f["source"] == "fused"]
                n_replay = len(replay[tag])
                check(n_replay > 0 and abs(len(fused) - n_replay) <= 0.1 * n_replay,
                      f"{tag}: {len(fused)} fused fixes stored, replay of the same lines {n_replay}")
                e_live, e_replay = rmse2(fused, truth[tag]), rmse2(replay[tag], truth[tag])
                check(e_live <= 1.2 * e_replay + 0.005,
                      f"{tag}: fused 2D RMSE {100 * e_live:.2f} cm live, {100 * e_replay:.2f} cm replay")
            sub.close()
        finally:
            for s in instances:
                s.close()
    what = "mqtt shards on PostgreSQL" if pg else "mqtt shards"
    print(f"{what}: all checks passed" if not failures else f"{what}: {len(failures)} check(s) failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
