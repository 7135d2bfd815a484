#!/usr/bin/env python3
"""Zone events on MQTT: a real Mosquitto, `serve --sim paper --mqtt ... --site z1`
with a zone on the paper's path (PUT /api/v1/zones with an admin token). Checked: every enter and
exit the server stores (GET /api/v1/zone-events) is published on uwbfuse/z1/zones/<zone>/events,
in order, the same payload fields (tag, zone, event, t, ts) as the stored event, and counted in
health's mqtt.zone_events_published.

Usage: mqtt_zones.py UWBFUSE_BIN REPO_ROOT
"""
import json
import os
import subprocess
import sys
import tempfile
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mosquitto_helper import Broker, Subscriber  # noqa: E402
from serve_helper import Serve, check, failures, poll  # noqa: E402

BIN, ROOT = sys.argv[1], sys.argv[2]
# The paper's tag walks the 1.2 m square's left side here (the browser test's zone).
ZONE = {"id": "left-column", "name": "Left column", "polygon": [[0.15, 0.45], [0.45, 0.45], [0.45, 1.05], [0.15, 1.05]],
        "z_min": None, "z_max": None}


def main():
    tmp = tempfile.mkdtemp(prefix="uwbfuse-mqtt-zones-")
    db = os.path.join(tmp, "serve.db")
    migrations = os.path.join(ROOT, "migrations")
    token = subprocess.run([BIN, "token", "create", "--role", "admin", "--db", db, "--migrations", migrations],
                           check=True, capture_output=True, text=True).stdout.strip()
    with Broker() as broker:
        sub = Subscriber(broker.port, "uwbfuse/z1/zones/+/events")
        with Serve(BIN, ROOT, speed=5, db=db,
                   extra_args=["--mqtt", f"mqtt://127.0.0.1:{broker.port}", "--site", "z1"]) as s:
            poll(lambda: s.get_json("/api/v1/health")[1], lambda h: h["mqtt"]["connected"], 10)
            req = urllib.request.Request(s.base + "/api/v1/zones", method="PUT",
                                         data=json.dumps({"zones": [ZONE], "dwell_s": 1}).encode(),
                                         headers={"Authorization": "Bearer " + token, "Content-Type": "application/json"})
            with urllib.request.urlopen(req, timeout=10) as r:
                check(r.status == 200, f"PUT /api/v1/zones: {r.status}")
            topic = "uwbfuse/z1/zones/left-column/events"
            got = sub.wait(lambda m: sum(1 for t, p in m if t == topic and '"exit"' in p) >= 1, 90)
            check(got, "an enter and an exit of the paper's tag published within 90 s")
            stored = poll(lambda: s.get_json("/api/v1/zone-events?zone=left-column")[1]["events"],
                          lambda e: len(e) >= len(sub.on(topic)), 10)
            published = [json.loads(p) for p in sub.on(topic)]
            keys = ("tag", "zone", "event", "t", "ts")
            check(len(published) >= 2 and [{k: e[k] for k in keys} for e in published] ==
                  [{k: e[k] for k in keys} for e in stored[:len(published)]],
                  f"{len(published)} events on MQTT, equal to the first {len(published)} of {len(stored)} stored "
                  f"({[e['event'] for e in published]})")
            check(all(e["type"] == "zone" for e in published), "payloads are the WebSocket zone message")
            mq = s.get_json("/api/v1/health")[1]["mqtt"]
            check(mq["zone_events_published"] == len(stored) and mq["zone_events_dropped"] == 0,
                  f"health: {mq['zone_events_published']} zone events published, {mq['zone_events_dropped']} dropped")
        sub.close()
    print("mqtt zones: all checks passed" if not failures else f"mqtt zones: {len(failures)} check(s) failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
