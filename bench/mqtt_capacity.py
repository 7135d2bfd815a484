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
queue, MQTT publisher) and the fused position's latency (range message published -> the first
fused fix of that epoch received, provisional or time-ordered; epochs sent in the first 3 s, while
each tag's filter converges, left out) has a p99 under 50 ms. Prints a line per run and a JSON
summary at the end.

With --provisional the instances publish provisional fixes (serve --provisional-fixes): each range
epoch is fixed on arrival, before it waits reorder.window_s (--window) for its IMU batch.
--qos 0 publishes and subscribes the gateways' lines at QoS 0 (default 1: every message
acknowledged by the broker, and by each instance to the broker).

Usage: bench/mqtt_capacity.py [--seconds 60] [--tags 50,100,200,300,500] [--setups postgres,sqlite]
                              [--window 0.25] [--provisional] [--qos 1]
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


def one_run(setup, tags, seconds, recording, anchors, tmp, window_s, provisional, qos):
    pg = Cluster() if setup == "postgres" else None
    shards = 2 if setup == "postgres" else 1
    try:
        with Broker() as broker:
            instances = []
            for k in range(shards):
                # Sized for a batch's age and every tag's lines of it: each line waits until the
                # window is past when it happened (docs/mqtt.md, "The gateway's clock"), so the
                # window is also the least latency of a time-ordered fix.
                site = {"version": 1, "anchors": anchors, "reorder": {"window_s": window_s, "capacity": 65536},
                        "sources": [{"name": "gw", "parser": "jsonl",
                                     "transport": f"mqtt://127.0.0.1:{broker.port}/site/+/lines?qos={qos}&client_id=cap-{k}"}]}
                config = os.path.join(tmp, f"site-{setup}-{tags}-{k}.json")
                json.dump(site, open(config, "w"))
                db = pg.uri if pg else os.path.join(tmp, f"cap-{tags}.db")
                extra = ["--mqtt", f"mqtt://127.0.0.1:{broker.port}", "--site", "s1"]
                if provisional:
                    extra.append("--provisional-fixes")
                if shards > 1:
                    extra += ["--shard", f"{k}/{shards}"]
                instances.append(Serve(BIN, ROOT, config=config, db=db, extra_args=extra))
            try:
                for s in instances:
                    poll(lambda: health(s), lambda h: h["sources"][0]["state"] == "running" and h["mqtt"]["connected"], 15)
                try:
                    load = subprocess.run([LOAD, "--port", str(broker.port), "--tags", str(tags), "--seconds", str(seconds),
                                           "--recording", recording, "--site", "s1", "--qos", str(qos)],
                                          capture_output=True, text=True, timeout=seconds + 120)
                except subprocess.TimeoutExpired:
                    # The generator could not hand its messages to the broker (the machine is
                    # saturated): this count does not hold.
                    return {"setup": setup, "tags": tags, "window_s": window_s, "provisional": provisional, "held": False,
                            "failure": f"uwbfuse-mqtt-load did not finish within {seconds + 120:.0f} s"}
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
    # Measurements the instances themselves let go: the full measurement queue's drops (the
    # fusion thread behind its readers) and what reached the reorder stage after newer ones left.
    queue_drops = sum(s.get("queue_drops", 0) for s in src)
    late = sum(h["pipeline"]["reorder"]["late"] for h in hs)
    r = {"setup": setup, "tags": tags, "window_s": window_s, "provisional": provisional, "qos": qos,
         "seconds": round(gen["seconds"], 1), "messages_per_s": round(gen["messages_per_s"]),
         "lines_sent": gen["lines"], "measurements_sent": gen["measurements"], "measurements_stored": stored_meas, "fixes_stored": stored_fixes,
         "fixes_received": gen["fixes_received"], "provisional_received": gen["provisional_received"],
         "epochs_positioned": gen["epochs_positioned"], "dropped": dropped, "latency_ms": gen["latency_ms"],
         "final_latency_ms": gen["final_latency_ms"], "uwb_latency_ms": gen["uwb_latency_ms"],
         "made_latency_ms": gen["made_latency_ms"], "delivery_latency_ms": gen["delivery_latency_ms"],
         "all_latency_ms": gen["all_latency_ms"], "warmup_s": gen["warmup_s"],
         "queue_drops": queue_drops, "reorder_late": late,
         "queue_high_water": max(h["pipeline"]["queue"]["high_water"] for h in hs),
         "store_blocked_submits": sum(h["storage"]["blocked_submits"] for h in hs),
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
    ap.add_argument("--window", type=float, default=0.25, help="reorder.window_s of the instances, s")
    ap.add_argument("--provisional", action="store_true", help="serve --provisional-fixes")
    ap.add_argument("--qos", type=int, choices=(0, 1), default=1, help="QoS of the gateways' lines")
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
            r = one_run(setup, n, a.seconds, recording, anchors, tmp, a.window, a.provisional, a.qos)
            results.append(r)
            print("  " + json.dumps(r), flush=True)
            if "failure" in r:
                print(f"  NOT held: {r['failure']}", flush=True)
                break
            def ms(key):
                return {k: (v if v is not None else float("nan")) for k, v in r[key].items()}
            lat, fin = ms("latency_ms"), ms("final_latency_ms")
            print(f"  {'held' if r['held'] else 'NOT held'}: {r['messages_per_s']} msg/s in, measurements stored "
                  f"{r['measurements_stored']}/{r['measurements_sent']}, fixes on MQTT {r['fixes_received']}/{r['fixes_stored']} "
                  f"stored (+{r['provisional_received']} provisional), dropped {r['dropped']} (queue {r['queue_drops']}, "
                  f"late {r['reorder_late']}), fused position latency "
                  f"p50 {lat['p50']:.1f} ms p99 {lat['p99']:.1f} ms max {lat['max']:.1f} ms; time-ordered fused fix "
                  f"p50 {fin['p50']:.1f} ms p99 {fin['p99']:.1f} ms", flush=True)
            if not r["held"]:
                break  # larger counts will not hold either
    best = {s: max([r["tags"] for r in results if r["setup"] == s and r["held"]], default=0) for s in a.setups.split(",")}
    print(json.dumps({"largest_held": best, "runs": results}, indent=1))


if __name__ == "__main__":
    main()
