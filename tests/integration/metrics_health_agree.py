#!/usr/bin/env python3
"""/metrics and /api/v1/health agree on every number they share (issue 16, point 2).

Both are rendered from one registry (server/obs): each family that /health shows too names its
health field in its HELP line, "(/api/v1/health: storage/written_fixes)". Two real `serve`s run
their input to the end -- the simulator at speed 100, then a live `file:` source of a recording
the simulator wrote -- and /metrics is scraped, /health read, /metrics scraped again. For every
sample of such a family, /health must hold the value at that place: for the simulator, once
nothing moves (the run finished, the store's queue empty, its counts steady), exactly the same in
all three; for the file source (its last measurements still leave the reorder buffer as the run
clock reaches them), between the two scrapes. The number of samples compared and the layers they cover are
checked, so a mapping that matches nothing fails; promtool checks the live source's text too.

Usage: metrics_health_agree.py UWBFUSE_BIN REPO_ROOT   (env PROMTOOL: another promtool)
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from serve_helper import Serve, check, failures, poll  # noqa: E402

BIN, ROOT = sys.argv[1], sys.argv[2]

SAMPLE = re.compile(r'^([a-zA-Z_:][a-zA-Z0-9_:]*)(?:\{(.*)\})?\s+(\S+)$')
LABEL = re.compile(r'([a-zA-Z_][a-zA-Z0-9_]*)="((?:[^"\\]|\\.)*)"\s*,?\s*')
HEALTH = re.compile(r'\(/api/v1/health: ([^)]+)\)$')


def parse(text):
    """({family: (type, health path or None)}, [(name, {labels}, value)])."""
    families, samples, helps = {}, [], {}
    for line in text.splitlines():
        if line.startswith("# HELP "):
            _, _, name, *rest = line.split(" ", 3)
            m = HEALTH.search(rest[0] if rest else "")
            helps[name] = m.group(1) if m else None
        elif line.startswith("# TYPE "):
            _, _, name, kind = line.split(" ", 3)
            families[name] = (kind, helps.get(name))
        elif line and not line.startswith("#"):
            m = SAMPLE.match(line)
            if not m:
                raise ValueError(f"cannot parse {line!r}")
            labels = {k: v.replace('\\"', '"').replace("\\n", "\n").replace("\\\\", "\\")
                      for k, v in LABEL.findall(m.group(2) or "")}
            samples.append((m.group(1), labels, float(m.group(3))))
    return families, samples


def resolve(doc, path, labels):
    """The value at `path` (server/obs/metric.h's syntax) for these labels; KeyError if absent."""
    node = doc
    for seg in path.split("/"):
        seg = re.sub(r"\{(\w+)\}", lambda m: labels[m.group(1)], seg)
        m = re.fullmatch(r"([\w-]+)\[(\w+)=(\w+)\]", seg)
        if m:
            matches = [e for e in node[m.group(1)] if e.get(m.group(2)) == labels[m.group(3)]]
            if len(matches) != 1:
                raise KeyError(f"{seg}: {len(matches)} elements")
            node = matches[0]
        else:
            node = node[seg]
    return node


def as_number(v):
    if isinstance(v, bool):
        return 1.0 if v else 0.0
    return float(v)


def quiet(s, extra):
    """The health document once the run finished and nothing moves between two reads."""
    def settled(pair):
        a, b = pair
        keys = lambda h: (h["storage"]["written_fixes"], h["storage"]["written_measurements"], h["storage"]["queue_depth"],
                          [src["messages"] for src in h["sources"]])
        return a["storage"]["queue_depth"] == 0 and keys(a) == keys(b) and extra(b)
    def read():
        # Two reads further apart than the writer's batch period (100 ms): a batch taken off the
        # queue (depth 0) but still being committed shows as a change between them.
        a = s.get_json("/api/v1/health")[1]
        time.sleep(0.3)
        return a, s.get_json("/api/v1/health")[1]
    pair = poll(read, settled, 120, interval=0.5)
    return pair and settled(pair)


def compare(s, name, strict):
    _, _, first = s.get("/metrics")
    _, health = s.get_json("/api/v1/health")
    _, _, second = s.get("/metrics")
    fam1, smp1 = parse(first.decode())
    _, smp2 = parse(second.decode())
    after = {(n, tuple(sorted(l.items()))): v for n, l, v in smp2}
    compared, exact, layers, missing, wrong = 0, 0, set(), [], []
    for n, labels, v1 in smp1:
        kind, path = fam1.get(n, (None, None))
        if not path:
            continue
        key = (n, tuple(sorted(labels.items())))
        v2 = after.get(key, v1)
        try:
            h = resolve(health, path, labels)
        except (KeyError, TypeError, IndexError) as e:
            missing.append(f"{n}{labels} -> {path}: {e}")
            continue
        if h is None:
            wrong.append(f"{n}{labels} = {v1} but health {path} is null")
            continue
        hv = as_number(h)
        # Strict (nothing moves): the same value. Otherwise health, read between the two scrapes,
        # lies between them (counters only grow; a gauge that moved, in between).
        ok = hv == v1 == v2 if strict else min(v1, v2) <= hv <= max(v1, v2)
        compared += 1
        exact += hv == v1
        layers.add(path.split("/")[0].split("[")[0])
        if not ok:
            wrong.append(f"{n}{labels}: /metrics {v1} then {v2}, /health {path} = {h}")
    check(not missing, f"{name}: every shared sample has its /health field ({len(missing)} missing) {missing[:5]}")
    check(not wrong, f"{name}: /metrics and /health agree on {compared} shared samples ({exact} exactly equal) {wrong[:5]}")
    return compared, layers, fam1, smp1, first.decode()


def promtool_clean(text, name):
    promtool = os.environ.get("PROMTOOL") or shutil.which("promtool")
    if not check(promtool is not None, "promtool found (Debian's prometheus package; tools/setup.sh installs it)"):
        return
    r = subprocess.run([promtool, "check", "metrics"], input=text, capture_output=True, text=True, timeout=60)
    out = (r.stdout + r.stderr).strip()
    check(r.returncode == 0 and out == "", f"{name}: promtool check metrics: status {r.returncode} {out[:300]}")


def main():
    # 1. The simulator, run to its end (172 s of experiment at 100x).
    with Serve(BIN, ROOT, speed=100) as s:
        finished = poll(lambda: s.get_json("/api/v1/health")[1], lambda h: h["run"] and h["run"]["stopped_ts"], 60)
        if not check(finished, "the simulated run finishes within 60 s"):
            print(s.output())
            return 1
        check(quiet(s, lambda h: True), "the simulator's numbers stop moving")
        n, layers, fams, samples, _ = compare(s, "simulator", strict=True)
        check(n >= 40, f"simulator: {n} shared samples compared (at least 40)")
        want = {"storage", "websocket", "sources", "engines", "anchor_monitor"}
        check(want <= layers, f"simulator: they cover {sorted(want)} ({sorted(layers)})")
        # The new per-tag numbers are there: the engine's counts, c with its sigma, the anchor biases.
        names = {x[0] for x in samples}
        for fam in ("uwbfuse_engine_ranges_gated_total", "uwbfuse_engine_zupts_total", "uwbfuse_engine_imu_drops_total",
                    "uwbfuse_engine_range_offset_meters", "uwbfuse_engine_range_offset_sigma_meters",
                    "uwbfuse_engine_anchor_bias_meters", "uwbfuse_source_bytes_total", "uwbfuse_source_state"):
            check(fam in names, f"simulator: /metrics has {fam}")
        zupts = [v for nm, l, v in samples if nm == "uwbfuse_engine_zupts_total" and l.get("tag") == "T0"]
        check(zupts and zupts[0] > 0, f"simulator: T0's engine applied zero-velocity updates at the stops ({zupts})")
        check(s.close() == 0, "serve exits 0")

    # 2. A live file source: the pipeline's queue and a live source's state as well.
    tmp = tempfile.mkdtemp(prefix="uwbfuse-agree-")
    try:
        rec = os.path.join(tmp, "r.jsonl")
        subprocess.run([BIN, "simulate", "--scenario", "paper", "--seed", "2", "--out", rec], check=True,
                       capture_output=True, timeout=120)
        site = os.path.join(tmp, "site.json")
        with open(site, "w") as f:
            json.dump({"sources": [{"name": "uwb0", "parser": "jsonl", "transport": f"file:{rec}"}]}, f)
        with Serve(BIN, ROOT, config=site) as s:
            # The reorder buffer releases the recording's last measurements as the run clock reaches
            # their time, so fixes may still be made: health is compared between two scrapes.
            done = lambda h: all(src["state"] == "finished" for src in h["sources"]) and h["pipeline"]["queue"]["depth"] == 0
            check(poll(lambda: s.get_json("/api/v1/health")[1], done, 120, interval=0.5), "the file source finishes")
            n, layers, fams, samples, text = compare(s, "file source", strict=False)
            check(n >= 60, f"file source: {n} shared samples compared (at least 60)")
            want = {"storage", "websocket", "sources", "engines", "pipeline", "anchor_monitor"}
            check(want <= layers, f"file source: they cover {sorted(want)} ({sorted(layers)})")
            state = {l["state"]: v for nm, l, v in samples if nm == "uwbfuse_source_state" and l["source"] == "uwb0"}
            check(state.get("finished") == 1 and sum(state.values()) == 1, f"file source: uwb0's state is finished {state}")
            promtool_clean(text, "file source")
            check(s.close() == 0, "serve exits 0")
            out = s.output()
            check("source_state source=uwb0 parser=jsonl" in out and "state=finished" in out,
                  "the source's state changes are structured log lines")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"{len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
