#!/usr/bin/env python3
"""Python's csv module reading the CSV export of a real `serve`.

The simulator's run is left to end (every fix stored, the run stopped), then each selection
(the run; the run's fused fixes; a time window of it) is downloaded from /api/v1/fixes.csv and
parsed with csv.DictReader, and compared with the same selection read from the paged JSON
/api/v1/fixes (small pages, following next_cursor): the header is the one docs/api.md documents
and holds exactly the JSON FIX's fields; row counts and ids match in order; every number parses
and equals the JSON value (the export writes shortest round-trip decimals), empty cells are the
JSON nulls, text cells are equal. RFC 4180 details: CRLF line ends, the documented Content-Type.

Usage: fixes_csv_python.py UWBFUSE_BIN REPO_ROOT
"""
import csv
import datetime
import io
import json
import os
import re
import sys
import urllib.parse

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from serve_helper import Serve, check, failures, poll  # noqa: E402

BIN, ROOT = sys.argv[1], sys.argv[2]
PAGE = 500  # JSON page size: small, so a run's fixes take several pages
INTEGER = {"id", "run", "ts", "ref_point"}
TEXT = {"tag", "source", "quality"}


def documented_header():
    """The header row docs/api.md gives for GET /api/v1/fixes.csv."""
    doc = open(os.path.join(ROOT, "docs", "api.md"), encoding="utf-8").read()
    section = doc[doc.index("## GET /api/v1/fixes.csv"):]
    return re.search(r"header\s+row:\s+`([a-z_,]+)`", section).group(1).split(",")


def csv_export(s, params):
    status, headers, body = s.get("/api/v1/fixes.csv?" + urllib.parse.urlencode(params))
    if status != 200:
        raise RuntimeError(f"GET /api/v1/fixes.csv {params}: {status} {body[:200]!r}")
    # As a user would read a download: text with newline="" so the csv module sees the CRLFs.
    reader = csv.DictReader(io.TextIOWrapper(io.BytesIO(body), encoding="utf-8", newline=""))
    rows = list(reader)
    return headers.get("Content-Type", ""), body, reader.fieldnames, rows


def cell_matches(col, cell, value):
    """The CSV cell against the JSON value; (ok, why)."""
    if value is None:
        return cell == "", "null in JSON, so an empty cell"
    if col in TEXT:
        return cell == value, "text"
    if col in INTEGER:
        try:
            return int(cell) == value and isinstance(value, int), "an integer"
        except ValueError:
            return False, "not an integer"
    try:
        return float(cell) == float(value), "a number equal to the JSON one"
    except ValueError:
        return False, "not a number"


def compare(name, s, params, header):
    print(f"-- {name}: {params}")
    fixes, pages = s.fixes_pages(params, PAGE)
    ctype, body, fieldnames, rows = csv_export(s, params)
    check(ctype == "text/csv; charset=utf-8", f"Content-Type {ctype!r}")
    check(fieldnames == header, f"the CSV header is the documented one ({','.join(fieldnames or [])})")
    lines = body.split(b"\n")
    check(lines[-1] == b"" and all(l.endswith(b"\r") for l in lines[:-1]), f"all {len(lines) - 1} lines end in CRLF")
    check(len(fixes) > 0, f"JSON: {len(fixes)} fixes in {pages} pages of {PAGE}")
    check(len({f['id'] for f in fixes}) == len(fixes), "JSON paging gives each fix once")
    check(len(rows) == len(fixes), f"CSV rows {len(rows)} = JSON fixes {len(fixes)}")
    if fixes:
        keys = set(fixes[0])
        check(keys == set(header), f"the CSV columns are exactly the JSON FIX fields (JSON only: {sorted(keys - set(header))}, "
              f"CSV only: {sorted(set(header) - keys)})")
    bad = []
    for row, fix in zip(rows, fixes):
        if None in row or len(row) != len(header):
            bad.append(f"id {fix['id']}: row has {len(row)} cells")
            continue
        for col in header:
            ok, why = cell_matches(col, row[col], fix.get(col))
            if not ok:
                bad.append(f"id {fix['id']} {col}: CSV {row[col]!r}, JSON {fix.get(col)!r} (expected {why})")
    check(not bad, f"every cell of {len(rows)} rows matches the JSON fix" + "".join("\n     " + b for b in bad[:10]))
    ids_csv = [int(r["id"]) for r in rows if r["id"].isdigit()]
    check(ids_csv == [f["id"] for f in fixes], "ids match in order (oldest first)")
    return fixes, pages


def main():
    header = documented_header()
    # Speed 40: the simulated run (172 s) ends after about 4.3 s.
    with Serve(BIN, ROOT, speed=40) as s:
        if not check(s.wait_for("simulated run 1 finished", 30) is not None, "the simulated run ends"):
            print(s.output())
            return 1
        # Everything the run made is committed before comparing: the write queue drained, the
        # stored count no longer changing.
        def stored():
            _, h = s.get_json("/api/v1/health")
            return h["storage"]["queue_depth"], h["storage"]["written_fixes"]
        last = [None]
        def settled(v):
            ok = v[0] == 0 and v == last[0]
            last[0] = v
            return ok
        depth, written = poll(stored, settled, 20, interval=0.3)
        check(depth == 0 and written > 0, f"the store is drained: {written} fixes written")
        status, run = s.get_json("/api/v1/runs/1")
        check(status == 200 and run.get("stopped_ts") is not None, f"run 1 is stopped (stopped_ts {run.get('stopped_ts')})")

        everything, pages = compare("the run", s, {"run": 1}, header)
        check(pages > 1, f"the run's JSON took several pages ({pages})")
        check(len(everything) == written, f"the run holds every stored fix ({len(everything)} of {written})")
        fused, _ = compare("fused fixes", s, {"run": 1, "source": "fused"}, header)
        check(0 < len(fused) < len(everything) and all(f["source"] == "fused" for f in fused),
              f"source=fused narrows it: {len(fused)} of {len(everything)}")
        check([f["id"] for f in fused] == [f["id"] for f in everything if f["source"] == "fused"],
              "the fused selection is the run's fused fixes")
        # A window of the middle third, in ISO 8601 with milliseconds (inclusive bounds).
        ts = sorted(f["ts"] for f in everything)
        lo, hi = ts[len(ts) // 3], ts[2 * len(ts) // 3]
        def iso(ms):
            t = datetime.datetime.fromtimestamp(ms / 1000, datetime.timezone.utc)
            return t.isoformat(timespec="milliseconds").replace("+00:00", "Z")
        window, _ = compare("a time window", s, {"run": 1, "from": iso(lo), "to": iso(hi)}, header)
        want = [f["id"] for f in everything if lo <= f["ts"] <= hi]
        check([f["id"] for f in window] == want and 0 < len(want) < len(everything),
              f"from/to select the fixes with ts in [{lo}, {hi}]: {len(window)}")
    print(f"{len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
