#!/usr/bin/env python3
"""The accuracy benchmark in one command: the paper scenario over seeds, and the Hanyang recording.

Usage: accuracy.py [--bin build/server/cli/uwbfuse] [--seeds 1-5] [--no-paper] [--no-hanyang]
                   [--no-sites] [--work DIR] [--markdown]

(1) The reference experiment (uwbfuse simulate --scenario paper) for each seed, replayed with each
    estimator variant, scored over the stops (../shared/tools/score-fixes.py --stops, 2D): mean,
    max, RMSE and CEP95 (the 95th percentile) in cm, as the mean over the seeds and the worst seed,
    beside the paper's 14.82 / 26.40 cm (UWB only) and 10.33 / 13.68 cm (EKF). "Known setup" is
    what the table's operator knows (docs/fusion.md, "The reference experiment").
(2) The Hanyang dynamic recording (tools/hanyang-to-jsonl.py), replayed without IMU, scored over
    every fix in the truth span (--dims 2): 2D RMSE in m beside the dataset authors' LS 1.038 m and
    ESKF 1.116 m, and how many fixes each of them is scored on.
(3) The 3D site recordings (../shared/datasets/synthetic-3d), replayed with the defaults, with and
    without the IMU: 2D and 3D RMSE in m over every fix.
Progress goes to stderr; the tables to stdout. Standard library only."""
import argparse, csv, json, os, subprocess, sys, tempfile, time

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.path.normpath(os.path.join(HERE, "..", "..", "shared"))
SCORER = os.path.join(SHARED, "tools", "score-fixes.py")
HANYANG = os.path.join(SHARED, "datasets", "hanyang-outdoor", "Dynamic_measurements", "LOS", "Trajectory_A", "Case_1")

# The reference table's known setup: the tag at the anchors' height, the kit's anchors calibrated.
KNOWN = ["--tag-height", "0.3", "--anchor-bias-sigma", "0.01"]
# (row name, source column of the fixes CSV, replay options).
VARIANTS = [
    ("UWB-only (per-cycle fix)", "uwb", KNOWN),
    ("fused, known setup", "fused", KNOWN),
    ("known setup, no ZUPT", "fused", KNOWN + ["--zupt", "off"]),
    ("known setup, no offset state", "fused", KNOWN + ["--range-offset", "off"]),
    ("known setup, no per-anchor biases", "fused", KNOWN + ["--anchor-bias", "off"]),
    ("known setup, range-only (no IMU)", "fused", KNOWN + ["--imu", "off"]),
    ("fused, defaults (height unknown)", "fused", []),
]
PAPER = {"UWB-only (per-cycle fix)": "14.82 / 26.40 (LS)", "fused, known setup": "10.33 / 13.68 (EKF)"}
SITES = os.path.join(SHARED, "datasets", "synthetic-3d")
AUTHORS = [("authors' LS (LS.csv)", "LS.csv", 1.038), ("authors' ESKF (ESKF.csv, with IMU)", "ESKF.csv", 1.116)]


def progress(msg):
    print(f"accuracy: {msg}", file=sys.stderr, flush=True)


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


def score(truth, fixes, stops):
    cmd = [sys.executable, SCORER, "--truth", truth, "--dims", "2"] + (["--stops"] if stops else []) + [fixes]
    rc, out = run(cmd)
    if rc != 0:
        sys.exit(f"accuracy: the scorer failed on {fixes}:\n{out}")
    return json.loads(out)


def parse_seeds(text):
    if "-" in text:
        lo, hi = text.split("-", 1)
        return list(range(int(lo), int(hi) + 1))
    return [int(s) for s in text.split(",")]


def paper_table(binary, seeds, work, markdown):
    results = {name: [] for name, _, _ in VARIANTS}  # name -> per-seed score dicts (or a reason)
    replays = {}  # options tuple -> fixes path, per seed (the uwb row shares the default replay)
    steps = len(seeds) * len({tuple(o) for _, _, o in VARIANTS})
    done = 0
    t0 = time.time()
    for seed in seeds:
        rec = os.path.join(work, f"paper{seed}.jsonl")
        rc, out = run([binary, "simulate", "--scenario", "paper", "--seed", str(seed), "--out", rec])
        if rc != 0:
            sys.exit(f"accuracy: simulate --seed {seed} failed:\n{out}")
        for name, src, opts in VARIANTS:
            key = (seed, tuple(opts))
            if key not in replays:
                fixes = os.path.join(work, f"paper{seed}-{len(replays)}.csv")
                rc, out = run([binary, "replay", "--in", rec, "--out", fixes] + list(key[1]))
                done += 1
                progress(f"paper seed {seed}: {name} ({done}/{steps} replays, {time.time() - t0:.0f} s)")
                if rc != 0:
                    unknown = [o for o in key[1] if o.startswith("--") and f"unknown option {o}" in out]
                    replays[key] = f"n/a (replay lacks {unknown[0]})" if unknown \
                        else "failed: " + out.strip().splitlines()[-1]
                else:
                    replays[key] = score(rec, fixes, stops=True)
            r = replays[key]
            results[name].append(r if isinstance(r, str) else r.get(src, {"n": 0}))

    header = ["estimator", "mean cm", "max cm", "RMSE cm", "CEP95 cm", "worst-seed mean / max / RMSE / CEP95 cm",
              "fixes/seed", "paper mean / max cm"]
    rows, notes = [], []
    for name, _, _ in VARIANTS:
        rs = results[name]
        bad = next((r for r in rs if isinstance(r, str)), None)
        if bad and bad.startswith("n/a"):
            notes.append(f"{name}: left out, {bad[5:-1]} (this build has no such switch)")
            continue
        if bad or not all(r.get("n") for r in rs):
            rows.append([name, bad or "no fixes", "", "", "", "", "", PAPER.get(name, "")])
            continue
        avg = lambda k: sum(r[k] for r in rs) / len(rs) * 100
        worst = max(rs, key=lambda r: r["rmse"])
        rows.append([name, f"{avg('mean'):.2f}", f"{avg('max'):.2f}", f"{avg('rmse'):.2f}", f"{avg('p95'):.2f}",
                     f"{worst['mean']*100:.2f} / {worst['max']*100:.2f} / {worst['rmse']*100:.2f} / {worst['p95']*100:.2f}",
                     f"{sum(r['n'] for r in rs) // len(rs)}", PAPER.get(name, "")])
    print(f"Paper scenario, seeds {seeds[0]}-{seeds[-1]}, over the stops (2D error; mean over the seeds; worst seed by RMSE)")
    emit(header, rows, markdown)
    for n in notes:
        print(n)
    if notes:
        print()


def hanyang_table(binary, work, markdown):
    rec = os.path.join(work, "hanyang.jsonl")
    progress("Hanyang: converting Case_1")
    rc, out = run([sys.executable, os.path.join(HERE, "hanyang-to-jsonl.py"), HANYANG, rec, "--authors-out", work])
    if rc != 0:
        sys.exit(f"accuracy: hanyang-to-jsonl.py failed:\n{out}")
    fixes = os.path.join(work, "hanyang.csv")
    progress("Hanyang: replaying (range-only, no IMU in the recording)")
    rc, out = run([binary, "replay", "--in", rec, "--out", fixes])
    if rc != 0:
        sys.exit(f"accuracy: replay of the Hanyang recording failed:\n{out}")
    s = score(rec, fixes, stops=False)
    header = ["estimator", "2D RMSE m", "mean m", "max m", "p95 m", "fixes scored", "target / published"]
    rows = [["uwbfuse range-only track (fused)", f"{s['fused']['rmse']:.3f}", f"{s['fused']['mean']:.3f}",
             f"{s['fused']['max']:.3f}", f"{s['fused']['p95']:.3f}", str(s["fused"]["n"]), "<= 0.5"],
            ["uwbfuse per-cycle LS (uwb)", f"{s['uwb']['rmse']:.3f}", f"{s['uwb']['mean']:.3f}",
             f"{s['uwb']['max']:.3f}", f"{s['uwb']['p95']:.3f}", str(s["uwb"]["n"]), ""]]
    for label, name, published in AUTHORS:
        a = next(iter(score(rec, os.path.join(work, name), stops=False).values()))
        rows.append([label, f"{a['rmse']:.3f}", f"{a['mean']:.3f}", f"{a['max']:.3f}", f"{a['p95']:.3f}",
                     str(a["n"]), f"{published:.3f} (RMSD_results.txt)"])
    print("Hanyang Trajectory_A Case_1 (LOS, 4 anchors, RTK-GNSS truth), every fix in the truth span, 2D")
    emit(header, rows, markdown)


def sites_table(binary, work, markdown):
    header = ["recording", "IMU", "fused 2D RMSE m", "fused 3D RMSE m", "UWB-only 2D RMSE m", "fixes"]
    rows = []
    for name in sorted(f[:-6] for f in os.listdir(SITES) if f.endswith(".jsonl")):
        rec = os.path.join(SITES, name + ".jsonl")
        for imu in ("on", "off"):
            fixes = os.path.join(work, f"{name}-imu-{imu}.csv")
            progress(f"sites: {name}, IMU {imu}")
            rc, out = run([binary, "replay", "--in", rec, "--out", fixes, "--imu", imu])
            if rc != 0:
                sys.exit(f"accuracy: replay of {rec} failed:\n{out}")
            s2, s3 = (json.loads(run([sys.executable, SCORER, "--truth", rec, "--dims", d, fixes])[1]) for d in ("2", "3"))
            rows.append([name, imu, f"{s2['fused']['rmse']:.3f}", f"{s3['fused']['rmse']:.3f}",
                         f"{s2['uwb']['rmse']:.3f}", str(s2["fused"]["n"])])
    print("3D sites (synthetic-3d, an independent model), the defaults, every fix")
    emit(header, rows, markdown)


def emit(header, rows, markdown):
    if markdown:
        print("| " + " | ".join(header) + " |")
        print("|" + " --- |" * len(header))
        for r in rows:
            print("| " + " | ".join(r) + " |")
    else:
        widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
        for r in [header] + rows:
            print("  ".join(str(x).ljust(w) for x, w in zip(r, widths)).rstrip())
    print()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default=os.path.join(HERE, "..", "build", "server", "cli", "uwbfuse"),
                    help="the uwbfuse binary (default: build/server/cli/uwbfuse)")
    ap.add_argument("--seeds", default="1-5", help="paper scenario seeds, e.g. 1-5 or 1,3")
    ap.add_argument("--no-paper", action="store_true")
    ap.add_argument("--no-hanyang", action="store_true")
    ap.add_argument("--no-sites", action="store_true")
    ap.add_argument("--work", help="keep the recordings and fixes in DIR (default: a temporary folder)")
    ap.add_argument("--markdown", action="store_true", help="print Markdown tables")
    a = ap.parse_args()
    if not os.path.isfile(a.bin):
        sys.exit(f"accuracy: no uwbfuse binary at {a.bin}: build it (cmake --build build --target uwbfuse) or pass --bin")
    if not os.path.isfile(SCORER):
        sys.exit(f"accuracy: the scorer is missing: expected {SCORER} (the shared/ folder beside the checkout)")
    with tempfile.TemporaryDirectory() as tmp:
        work = a.work or tmp
        os.makedirs(work, exist_ok=True)
        if not a.no_paper:
            paper_table(a.bin, parse_seeds(a.seeds), work, a.markdown)
        if not a.no_hanyang:
            if not os.path.isdir(HANYANG):
                print(f"Hanyang: skipped, {HANYANG} is absent")
            else:
                hanyang_table(a.bin, work, a.markdown)
        if not a.no_sites:
            if not os.path.isdir(SITES):
                print(f"sites: skipped, {SITES} is absent")
            else:
                sites_table(a.bin, work, a.markdown)


if __name__ == "__main__":
    main()
