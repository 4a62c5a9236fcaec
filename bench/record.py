#!/usr/bin/env python3
"""Collect the criterion results of the last `cargo bench` run and record
them with the commit and the machine.

Reads target/criterion/*/*/new/{benchmark,estimates}.json (criterion 0.8)
and target/bench-meta/*.json (particles and bond visits written by the
benches), and
  - prints a table (median time, particle updates/s, bond visits/s),
  - with --record, appends one row per benchmark to reports/bench/history.csv
    and rewrites reports/bench/latest.json.

Rates use the median of criterion's per-iteration time: one iteration is one
force evaluation (or one ADR step, or one full solve) over all particles.

Usage: bench/record.py [--record] [--label TEXT] [--commit SHA] [--only PREFIX]
"""
import argparse
import csv
import datetime
import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
TARGET = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
HISTORY = ROOT / "reports" / "bench" / "history.csv"
LATEST = ROOT / "reports" / "bench" / "latest.json"
FIELDS = [
    "date_utc", "commit", "dirty", "cpu", "cores", "load_1min", "label",
    "bench", "particles", "bond_visits", "median_s", "mean_s", "stddev_s",
    "particle_updates_per_s", "bond_visits_per_s",
]


def machine():
    cpu, cores = "?", os.cpu_count()
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        for line in out.splitlines():
            if line.startswith("Model name:"):
                cpu = line.split(":", 1)[1].strip()
    except OSError:
        pass
    load = os.getloadavg()[0]
    return cpu, cores, load


def commit():
    def git(*a):
        return subprocess.run(["git", "-C", str(ROOT), *a], capture_output=True, text=True).stdout.strip()
    return git("rev-parse", "--short=12", "HEAD"), bool(git("status", "--porcelain", "--untracked-files=no"))


def collect():
    """One dict per benchmark of the last run."""
    meta = {}
    for p in (TARGET / "bench-meta").glob("*.json"):
        m = json.loads(p.read_text())
        meta[f"{m['group']}/{m['id']}"] = m
    rows = []
    for bj in sorted((TARGET / "criterion").glob("**/new/benchmark.json")):
        b = json.loads(bj.read_text())
        est = json.loads((bj.parent / "estimates.json").read_text())
        name = b["full_id"]
        elements = (b.get("throughput") or {}).get("Elements")
        m = meta.get(name, {})
        particles = m.get("particles", elements)
        visits = m.get("bond_visits")
        med = est["median"]["point_estimate"] * 1e-9
        rows.append({
            "bench": name,
            "particles": particles,
            "bond_visits": visits,
            "median_s": med,
            "mean_s": est["mean"]["point_estimate"] * 1e-9,
            "stddev_s": est["std_dev"]["point_estimate"] * 1e-9,
            "particle_updates_per_s": particles / med if particles else None,
            "bond_visits_per_s": visits / med if visits else None,
        })
    return rows


def fmt(x):
    if x is None:
        return "-"
    return f"{x:.4g}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--record", action="store_true", help="append to reports/bench/history.csv")
    ap.add_argument("--label", default="", help="free text stored with the rows (e.g. 'quiet machine')")
    ap.add_argument("--commit", default=None,
                    help="commit the benchmark binaries were built from, when not HEAD (recorded as not dirty)")
    ap.add_argument("--only", default=None, help="record only benchmarks whose name starts with this")
    args = ap.parse_args()
    rows = collect()
    if args.only:
        rows = [r for r in rows if r["bench"].startswith(args.only)]
    if not rows:
        sys.exit(f"no criterion results under {TARGET / 'criterion'}: run `cargo bench` first")
    cpu, cores, load = machine()
    sha, dirty = commit()
    if args.commit:
        sha, dirty = args.commit, False
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    print(f"commit {sha}{' (dirty)' if dirty else ''}, {cpu}, {cores} cores, load {load:.2f}")
    print(f"{'bench':40s} {'median [s]':>11s} {'particles/s':>12s} {'bonds/s':>12s}")
    for r in rows:
        print(f"{r['bench']:40s} {fmt(r['median_s']):>11s} {fmt(r['particle_updates_per_s']):>12s} {fmt(r['bond_visits_per_s']):>12s}")
    if args.record:
        HISTORY.parent.mkdir(parents=True, exist_ok=True)
        new = not HISTORY.exists()
        with HISTORY.open("a", newline="") as f:
            w = csv.DictWriter(f, FIELDS)
            if new:
                w.writeheader()
            for r in rows:
                w.writerow({"date_utc": date, "commit": sha, "dirty": dirty, "cpu": cpu, "cores": cores,
                            "load_1min": f"{load:.2f}", "label": args.label, **r})
        tmp = LATEST.with_suffix(".json.tmp")
        tmp.write_text(json.dumps({"date_utc": date, "commit": sha, "dirty": dirty, "cpu": cpu,
                                   "cores": cores, "load_1min": load, "label": args.label,
                                   "results": rows}, indent=1) + "\n")
        tmp.replace(LATEST)
        print(f"recorded {len(rows)} rows in {HISTORY.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
