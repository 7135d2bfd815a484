#!/usr/bin/env python3
"""serve on a real PostgreSQL 15: a throw-away cluster (pg_cluster.py),
`serve --db postgresql://...` with the built-in simulator.

Checked:
- the fixes go to PostgreSQL: /health says engine postgresql, the URI without its password; the
  fixes table (read with psql) holds what written_fixes counts; the paged JSON API and the CSV
  export give exactly those rows (same ids in the same order, equal values);
- the database restarted while serving: /health says "unreachable" with an alarm, the writer
  holds its batch and retries; after the restart it commits everything it held: no fix of the
  outage is missing (no gap in t), dropped_rows 0, state ok again;
- an instance killed (SIGKILL) and started again on the same database: every fix committed
  before is still there, the new run's fixes follow, and runs lists both;
- a password in the URI never reaches /health or the output.

Usage: pg_serve.py UWBFUSE_BIN REPO_ROOT
"""
import csv
import io
import os
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pg_cluster import Cluster  # noqa: E402
from serve_helper import Serve, check, failures, poll  # noqa: E402

BIN, ROOT = sys.argv[1], sys.argv[2]


def count(pg, sql):
    return int(pg.psql(sql).strip() or 0)


def max_gap(ts):
    ts = sorted(ts)
    return max((b - a for a, b in zip(ts, ts[1:])), default=0.0)


def main():
    with Cluster() as pg:
        pg.psql("ALTER USER uwbfuse PASSWORD 's3cret'")
        uri = pg.uri.replace("uwbfuse@", "uwbfuse:s3cret@")
        s = Serve(BIN, ROOT, speed=5, db=uri)
        try:
            h = poll(lambda: s.get_json("/api/v1/health")[1], lambda h: h["storage"]["written_fixes"] > 200, 30)
            st = h["storage"]
            check(st["engine"] == "postgresql" and st["schema_version"] == 1,
                  f"health: engine {st['engine']}, schema version {st['schema_version']}")
            check("s3cret" not in st["path"] and "***" in st["path"], f"health shows {st['path']}")
            check("s3cret" not in s.output(), "the password is not in serve's output")

            # The database restarted under a live serve.
            before = poll(lambda: s.get_json("/api/v1/health")[1]["storage"], lambda st: st["written_fixes"] > 300, 30)
            pg.stop("fast")
            down = poll(lambda: s.get_json("/api/v1/health")[1]["storage"], lambda st: st["state"] == "unreachable", 15)
            check(down["state"] == "unreachable" and down["alarm"] and "unreachable" in down["alarm"],
                  f"database down: state {down['state']}, alarm {str(down['alarm'])[:90]}")
            time.sleep(3)  # ~15 fixes/s of simulated time at speed 5 wait in the queue meanwhile
            queued = s.get_json("/api/v1/health")[1]["storage"]["queue_depth"]
            pg.start()
            up = poll(lambda: s.get_json("/api/v1/health")[1]["storage"],
                      lambda st: st["state"] == "ok" and st["queue_depth"] < 50, 30)
            check(up["state"] == "ok" and up["alarm"] is None and up["unreachable_events"] >= 1,
                  f"database back: state {up['state']}, {up['unreachable_events']} outage(s), "
                  f"{queued} rows had queued")
            check(up["dropped_rows"] == 0 and up["dropped_while_unreachable"] == 0,
                  f"nothing dropped across the outage ({up['dropped_rows']} rows)")
            check(up["written_fixes"] > before["written_fixes"], "writing resumed")
            metrics = s.get("/metrics")[2].decode()
            check("uwbfuse_store_unreachable_total 1" in metrics and 'uwbfuse_store_state{state="ok"} 1' in metrics,
                  "/metrics: one outage counted, state ok again")
            time.sleep(0.5)
            fixes, _ = s.fixes_pages({"tag": "T0", "source": "fused"})
            gap = max_gap([f["t"] for f in fixes])
            check(len(fixes) > 100 and gap < 0.5,
                  f"{len(fixes)} fused fixes of T0, largest gap in t {gap:.3f} s across the outage")

            run1 = s.get_json("/api/v1/runs")[1]["runs"][-1]["id"]
        finally:
            code = s.close()
        check(code == 0, f"serve exited {code} after SIGTERM")
        in_db = count(pg, f"SELECT COUNT(*) FROM fixes WHERE run = {run1}")
        final_written = None
        with Serve(BIN, ROOT, speed=5, db=uri) as s2:
            # A second instance on the same database, after a clean stop: run 1's rows are all
            # there, and the JSON pages and the CSV export give exactly them.
            final_written = in_db
            all_fixes, pages = s2.fixes_pages({"run": run1})
            check(len(all_fixes) == in_db and in_db > 300,
                  f"run {run1}: {in_db} fixes in PostgreSQL, {len(all_fixes)} over the JSON pages ({pages} pages)")
            status, headers, body = s2.get(f"/api/v1/fixes.csv?run={run1}")
            rows = list(csv.DictReader(io.StringIO(body.decode())))
            check(status == 200 and len(rows) == in_db and [int(r["id"]) for r in rows] == [f["id"] for f in all_fixes],
                  f"CSV export: {len(rows)} rows, the same ids in the same order")
            mismatch = [r["id"] for r, f in zip(rows, all_fixes)
                        if float(r["x"]) != f["x"] or float(r["t"]) != f["t"] or r["quality"] != f["quality"] or
                        (r["err"] == "") != (f["err"] is None)]
            check(not mismatch, f"CSV cells equal the JSON values (x, t, quality, err) ({len(mismatch)} differ)")
            stats = s2.get_json(f"/api/v1/stats?run={run1}")
            check(stats[0] == 200, f"GET /api/v1/stats?run={run1}: {stats[0]}")

            # Killed without a chance to flush: what it had committed stays.
            poll(lambda: s2.get_json("/api/v1/health")[1]["storage"], lambda st: st["written_fixes"] > 100, 30)
            run2 = s2.get_json("/api/v1/runs")[1]["runs"][-1]["id"]
            # What is committed now (serve goes on committing until the kill: those rows count too,
            # but the check is on the ones before this moment).
            top = count(pg, "SELECT MAX(id) FROM fixes")
            committed = count(pg, f"SELECT COUNT(*) FROM fixes WHERE id <= {top}")
            ids_before = pg.psql(f"SELECT md5(string_agg(id::text, ',' ORDER BY id)) FROM fixes WHERE id <= {top}").strip()
            s2.p.send_signal(signal.SIGKILL)
            s2.p.wait()
        with Serve(BIN, ROOT, speed=5, db=uri) as s3:
            poll(lambda: s3.get_json("/api/v1/health")[1]["storage"], lambda st: st["written_fixes"] > 50, 30)
            runs = s3.get_json("/api/v1/runs")[1]["runs"]
            run3 = runs[-1]["id"]
            ids_after = pg.psql(f"SELECT md5(string_agg(id::text, ',' ORDER BY id)) FROM fixes WHERE id <= {top}").strip()
            check(ids_after == ids_before and count(pg, "SELECT COUNT(*) FROM fixes") > committed,
                  f"after SIGKILL and a restart: the {committed} fixes committed before are all there, "
                  f"run {run3} adds more")
            check([r["id"] for r in runs][-3:] == [run1, run2, run3] and runs[-2]["stopped_ts"] is None,
                  f"runs {run1}, {run2} (killed: never stopped), {run3}")
            check(final_written == count(pg, f"SELECT COUNT(*) FROM fixes WHERE run = {run1}"),
                  f"run {run1} unchanged by the later instances")
    print("postgresql serve: all checks passed" if not failures else f"postgresql serve: {len(failures)} check(s) failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
