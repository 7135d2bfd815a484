"""A real `uwbfuse serve` with the built-in simulator on a free loopback port, for the python
integration tests (metrics_promtool.py, fixes_csv_python.py, storage_faults.py). Standard
library only.

    with Serve(bin, root, speed=5) as s:      # a temp dir for the database, removed on exit
        status, body = s.get_json("/api/v1/health")
    s = Serve(bin, root, speed=20, db=path)   # a database of the caller's, left where it is
    s = Serve(bin, root, config="site.json")  # live sources from a configuration, no simulator
    fixes, pages = s.fixes_pages({"tag": "T0"})   # every fix over the paged JSON API
    check(ok, "what")                         # prints ok/FAIL; the test exits 1 if `failures`
    rmse2(fixes, truth)                       # 2D RMSE of fixes against [(t, x, y)] truth samples
    anchors, lines, truth = paper_recording(bin, tmp, seed, span_s)   # a simulated run's first span_s
"""
import bisect
import json
import math
import os
import re
import shutil
import signal
import subprocess
import tempfile
import threading
import time
import urllib.error
import urllib.parse
import urllib.request


class Serve:
    def __init__(self, bin_path, root, speed=5, extra_args=(), db=None, config=None):
        self.tmp = tempfile.mkdtemp(prefix="uwbfuse-py-") if db is None else None
        self.db = db if db is not None else os.path.join(self.tmp, "serve.db")
        run = ["--config", config] if config else ["--sim", "paper", "--speed", str(speed)]
        self.p = subprocess.Popen(
            [bin_path, "serve", "--listen", "127.0.0.1:0", "--db", self.db, *run,
             "--migrations", os.path.join(root, "migrations"), "--web", os.path.join(root, "web"), *extra_args],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines = []
        self.cv = threading.Condition()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()
        line = self.wait_for("listening on", 20)
        if line is None:
            self.close()
            raise RuntimeError("serve did not print its listening line within 20 s:\n" + self.output())
        self.port = int(re.search(r":(\d+)\s*$", line).group(1))
        self.base = f"http://127.0.0.1:{self.port}"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _read(self):
        for line in self.p.stdout:
            with self.cv:
                self.lines.append(line.rstrip("\n"))
                self.cv.notify_all()
        with self.cv:
            self.cv.notify_all()

    def wait_for(self, text, seconds):
        """The first output line containing text, waiting up to seconds; None if none came."""
        deadline = time.time() + seconds
        with self.cv:
            while True:
                for line in self.lines:
                    if text in line:
                        return line
                left = deadline - time.time()
                if left <= 0 or self.p.poll() is not None:
                    return None
                self.cv.wait(min(left, 0.2))

    def output(self):
        with self.cv:
            return "\n".join(self.lines[-40:])

    def get(self, path, timeout=30):
        """(status, headers, body bytes) of GET path; HTTP errors are returned, not raised."""
        try:
            with urllib.request.urlopen(self.base + path, timeout=timeout) as r:
                return r.status, r.headers, r.read()
        except urllib.error.HTTPError as e:
            return e.code, e.headers, e.read()

    def get_json(self, path):
        status, _, body = self.get(path)
        return status, json.loads(body or b"{}")

    def fixes_pages(self, params, limit=10000):
        """Every fix of GET /api/v1/fixes?params, following next_cursor: (fixes, pages)."""
        fixes, pages, cursor = [], 0, None
        while True:
            q = dict(params, limit=limit, **({"cursor": cursor} if cursor else {}))
            status, page = self.get_json("/api/v1/fixes?" + urllib.parse.urlencode(q))
            if status != 200:
                raise RuntimeError(f"GET /api/v1/fixes {q}: {status} {page}")
            fixes += page["fixes"]
            pages += 1
            cursor = page["next_cursor"]
            if cursor is None:
                return fixes, pages
            if pages > 10000:
                raise RuntimeError("next_cursor never ends")

    def close(self):
        """SIGTERM (SIGKILL after 30 s), the last output lines read, then the temp dir (if this
        made one) removed. Returns the exit code."""
        code = self.p.poll()
        if code is None:
            self.p.send_signal(signal.SIGTERM)
            try:
                code = self.p.wait(30)
            except subprocess.TimeoutExpired:
                self.p.kill()
                code = self.p.wait()
        self.reader.join(5)
        if self.tmp:
            shutil.rmtree(self.tmp, ignore_errors=True)
        return code


# One line per check ("ok   ..." / "FAIL ..."); a test exits 1 when `failures` is not empty.
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)
    return ok


def poll(fn, pred, seconds, interval=0.1):
    """Calls fn() until pred(value) holds or seconds pass; returns the last value."""
    deadline = time.time() + seconds
    while True:
        v = fn()
        if pred(v) or time.time() >= deadline:
            return v
        time.sleep(interval)


def paper_recording(bin_path, tmp, seed, span_s):
    """`uwbfuse simulate --scenario paper --seed SEED`, cut to its first span_s seconds: the anchor
    lines, the range and IMU lines (dicts, in the recording's order) and the truth [(t, x, y)]."""
    path = os.path.join(tmp, f"paper-{seed}.jsonl")
    subprocess.run([bin_path, "simulate", "--scenario", "paper", "--seed", str(seed), "--out", path], check=True,
                   capture_output=True)
    anchors, lines, truth = [], [], []
    for line in open(path):
        m = json.loads(line)
        if m["type"] == "anchor":
            anchors.append(m)
        elif m["type"] == "truth" and m["t"] < span_s:
            truth.append((m["t"], m["x"], m["y"]))
        elif m["type"] in ("range", "imu") and m["t"] < span_s:
            lines.append(m)
    return anchors, lines, truth


def rmse2(fixes, truth):
    """2D RMSE of fixes ({"t", "x", "y"}) against the nearest truth sample ((t, x, y), in time order)."""
    ts = [t for t, _, _ in truth]
    se, n = 0.0, 0
    for f in fixes:
        i = min(range(max(bisect.bisect_left(ts, f["t"]) - 1, 0), min(bisect.bisect_left(ts, f["t"]) + 1, len(ts))),
                key=lambda k: abs(ts[k] - f["t"]))
        se += (f["x"] - truth[i][1]) ** 2 + (f["y"] - truth[i][2]) ** 2
        n += 1
    return math.sqrt(se / n) if n else float("nan")
