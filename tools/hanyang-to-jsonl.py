#!/usr/bin/env python3
"""Convert a Hanyang outdoor UWB dynamic recording (one Case_N folder) to a uwbfuse JSONL recording.

Usage: hanyang-to-jsonl.py CASE_DIR OUT.jsonl [--tag T0] [--range-delay 0.2] [--authors-out DIR]

CASE_DIR holds one CSV per anchor (A3.csv A5.csv A9.csv A12.csv: columns %time, field.stamp,
field.id, field.x/y/z, field.distanceFromTag, field.rssi, field.rssi_fp) and trajectory.csv (the
RTK-GNSS reference: timestamp, x, y, z). Output (docs/recording-format.md): the anchor lines, then
every range and truth line merged in time order, one clock in seconds since the first sample.
Each range line carries the firmware's receive powers as `rssi` (field.rssi) and `fp_rssi`
(field.rssi_fp), dBm; a value that is not a finite number is left out of its line (reported).

Time: each range gets its own `field.stamp` (the driver's header stamp, ns); `%time` (the ROS
receive time) is at most 3 ms later and gives the same alignment. The RTK `timestamp` is on the
same unix clock, but the UWB stamps are late: the ranges fit the RTK track best 0.18 to 0.20 s
before their stamps (median absolute range residual 0.069 m there, 0.114 m at 0), so by default
each range is put --range-delay 0.2 s earlier (docs/recording-format.md, "Hanyang recordings";
--range-delay 0 keeps the stamps as recorded). Truth z is the RTK height relative to the start, not the tag
height: score this recording in 2D (score-fixes.py --dims 2).
--authors-out DIR also writes the dataset authors' estimates (LS.csv, ESKF.csv) as fixes CSVs
(t,source,x,y,z; source "ls" / "eskf") on the recording's clock, to score them the same way.
Standard library only."""
import argparse, csv, json, math, os, sys

RANGE_COLUMNS = ("field.stamp", "field.id", "field.x", "field.y", "field.z", "field.distanceFromTag")
# The DW1000 receive powers (dBm) and their recording fields: total received, first path. Optional
# per line: a range is kept without them.
POWER_COLUMNS = (("field.rssi", "rssi"), ("field.rssi_fp", "fp_rssi"))
TRUTH_COLUMNS = ("timestamp", "x", "y", "z")


def fail(msg):
    sys.exit("hanyang-to-jsonl: " + msg)


def finite_or_none(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None  # JSON has no NaN or infinity


def read_csv(path, required, optional=()):
    """Rows of `required` columns as floats (a row with a non-number is skipped) and of `optional`
    columns as a float or None (the row is kept). Every column must be in the header."""
    if not os.path.isfile(path):
        fail(f"{path} is missing: pass the Case_N folder of the Hanyang dynamic recording")
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in required + optional if c not in (reader.fieldnames or [])]
        if missing:
            fail(f"{path} lacks column(s) {', '.join(missing)} (has: {', '.join(reader.fieldnames or [])})")
        rows = []
        for n, r in enumerate(reader, start=2):
            try:
                row = {c: float(r[c]) for c in required}
            except (TypeError, ValueError):
                print(f"hanyang-to-jsonl: {path} line {n}: not a number, line skipped", file=sys.stderr)
                continue
            for c in optional:
                row[c] = finite_or_none(r[c])
                if row[c] is None:
                    print(f"hanyang-to-jsonl: {path} line {n}: {c} is not a number, left out", file=sys.stderr)
            rows.append(row)
        return rows


def anchor_files(case_dir):
    names = sorted(f for f in os.listdir(case_dir) if f.startswith("A") and f.endswith(".csv"))
    if not names:
        fail(f"no anchor files (A*.csv) in {case_dir}")
    return names


def write_authors(case_dir, out_dir, t0_ns):
    os.makedirs(out_dir, exist_ok=True)
    for name in ("LS", "ESKF"):
        rows = read_csv(os.path.join(case_dir, name + ".csv"), TRUTH_COLUMNS)
        with open(os.path.join(out_dir, name + ".csv"), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["t", "source", "x", "y", "z"])
            for r in rows:
                w.writerow([round((r["timestamp"] - t0_ns) * 1e-9, 6), name.lower(), r["x"], r["y"], r["z"]])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("case_dir")
    ap.add_argument("out")
    ap.add_argument("--tag", default="T0", help="tag id to write (default T0)")
    ap.add_argument("--range-delay", type=float, default=0.2, metavar="S",
                    help="seconds the UWB stamps lag the RTK clock; ranges are moved this much earlier (default 0.2)")
    ap.add_argument("--authors-out", metavar="DIR", help="write the authors' LS/ESKF estimates here as fixes CSVs")
    a = ap.parse_args()
    if not os.path.isdir(a.case_dir):
        fail(f"{a.case_dir} is not a folder: pass .../Dynamic_measurements/LOS/Trajectory_A/Case_1")

    anchors, events = {}, []  # events: (t_ns, kind order, json object)
    skipped = powers_left_out = 0
    for name in anchor_files(a.case_dir):
        for r in read_csv(os.path.join(a.case_dir, name), RANGE_COLUMNS, tuple(c for c, _ in POWER_COLUMNS)):
            aid = "A%d" % int(r["field.id"])
            pos = (r["field.x"], r["field.y"], r["field.z"])
            if anchors.setdefault(aid, pos) != pos:
                fail(f"{name}: anchor {aid} moves ({anchors[aid]} then {pos}); a fixed anchor set is expected")
            d = r["field.distanceFromTag"]
            if not d > 0.0:
                skipped += 1
                continue
            obj = {"type": "range", "tag": a.tag, "anchor": aid, "d": d}
            for column, key in POWER_COLUMNS:
                if r[column] is None:
                    powers_left_out += 1
                else:
                    obj[key] = r[column]
            events.append((r["field.stamp"] - a.range_delay * 1e9, 1, obj))
    for r in read_csv(os.path.join(a.case_dir, "trajectory.csv"), TRUTH_COLUMNS):
        events.append((r["timestamp"], 0, {"type": "truth", "tag": a.tag, "x": r["x"], "y": r["y"], "z": r["z"]}))
    if not any(e[1] == 0 for e in events):
        fail("trajectory.csv has no rows")
    events.sort(key=lambda e: (e[0], e[1]))
    t0 = events[0][0]
    with open(a.out, "w") as out:
        for aid, (x, y, z) in sorted(anchors.items()):
            out.write(json.dumps({"type": "anchor", "id": aid, "x": x, "y": y, "z": z}) + "\n")
        for t_ns, _, obj in events:
            obj["t"] = round((t_ns - t0) * 1e-9, 6)  # us resolution: the stamps are ns floats
            out.write(json.dumps(obj, separators=(",", ":")) + "\n")
    if a.authors_out:
        write_authors(a.case_dir, a.authors_out, t0)  # as stamped: the authors' own clock
    n_range = sum(1 for e in events if e[1] == 1)
    print(f"hanyang-to-jsonl: {len(anchors)} anchors, {n_range} ranges, {len(events) - n_range} truth rows, "
          f"{skipped} non-positive ranges skipped, "
          + (f"{powers_left_out} non-numeric powers left out, " if powers_left_out else "")
          + f"ranges moved {a.range_delay} s earlier, "
          f"t0 = {t0 * 1e-9:.3f} s unix -> {a.out}")


main()
