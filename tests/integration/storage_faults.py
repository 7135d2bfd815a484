#!/usr/bin/env python3
"""Storage faults against a real `serve`.

full-disk: a real full file system (a 6 MB tmpfs, pre-filled to leave about 1.5 MB): the disk
fills while the simulated run goes on, and the server must survive the run's end on the full
disk, exit 0 on SIGTERM with a summary that says what was not stored, start again on the
still-full disk and serve the stored history (degraded), and write again, its run included, once
space returns. Skips (77) where a tmpfs cannot be mounted (not root, or no CAP_SYS_ADMIN).

deleted: the database file deleted under the running server: health says so within seconds
(degraded, storage state "gone"), writing stops, and the SIGTERM summary does not call anything
stored.

Usage: storage_faults.py full-disk|deleted UWBFUSE_BIN REPO_ROOT
"""
import os
import subprocess
import sys
import tempfile
import time

from serve_helper import Serve, check, failures, poll

MODE, BIN, ROOT = sys.argv[1], sys.argv[2], sys.argv[3]


def start(db, speed, what):
    """A serve on `db`, or None (the failure checked and its output printed)."""
    try:
        s = Serve(BIN, ROOT, speed=speed, db=db)
    except RuntimeError as e:
        check(False, f"{what}: {e}")
        return None
    check(True, what)
    return s


def health_until(s, pred, seconds=20):
    return poll(lambda: s.get_json("/api/v1/health")[1], pred, seconds)


def main():
    mnt = tempfile.mkdtemp(prefix="uwbfuse-full-")
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=6m", "tmpfs", mnt], capture_output=True).returncode != 0:
        print(f"SKIP: cannot mount a tmpfs at {mnt} (needs root with CAP_SYS_ADMIN)")
        os.rmdir(mnt)
        return 77
    try:
        return run(mnt)
    finally:
        subprocess.run(["umount", "-l", mnt])
        os.rmdir(mnt)


def run(mnt):
    db = os.path.join(mnt, "full.db")
    filler = os.path.join(mnt, "filler")
    with open(filler, "wb") as f:
        f.write(b"\0" * (4608 * 1024))  # 4.5 MB of the 6

    # 1. The disk fills while the simulated run (172 s at 20x: 8.6 s) goes on; the run ends on it.
    s = start(db, 20, "serve starts on the nearly full disk")
    if s is None:
        return 1
    h = health_until(s, lambda h: h.get("storage", {}).get("state") == "full", 30)
    check(h.get("storage", {}).get("state") == "full", "the disk fills while serving: storage state full")
    check(h.get("status") == "degraded" and h.get("reason", "").startswith("storage full: "),
          "health degraded, its reason the storage alarm")
    check(s.wait_for("simulated run 1 finished", 30) is not None, "the simulated run ends")
    time.sleep(1.0)
    check(s.p.poll() is None, "the server survives the run's end on the full disk (it aborted before)")
    status, page = s.get_json("/api/v1/fixes?limit=10")
    check(status == 200 and len(page.get("fixes", [])) == 10, "history still answers while full")
    # The run's end is stored, or (when SQLite found no room for it) held in memory: never lost
    # silently. Which one depends on where the write-ahead log stood when the disk filled.
    status, h = s.get_json("/api/v1/health")
    pending = h["storage"]["pending_run_writes"]
    status, runs = s.get_json("/api/v1/runs")
    run1 = [r for r in runs.get("runs", []) if r["id"] == 1]
    ended = bool(run1) and run1[0].get("stopped_ts") is not None
    check(pending == 1 or ended, f"the run's end is stored ({ended}) or held (pending_run_writes {pending})")
    stored_before = h["storage"]["written_fixes"]
    code = s.close()
    check(code == 0, f"SIGTERM on the full disk exits 0 (got {code})")
    summary = [l for l in s.lines if l.startswith("stopped: ")]
    check(len(summary) == 1, "the summary is printed")
    if summary:
        check(f"stopped: {stored_before} fixes" in summary[0], f"the summary counts only stored fixes: {summary[0]}")
        check("rows not stored (" in summary[0], "the summary says how many rows the full disk cost")
        check(("could not be stored" in summary[0]) == (pending == 1), "and whether the run's end is missing")

    # 2. Restart on the still-full disk: it starts, serves what is stored, degraded.
    s = start(db, 20, "serve restarts on the still-full disk (it refused before: 'in: COMMIT')")
    if s is None:
        return 1
    status, runs = s.get_json("/api/v1/runs")
    check(status == 200 and any(r["id"] == 1 for r in runs.get("runs", [])), "the stored run 1 is listed")
    status, page = s.get_json("/api/v1/fixes?run=1&limit=5")
    check(status == 200 and len(page.get("fixes", [])) == 5, "run 1's fixes are served")
    h = health_until(s, lambda h: h.get("status") == "degraded", 10)
    check(h.get("status") == "degraded", "health degraded on the full disk")
    reasons = " | ".join(h.get("reasons", []))
    check("could not be stored" in reasons or "storage" in reasons, f"with a reason: {reasons[:200]}")

    # 3. Space returns: writing resumes by itself, the run held in memory is stored with it.
    os.remove(filler)
    h = health_until(s, lambda h: h.get("storage", {}).get("state") == "ok"
                     and h["storage"].get("pending_run_writes") == 0, 30)
    check(h.get("storage", {}).get("state") == "ok", "writing resumes when space returns")
    check(h.get("storage", {}).get("pending_run_writes") == 0, "the held run start is written")
    status, runs = s.get_json("/api/v1/runs")
    ids = [r["id"] for r in runs.get("runs", [])]
    check(2 in ids, f"run 2 is stored (runs {ids})")
    code = s.close()
    check(code == 0, f"SIGTERM exits 0 (got {code})")
    print(f"{len(failures)} failures")
    return 1 if failures else 0


def deleted():
    tmp = tempfile.mkdtemp(prefix="uwbfuse-gone-")
    db = os.path.join(tmp, "gone.db")
    s = start(db, 2, "serve starts")
    if s is None:
        return 1
    h = health_until(s, lambda h: h.get("storage", {}).get("written_fixes", 0) > 0, 20)
    check(h.get("status") == "ok", "healthy while the file is there")
    for suffix in ("", "-wal", "-shm"):
        os.remove(db + suffix)
    deleted_at = time.time()
    h = health_until(s, lambda h: h.get("storage", {}).get("state") == "gone", 10)
    check(h.get("storage", {}).get("state") == "gone", "the deleted file is noticed: storage state gone")
    check(time.time() - deleted_at < 10, "within seconds (checked every second)")
    check(h.get("status") == "degraded" and "was deleted while serving" in h.get("reason", ""),
          f"health degraded, saying so: {h.get('reason', '')[:160]}")
    h = health_until(s, lambda h: h.get("storage", {}).get("dropped_while_gone", 0) > 0, 10)
    check(h["storage"]["dropped_while_gone"] > 0, "new rows are dropped and counted, not written into the deleted file")
    code = s.close()
    check(code == 0, f"SIGTERM exits 0 (got {code})")
    summary = [l for l in s.lines if l.startswith("stopped: ")]
    check(len(summary) == 1 and summary[0].startswith("stopped: nothing stored: the database file"),
          f"the summary does not call the rows stored: {summary}")
    check(not os.path.exists(db), "nothing pretends to be the database")
    subprocess.run(["rm", "-rf", tmp])
    print(f"{len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main() if MODE == "full-disk" else deleted())
