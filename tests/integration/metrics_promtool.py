#!/usr/bin/env python3
"""`promtool check metrics` on a live /metrics.

A real `serve` with the simulator; once fixes are being made, /metrics is scraped twice, a second
apart, and each scrape is piped to Prometheus' own linter: any output or a nonzero status fails.
The check is shown to bite first (the live text with one HELP line removed must be refused). Then
the text is parsed and a few families checked: declared with the documented type, values finite,
uwbfuse_fixes_total's six series present and growing between the scrapes, every counter
non-decreasing, uwbfuse_store_state exactly one 1 (ok), the batch histogram's buckets cumulative
with +Inf equal to _count, the queue capacity the one health reports. /api/v1/metrics must give
the same families.

promtool is Debian's `prometheus` package; tools/setup.sh installs it for the test command. A
missing promtool fails this test (it does not skip): the check is part of the suite.

Usage: metrics_promtool.py UWBFUSE_BIN REPO_ROOT   (env PROMTOOL: another promtool)
"""
import math
import os
import re
import shutil
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from serve_helper import Serve, check, failures, poll  # noqa: E402

BIN, ROOT = sys.argv[1], sys.argv[2]


SAMPLE = re.compile(r'^([a-zA-Z_:][a-zA-Z0-9_:]*)(?:\{(.*)\})?\s+(\S+)(?:\s+-?\d+)?$')
LABEL = re.compile(r'([a-zA-Z_][a-zA-Z0-9_]*)="((?:[^"\\]|\\.)*)"\s*,?\s*')


def parse(text):
    """({family: type}, {(name, ((label, value), ...)): float})."""
    types, samples = {}, {}
    for line in text.splitlines():
        if line.startswith("# TYPE "):
            _, _, name, kind = line.split(None, 3)
            types[name] = kind
        elif line and not line.startswith("#"):
            m = SAMPLE.match(line)
            if not m:
                raise ValueError(f"cannot parse sample line: {line!r}")
            labels = tuple(sorted(LABEL.findall(m.group(2) or "")))
            samples[(m.group(1), labels)] = float(m.group(3))
    return types, samples


def family_of(name, types):
    if name in types:
        return name
    for suffix in ("_bucket", "_sum", "_count"):
        if name.endswith(suffix) and types.get(name[: -len(suffix)]) in ("histogram", "summary"):
            return name[: -len(suffix)]
    return None


def promtool_check(promtool, text):
    r = subprocess.run([promtool, "check", "metrics"], input=text, capture_output=True, text=True, timeout=60)
    return r.returncode, (r.stdout + r.stderr).strip()


def main():
    promtool = os.environ.get("PROMTOOL") or shutil.which("promtool")
    if not promtool or not os.access(promtool, os.X_OK):
        print(f"FAIL promtool not found{' at ' + promtool if promtool else ''}: "
              "install Debian's `prometheus` package (apt-get install prometheus; "
              "tools/setup.sh installs it for `bash tools/test.sh`), or set PROMTOOL")
        return 1

    # Speed 5: the simulated run (172 s) lasts about 34 s, longer than this test needs.
    with Serve(BIN, ROOT, speed=5) as s:
        def scrape(path="/metrics"):
            status, headers, body = s.get(path)
            return status, headers.get("Content-Type", ""), body.decode("utf-8")

        def fixes_made(text):
            _, samples = parse(text)
            return sum(v for (name, _), v in samples.items() if name == "uwbfuse_fixes_total")

        # Wait until fixes are being made (and committed): the counters have something to say.
        text = poll(lambda: scrape()[2], lambda t: fixes_made(t) > 0 and "uwbfuse_store_fixes_written_total 0\n" not in t, 20)
        if not check(fixes_made(text) > 0, f"fixes are being made within 20 s ({fixes_made(text):.0f})"):
            print(s.output())
            return 1

        status, ctype, first = scrape()
        check(status == 200, f"GET /metrics: {status}")
        check(ctype == "text/plain; version=0.0.4; charset=utf-8", f"Content-Type {ctype!r}")
        _, health = s.get_json("/api/v1/health")
        time.sleep(1.0)
        _, _, second = scrape()

        # promtool bites: the live text without its first HELP line is refused.
        lines = first.splitlines(keepends=True)
        help_at = next(i for i, l in enumerate(lines) if l.startswith("# HELP "))
        code, out = promtool_check(promtool, "".join(lines[:help_at] + lines[help_at + 1:]))
        check(code != 0 and "no help text" in out, f"promtool refuses the text with a HELP line removed ({code}: {out[:120]})")

        for name, text in (("first", first), ("second", second)):
            code, out = promtool_check(promtool, text)
            check(code == 0 and out == "", f"promtool check metrics on the {name} scrape: status {code}"
                  + (f", said:\n{out}" if out else ", no output"))

        t1, s1 = parse(first)
        t2, s2 = parse(second)
        check(set(t1) == set(t2), "both scrapes declare the same families")
        undeclared = sorted({n for n, _ in s1 if family_of(n, t1) is None})
        check(not undeclared, f"every sample belongs to a declared family {undeclared[:5]}")
        check(all(math.isfinite(v) for v in s1.values()), "every value is finite")

        expected = {
            "uwbfuse_fixes_total": "counter", "uwbfuse_store_fixes_written_total": "counter",
            "uwbfuse_store_measurements_written_total": "counter", "uwbfuse_store_queue_depth": "gauge",
            "uwbfuse_store_queue_capacity": "gauge", "uwbfuse_store_state": "gauge",
            "uwbfuse_store_batch_seconds": "histogram", "uwbfuse_api_responses_total": "counter",
            "uwbfuse_ws_clients": "gauge", "uwbfuse_anchor_monitor_state": "gauge",
        }
        for fam, kind in expected.items():
            check(t1.get(fam) == kind, f"{fam} is a {kind} (declared: {t1.get(fam)})")

        # uwbfuse_fixes_total: all six series, and more fixes in the second scrape.
        series = {dict(l).get("source") + "/" + dict(l).get("quality"): v
                  for (n, l), v in s1.items() if n == "uwbfuse_fixes_total"}
        want = {f"{src}/{q}" for src in ("uwb", "fused") for q in ("ok", "degraded", "reinit")}
        check(set(series) == want, f"uwbfuse_fixes_total has the six source/quality series: {sorted(series)}")
        f1, f2 = fixes_made(first), fixes_made(second)
        check(f2 > f1, f"uwbfuse_fixes_total grows in 1 s: {f1:.0f} -> {f2:.0f}")
        fused = lambda smp: sum(v for (n, l), v in smp.items() if n == "uwbfuse_fixes_total" and dict(l)["source"] == "fused")
        check(fused(s2) > fused(s1), f"fused fixes grow too: {fused(s1):.0f} -> {fused(s2):.0f}")
        w1 = s1.get(("uwbfuse_store_fixes_written_total", ())), s2.get(("uwbfuse_store_fixes_written_total", ()))
        check(None not in w1 and 0 < w1[0] <= f1 and w1[0] <= w1[1], f"fixes committed ({w1}) at most the fixes made ({f1:.0f}), growing")
        hw = health["storage"]["written_fixes"]
        check(None not in w1 and w1[0] <= hw <= w1[1], f"health's written_fixes {hw} lies between the scrapes' {w1}")

        # Counters never go down.
        counters = [k for k in s1 if t1.get(family_of(k[0], t1)) == "counter"
                    or (t1.get(family_of(k[0], t1)) == "histogram" and not k[0].endswith("_sum"))]
        down = [k for k in counters if k in s2 and s2[k] < s1[k]]
        check(counters and not down, f"{len(counters)} counter series, none went down {down[:3]}")
        check(all(s1[k] >= 0 for k in counters), "counters are >= 0")
        # Our own scrapes and health call were answered 2xx and counted.
        r2xx = lambda smp: smp.get(("uwbfuse_api_responses_total", (("code", "2xx"),)), -1)
        check(r2xx(s2) > r2xx(s1) > 0, f"uwbfuse_api_responses_total{{code=\"2xx\"}} counts our requests: {r2xx(s1):.0f} -> {r2xx(s2):.0f}")

        states = {dict(l)["state"]: v for (n, l), v in s1.items() if n == "uwbfuse_store_state"}
        check(sorted(states.values()) == [0.0] * (len(states) - 1) + [1.0] and states.get("ok") == 1.0,
              f"uwbfuse_store_state: exactly one 1, on ok {states}")
        cap = s1.get(("uwbfuse_store_queue_capacity", ()))
        check(cap == health["storage"]["queue_capacity"] and cap > 0,
              f"queue capacity {cap} = health's {health['storage']['queue_capacity']}")

        buckets = sorted(((float(dict(l)["le"]), v) for (n, l), v in s1.items() if n == "uwbfuse_store_batch_seconds_bucket"))
        count = s1.get(("uwbfuse_store_batch_seconds_count", ()))
        total = s1.get(("uwbfuse_store_batch_seconds_sum", ()))
        check(len(buckets) >= 2 and buckets[-1][0] == math.inf, f"uwbfuse_store_batch_seconds has buckets up to +Inf ({len(buckets)})")
        check(all(a[1] <= b[1] for a, b in zip(buckets, buckets[1:])), "its buckets are cumulative")
        check(buckets and count == buckets[-1][1] and count > 0, f"+Inf bucket = _count = {count} batches")
        check(total is not None and 0 < total < count * 10, f"_sum {total} s, within 10 s per batch")

        status, ctype, api = scrape("/api/v1/metrics")
        check(status == 200 and set(parse(api)[0]) == set(t1), "/api/v1/metrics gives the same families")

        code = s.close()
        check(code == 0, f"serve exits 0 on SIGTERM (got {code})")
    print(f"{len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
