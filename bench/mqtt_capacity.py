#!/usr/bin/env python3
"""The capacity benchmark (docs/benchmarks.md): N tags at 10 Hz ranging and
100 Hz IMU (IMU lines batched 10 per message) published on a real Mosquitto by
uwbfuse-mqtt-load, fused by `serve` instances subscribed to the gateways' topic, fixes back on
MQTT, history in the store. Two set-ups, each on this machine:

    postgres: two shards (--shard 0/2, 1/2) on one PostgreSQL database (a throw-away cluster)
    sqlite:   one instance with its SQLite file

For each tag count, a run holds when, over the whole run: every published measurement was stored
(the instances' written_measurements, a row per IMU line and per range epoch, add up to those
sent), every stored fix reached
the consumer (fixes received on MQTT = fixes stored), nothing was dropped anywhere (store,
queue, MQTT publisher) and the fix latency (range message published -> its fix received) has a
p99 under 50 ms. Prints a line per run and a JSON summary at the end.

Usage: bench/mqtt_capacity.py [--seconds 60] [--tags 50,100,200,300,500] [--setups postgres,sqlite]
       (run from the repository root, after a build: build/server/cli/uwbfuse, build/bench/uwbfuse-mqtt-load)
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "integration"))
from mosquitto_helper import Broker  # noqa: E402
from pg_cluster import Cluster  # noqa: E402
from serve_helper import Serve, poll  # noqa: E402

BIN = os.path.join(ROOT, "build", "server", "cli", "uwbfuse")
LOAD = os.path.join(ROOT, "build", "bench", "uwbfuse-mqtt-load")


def health(s):
    return s.get_json("/api/v1/health")[1]


def one_run(setup, tags, seconds, recording, anchors, tmp):
    pg = Cluster() if setup == "postgres" else None
    shards = 2 if setup == "postgres" else 1
    try:
        with Broker() as broker:
            instances = []
            for k in range(shards):
                # Sized for a batch's age and every tag's lines of it: each line waits until the
                # window is past when it happened (docs/mqtt.md, "The gateway's clock"), so the
                # window is also the least fix latency.
                site = {"version": 1, "anchors": anchors, "reorder": {"window_s": 0.25, "capacity": 65536},
                        "sources": [{"name": "gw", "parser": "jsonl",
                                     "transport": f"mqtt://127.0.0.1:{broker.port}/site/+/lines?qos=1&client_id=cap-{k}"}]}
                config = os.path.join(tmp, f"site-{setup}-{tags}-{k}.json")
                json.dump(site, open(config, "w"))
                db = pg.uri if pg else os.path.join(tmp, f"cap-{tags}.db")
                extra = ["--mqtt", f"mqtt://127.0.0.1:{broker.port}", "--site", "s1"]
                if shards > 1:
                    extra += ["--shard", f"{k}/{shards}"]
                instances.append(Serve(BIN, ROOT, config=config, db=db, extra_args=extra))
            try:
                for s in instances:
                    poll(lambda: health(s), lambda h: h["sources"][0]["state"] == "running" and h["mqtt"]["connected"], 15)
                load = subprocess.run([LOAD, "--port", str(broker.port), "--tags", str(tags), "--seconds", str(seconds),
                                       "--recording", recording, "--site", "s1"],
                                      capture_output=True, text=True, timeout=seconds + 120)
                if load.returncode != 0:
                    raise RuntimeError("uwbfuse-mqtt-load failed: " + load.stderr)
                gen = json.loads(load.stdout)
                for s in instances:
                    poll(lambda: health(s)["storage"], lambda st: st["queue_depth"] == 0, 30)
                hs = [health(s) for s in instances]
            finally:
                for s in instances:
                    s.close()
    finally:
        if pg:
            pg.close()
    # Each instance also stores the site's anchors as measurements of its run, once.
    stored_meas = sum(h["storage"]["written_measurements"] for h in hs) - len(anchors) * shards
    # With one shared database every instance reports its own writes; with SQLite, one instance.
    stored_fixes = sum(h["storage"]["written_fixes"] for h in hs)
    dropped = sum(h["storage"]["dropped_rows"] + h["mqtt"]["dropped_disconnected"] + h["mqtt"]["dropped_backlog"]
                  for h in hs)
    src = [h["sources"][0] for h in hs]
    r = {"setup": setup, "tags": tags, "seconds": round(gen["seconds"], 1), "messages_per_s": round(gen["messages_per_s"]),
         "lines_sent": gen["lines"], "measurements_sent": gen["measurements"], "measurements_stored": stored_meas, "fixes_stored": stored_fixes,
         "fixes_received": gen["fixes_received"], "dropped": dropped, "latency_ms": gen["latency_ms"],
         "min_fixes_per_tag": gen["min_fixes_per_tag"], "generator_behind_ticks": gen["behind_ticks"],
         "source_errors": [s.get("errors", s.get("parse_errors", 0)) for s in src]}
    r["held"] = (stored_meas == gen["measurements"] and stored_fixes == gen["fixes_received"] and dropped == 0 and
                 gen["latency_ms"]["p99"] == gen["latency_ms"]["p99"] and gen["latency_ms"]["p99"] < 50.0)
    return r


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--tags", default="50,100,200,300,500")
    ap.add_argument("--setups", default="postgres,sqlite")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="uwbfuse-capacity-")
    recording = os.path.join(tmp, "paper.jsonl")
    subprocess.run([BIN, "simulate", "--scenario", "paper", "--seed", "1", "--out", recording], check=True,
                   capture_output=True)
    anchors = [{"id": m["id"], "x": m["x"], "y": m["y"], "z": m["z"]}
               for m in map(json.loads, open(recording)) if m["type"] == "anchor"]
    results = []
    for setup in a.setups.split(","):
        for n in [int(x) for x in a.tags.split(",")]:
            print(f"{setup}: {n} tags for {a.seconds:.0f} s ...", flush=True)
            r = one_run(setup, n, a.seconds, recording, anchors, tmp)
            results.append(r)
            print("  " + json.dumps(r), flush=True)
            lat = {k: (v if v is not None else float("nan")) for k, v in r["latency_ms"].items()}
            print(f"  {'held' if r['held'] else 'NOT held'}: {r['messages_per_s']} msg/s in, measurements stored "
                  f"{r['measurements_stored']}/{r['measurements_sent']}, fixes on MQTT {r['fixes_received']}/{r['fixes_stored']} "
                  f"stored, dropped {r['dropped']}, latency p50 {lat['p50']:.1f} ms p99 {lat['p99']:.1f} ms "
                  f"max {lat['max']:.1f} ms", flush=True)
            if not r["held"]:
                break  # larger counts will not hold either
    best = {s: max([r["tags"] for r in results if r["setup"] == s and r["held"]], default=0) for s in a.setups.split(",")}
    print(json.dumps({"largest_held": best, "runs": results}, indent=1))


if __name__ == "__main__":
    main()
