#!/usr/bin/env python3
"""Health says when measurements are put out of order for lack of room, and what to change.

A real `serve --config site.json` whose source is a gateway on TCP (`jsonl` over
`tcp://127.0.0.1:PORT`, the test the gateway): it sends a simulated recording's lines at the pace
they were measured, stamped with their own clock. With a reorder buffer far too small for its
window (`reorder.capacity` 16, `window_s` 1 s: the paper recording's ~130 measurements/s leave
~130 waiting), the buffer releases the oldest early (`forced`). Checked:
- health's status is `degraded`, with a reason that gives the count, the capacity and the
  setting to raise (`reorder.capacity`), while `pipeline.reorder.forced` counts;
- the count in the reason is within health's counter;
- with the default capacity and window the same gateway gives no such reason, and nothing is
  forced;
- a file read as fast as it is taken (which keeps the buffer full by design, its lines in time
  order) is not reported either.

Usage: overload_health.py UWBFUSE_BIN REPO_ROOT
"""
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from serve_helper import Serve, check, failures, paper_recording, poll  # noqa: E402

BIN, ROOT = sys.argv[1], sys.argv[2]
SPAN_S = 6.0


def write_site(tmp, name, transport, reorder):
    path = os.path.join(tmp, name + ".json")
    doc = {"version": 1, "sources": [{"name": "gw", "parser": "jsonl", "transport": transport}]}
    if reorder:
        doc["reorder"] = reorder
    json.dump(doc, open(path, "w"))
    return path


class Gateway:
    """Listens on a free port; once serve connects, sends the lines at their own pace."""

    def __init__(self, anchors, lines):
        self.srv = socket.create_server(("127.0.0.1", 0))
        self.port = self.srv.getsockname()[1]
        self.payload = [json.dumps(a) + "\n" for a in anchors]
        self.lines = lines
        self.done = threading.Event()
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self):
        conn, _ = self.srv.accept()
        with conn:
            conn.sendall("".join(self.payload).encode())
            start, t0 = time.monotonic(), self.lines[0]["t"]
            i = 0
            while i < len(self.lines):
                due = self.lines[i]["t"] - t0
                wait = due - (time.monotonic() - start)
                if wait > 0:
                    time.sleep(min(wait, 0.01))
                    continue
                chunk = []
                while i < len(self.lines) and self.lines[i]["t"] - t0 <= time.monotonic() - start:
                    chunk.append(json.dumps(self.lines[i]) + "\n")
                    i += 1
                conn.sendall("".join(chunk).encode())
            self.done.set()
            time.sleep(2.0)  # serve reads the last lines before the connection closes
        self.srv.close()


def reorder_reason(h):
    return next((r for r in h.get("reasons", []) if "reorder buffer" in r), None)


def health(s):
    return s.get_json("/api/v1/health")[1]


def main():
    tmp = tempfile.mkdtemp(prefix="uwbfuse-overload-")
    try:
        anchors, lines, _ = paper_recording(BIN, tmp, 1, SPAN_S)
        # 1. Too small a buffer for the window.
        gw = Gateway(anchors, lines)
        config = write_site(tmp, "small", f"tcp://127.0.0.1:{gw.port}", {"capacity": 16, "window_s": 1.0})
        with Serve(BIN, ROOT, config=config) as s:
            h = poll(lambda: health(s), lambda h: reorder_reason(h) is not None, SPAN_S + 10)
            reason = reorder_reason(h) or ""
            forced = h["pipeline"]["reorder"]["forced"]
            check(h["status"] == "degraded" and forced > 0,
                  f"a full reorder buffer degrades health (status {h['status']}, forced {forced})")
            m = re.search(r"has been full (\d+) times, the last within a minute \(capacity 16\)", reason)
            check(m is not None and "raise reorder.capacity" in reason,
                  f"the reason gives the count, the capacity and what to raise: {reason!r}")
            check(m is not None and 0 < int(m.group(1)) <= forced,
                  f"its count ({m.group(1) if m else None}) is within health's forced counter ({forced})")
            gw.done.wait(SPAN_S + 10)
        # 2. The same gateway with the defaults.
        gw = Gateway(anchors, lines)
        config = write_site(tmp, "defaults", f"tcp://127.0.0.1:{gw.port}", None)
        with Serve(BIN, ROOT, config=config) as s:
            check(gw.done.wait(SPAN_S + 10), "the gateway sent every line")
            time.sleep(0.5)
            h = health(s)
            check(h["pipeline"]["reorder"]["forced"] == 0 and reorder_reason(h) is None,
                  f"with the defaults nothing is forced and nothing reported ({h.get('reasons')})")
            fixes, _ = s.fixes_pages({"tag": "T0", "source": "fused"})
            check(len(fixes) > 3 * SPAN_S, f"and the gateway's lines were fused ({len(fixes)} fused fixes of T0)")
        # 3. A file read at full speed.
        rec = os.path.join(tmp, "paper-1.jsonl")
        with Serve(BIN, ROOT, config=write_site(tmp, "file", f"file:{rec}", None)) as s:
            h = poll(lambda: health(s), lambda h: h["pipeline"]["reorder"]["forced"] > 0, 30)
            check(h["pipeline"]["reorder"]["forced"] > 0 and reorder_reason(h) is None,
                  f"a file read at full speed keeps the buffer full ({h['pipeline']['reorder']['forced']} forced) "
                  f"and is not reported ({h.get('reasons')})")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"{len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
