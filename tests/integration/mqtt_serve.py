#!/usr/bin/env python3
"""`serve` against a real Mosquitto: positions in and out over MQTT.

A broker on a free loopback port; `serve --config site.json --mqtt mqtt://127.0.0.1:PORT --site s1`
whose only source is `jsonl@mqtt://127.0.0.1:PORT/site/+/lines?qos=1&client_id=...` (a wildcard
topic, a persistent session). Two simulated tags' recording lines are published as a gateway
would (one line per message, no newline, each tag on its own topic, at their own pace). Checked:
- every fix serve stores is published on uwbfuse/s1/tags/<tag>/fix, for both tags, as the
  WebSocket fix message (type, tag, quality); the counts over MQTT equal the stored ones;
- the instance's status (online) and the source's health are retained: a late subscriber gets them;
- a payload over the transport's 1 MiB limit is dropped and counted, and nothing else is lost;
- the broker restarted on its port: the source and the publisher both reconnect (health and
  /metrics say so meanwhile), and the fixes of lines sent afterwards are published again;
- serve killed with SIGKILL: the broker publishes its last will, the instance "offline".

Usage: mqtt_serve.py UWBFUSE_BIN REPO_ROOT
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mosquitto_helper import Broker, Subscriber, publish_file, publish_paced  # noqa: E402
from serve_helper import Serve, check, failures, poll  # noqa: E402

BIN, ROOT = sys.argv[1], sys.argv[2]


def recording(seed, tag, tmp):
    path = os.path.join(tmp, f"r{seed}.jsonl")
    subprocess.run([BIN, "simulate", "--scenario", "paper", "--seed", str(seed), "--out", path],
                   check=True, capture_output=True)
    anchors, lines = [], []
    for line in open(path):
        m = json.loads(line)
        if m["type"] == "anchor":
            anchors.append(m)
        elif m["type"] in ("range", "imu"):
            m["tag"] = tag
            lines.append(m)
    return anchors, lines


def span(lines, t0, t1):
    return [json.dumps(m) for m in lines if t0 <= m["t"] < t1]


def main():
    tmp = tempfile.mkdtemp(prefix="uwbfuse-mqtt-test-")
    anchors, t0_lines = recording(1, "T0", tmp)
    _, t1_lines = recording(2, "T1", tmp)
    merged = sorted(t0_lines + t1_lines, key=lambda m: m["t"])
    with Broker() as broker:
        site = {"version": 1,
                "anchors": [{"id": a["id"], "x": a["x"], "y": a["y"], "z": a["z"]} for a in anchors],
                "sources": [{"name": "gw", "parser": "jsonl",
                             "transport": f"mqtt://127.0.0.1:{broker.port}/site/+/lines?qos=1&client_id=uwbfuse-it"}]}
        config = os.path.join(tmp, "site.json")
        json.dump(site, open(config, "w"))
        sub = Subscriber(broker.port, "uwbfuse/s1/#")
        with Serve(BIN, ROOT, config=config, extra_args=["--mqtt", f"mqtt://127.0.0.1:{broker.port}", "--site", "s1"]) as s:
            h = poll(lambda: s.get_json("/api/v1/health")[1],
                     lambda h: h.get("sources", [{}])[0].get("state") == "running" and h.get("mqtt", {}).get("connected"), 10)
            check(h["sources"][0]["state"] == "running", "the MQTT source is running (subscribed) before anything is sent")
            check(h["mqtt"]["connected"], "the publisher is connected")
            instance_topic = h["mqtt"]["instance_topic"]
            check(sub.wait(lambda m: any(t == instance_topic for t, _ in m), 5), "the instance's status is published")

            # Two tags through one wildcard subscription, each line a message without its newline.
            sent = publish_paced(broker.port, lambda line: f"site/{json.loads(line)['tag']}/lines", span(merged, 0, 8))
            check(sent.get("site/T0/lines", 0) > 500 and sent.get("site/T1/lines", 0) > 500,
                  f"both tags' lines sent ({sent})")
            done = poll(lambda: s.get_json("/api/v1/health")[1]["pipeline"]["reorder"]["waiting"], lambda w: w == 0, 5)
            time.sleep(0.5)
            stored = {tag: s.fixes_pages({"tag": tag})[0] for tag in ("T0", "T1")}
            for tag in ("T0", "T1"):
                topic = f"uwbfuse/s1/tags/{tag}/fix"
                sub.wait(lambda m: len([1 for t, _ in m if t == topic]) >= len(stored[tag]), 5)
                got = [json.loads(p) for p in sub.on(topic)]
                check(len(stored[tag]) > 100, f"{tag}: {len(stored[tag])} fixes stored")
                check(len(got) == len(stored[tag]), f"{tag}: every stored fix published on {topic} ({len(got)} of {len(stored[tag])})")
                check(all(g.get("type") == "fix" and g.get("tag") == tag and g.get("quality") in ("ok", "degraded", "reinit")
                          and isinstance(g.get("x"), float) for g in got), f"{tag}: each is the WebSocket fix message, with quality")
                check({g["source"] for g in got} == {"uwb", "fused"}, f"{tag}: UWB and fused fixes both published")
                fused_t = sorted(round(g["t"], 6) for g in got if g["source"] == "fused")
                check(fused_t == sorted(round(f["t"], 6) for f in stored[tag] if f["source"] == "fused"),
                      f"{tag}: the published fused fixes are the stored ones (same times)")
            h = s.get_json("/api/v1/health")[1]
            check(h["mqtt"]["dropped_disconnected"] == 0 and h["mqtt"]["dropped_backlog"] == 0, "no fix dropped by the publisher")
            check(h["sources"][0]["bad_frames"] == 0, f"no line refused by the parser ({h['sources'][0]['bad_frames']})")

            # Retained: what a subscriber that comes late gets at once.
            late = Subscriber(broker.port, "uwbfuse/s1/+/+/status")
            late.wait(lambda m: len(m) >= 2, 5)
            late.close()
            statuses = {t: json.loads(p) for t, p in late.messages}
            check(statuses.get(instance_topic, {}).get("state") == "online", "the instance's online status is retained")
            gw = statuses.get("uwbfuse/s1/sources/gw/status", {})
            check(gw.get("name") == "gw" and gw.get("state") == "running" and gw.get("messages", 0) > 1000,
                  f"the source's health is retained ({gw.get('state')}, {gw.get('messages')} messages)")

            # A payload over the limit: dropped and counted, not fed in part.
            big = os.path.join(tmp, "big.txt")
            with open(big, "w") as f:
                f.write(("x" * 1023 + "\n") * 1200)
            publish_file(broker.port, "site/T0/lines", big)
            h = poll(lambda: s.get_json("/api/v1/health")[1], lambda h: h["sources"][0]["transport_dropped"] >= 1, 5)
            src = h["sources"][0]
            check(src["transport_dropped"] == 1, f"the 1.2 MB payload is dropped and counted ({src['transport_dropped']})")
            check("1 MiB" in (src["last_error"] or ""), f"and the source says why: {src['last_error']}")

            # The broker goes away and comes back on its port.
            broker.stop()
            h = poll(lambda: s.get_json("/api/v1/health")[1],
                     lambda h: h["sources"][0]["state"] in ("backing-off", "disconnected") and not h["mqtt"]["connected"], 10)
            check(h["sources"][0]["state"] in ("backing-off", "disconnected"), f"source {h['sources'][0]['state']} while the broker is down")
            check(not h["mqtt"]["connected"] and h["status"] == "degraded" and any("MQTT broker" in r for r in h.get("reasons", [])),
                  "health: degraded, the publisher not connected, and why")
            _, _, metrics = s.get("/metrics")
            check(b"uwbfuse_mqtt_connected 0" in metrics, "/metrics: uwbfuse_mqtt_connected 0")
            broker.start()
            sub.close()
            sub = Subscriber(broker.port, "uwbfuse/s1/tags/+/fix")
            h = poll(lambda: s.get_json("/api/v1/health")[1],
                     lambda h: h["sources"][0]["state"] == "running" and h["mqtt"]["connected"], 40)
            check(h["sources"][0]["state"] == "running" and h["sources"][0]["connects"] >= 2,
                  f"the source reconnected (connects {h['sources'][0]['connects']})")
            check(h["mqtt"]["connected"] and h["mqtt"]["connects"] >= 2, f"the publisher reconnected (connects {h['mqtt']['connects']})")
            before = len(s.fixes_pages({"tag": "T0"})[0])
            publish_paced(broker.port, lambda line: "site/T0/lines", span(t0_lines, 8, 11))
            time.sleep(1.0)
            after = len(s.fixes_pages({"tag": "T0"})[0])
            sub.wait(lambda m: len(m) >= after - before, 5)
            check(after - before > 30 and len(sub.on("uwbfuse/s1/tags/T0/fix")) == after - before,
                  f"after the restart: {after - before} new fixes stored, {len(sub.on('uwbfuse/s1/tags/T0/fix'))} published")

            # Killed: the broker says offline for it (the last will).
            will = Subscriber(broker.port, instance_topic)
            will.wait(lambda m: len(m) >= 1, 5)
            s.p.send_signal(signal.SIGKILL)
            s.p.wait(10)
            offline = will.wait(lambda m: any(json.loads(p).get("state") == "offline" for _, p in m), 25)
            will.close()
            check(offline, "after SIGKILL the instance's status is 'offline' (its last will)")
        sub.close()
    print("mqtt serve: all checks passed" if not failures else f"mqtt serve: {len(failures)} check(s) failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
