#!/usr/bin/env python3
"""Summarise a run of bench/side_by_side.sh: old and new
kernels measured alternately in one run.

Reads the runs list (target/side-by-side/runs.jsonl) and each run's
criterion results (its own CRITERION_HOME), writes
reports/bench/side_by_side.json (every number, with commit, machine and
load) and reports/bench/side_by_side.md (the tables), and prints the
tables.

Rates: particle updates per second of the median iteration (per CPU-second
for groups named *_cpu, i.e. NLBM_BENCH_CLOCK=cpu). Attainable rates follow
bench/report.py's roofline: min(multiply-add peak / flops, triad / bytes),
per thread, from reports/bench/probe.json, with the flops and bytes per
update counted for each kernel in reports/bench/notes.md.

Usage: bench/side_by_side.py RUNS --base SHA
"""
import argparse
import datetime
import json
import os
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT_JSON = ROOT / "reports" / "bench" / "side_by_side.json"
OUT_MD = ROOT / "reports" / "bench" / "side_by_side.md"
PROBE = ROOT / "target" / "side-by-side" / "probe.json"

# flops and bytes per particle update (all bonds intact), counted from the
# code: reports/bench/notes.md "Work per particle update"
WORK = {
    "base": {3: (555, 340), 2: (188, 188)},
    "new": {3: (342, 340), 2: (119, 188)},
}


def criterion_results(home):
    rows = {}
    for bj in pathlib.Path(home).glob("**/new/benchmark.json"):
        b = json.loads(bj.read_text())
        est = json.loads((bj.parent / "estimates.json").read_text())
        elements = (b.get("throughput") or {}).get("Elements")
        med = est["median"]["point_estimate"] * 1e-9
        lo = est["median"]["confidence_interval"]["lower_bound"] * 1e-9
        hi = est["median"]["confidence_interval"]["upper_bound"] * 1e-9
        rows[b["full_id"]] = {"median_s": med, "median_ci_s": [lo, hi], "elements": elements,
                              "rate": elements / med if elements else None}
    return rows


def machine():
    out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    for line in out.splitlines():
        if line.startswith("Model name:"):
            return line.split(":", 1)[1].strip()
    return "?"


def git(*a):
    return subprocess.run(["git", "-C", str(ROOT), *a], capture_output=True, text=True).stdout.strip()


def fmt(x, d=3):
    return "-" if x is None else f"{x:.{d}g}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("runs")
    ap.add_argument("--base", required=True)
    args = ap.parse_args()
    # one JSON object per run (some span several lines: summary.json is
    # pretty-printed)
    text, runs, dec, pos = open(args.runs).read(), [], json.JSONDecoder(), 0
    while True:
        while pos < len(text) and text[pos].isspace():
            pos += 1
        if pos >= len(text):
            break
        obj, pos = dec.raw_decode(text, pos)
        runs.append(obj)
    crit = {}
    loads = {}
    for r in runs:
        if "home" in r:
            # a home holds every group its side ran so far: take this run's
            for name, v in criterion_results(r["home"]).items():
                if name.startswith(r["filter"]):
                    crit[(r["side"], name)] = v
                    loads[(r["side"], name)] = (r["load_before"], r["load_after"])
    probe = json.loads(PROBE.read_text()) if PROBE.exists() else None
    record = {
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "base_commit": args.base,
        "new_commit": git("rev-parse", "--short=12", "HEAD"),
        "new_dirty": bool(git("status", "--porcelain", "--untracked-files=no")),
        "cpu": machine(),
        "cores": os.cpu_count(),
        "clock": "cpu" if any(n.split("/")[0].endswith("_cpu") for _, n in crit) else "wall",
        "probe": probe,
        "criterion": [{"side": s, "bench": n, **v, "load_before": loads[(s, n)][0],
                       "load_after": loads[(s, n)][1]} for (s, n), v in sorted(crit.items())],
        "runs": [r for r in runs if "home" not in r],
    }
    OUT_JSON.write_text(json.dumps(record, indent=1) + "\n")

    lines = [f"# Old and new kernels side by side (`bench/side_by_side.sh`)", "",
             f"{record['date_utc']}, base `{args.base}`, new `{record['new_commit']}`"
             f"{' (uncommitted changes)' if record['new_dirty'] else ''}, {record['cpu']}, "
             f"{record['cores']} cores, clock: {record['clock']}"
             + (" (process CPU time: rates per CPU-second)" if record["clock"] == "cpu" else "") + ".", "",
             "Each group ran base, new, new with baseline kernels (`NLBM_KERNEL_ISA=baseline`) one after "
             "the other; load = 1-minute load before / after each run.", ""]
    names = sorted({n for (_, n) in crit})
    lines += ["| bench | base [updates/s] | new | new, baseline ISA | new / base | load (base, new) |",
              "|---|---|---|---|---|---|"]
    for n in names:
        b, w, nb = (crit.get((s, n)) for s in ("base", "new", "new-baseline"))
        ratio = w["rate"] / b["rate"] if b and w and b["rate"] and w["rate"] else None
        lb = loads.get(("base", n), ("-", "-"))
        lw = loads.get(("new", n), ("-", "-"))
        lines.append(f"| {n} | {fmt(b and b['rate'])} | {fmt(w and w['rate'])} | {fmt(nb and nb['rate'])} | "
                     f"{fmt(ratio)} | {lb[0]}-{lb[1]}, {lw[0]}-{lw[1]} |")
    # fracturing step over elastic
    lines += ["", "Fracturing step / elastic step (one step-per-increment ADR step; `fracture` is the check "
              "the driver runs: separate in base, fused in new; `separate` in new is the old separate check):", "",
              "| lattice | base fracture / elastic | new fracture / elastic | new separate / elastic |",
              "|---|---|---|---|"]
    for n in names:
        if "/elastic/" not in n:
            continue
        def ratio(side, kind):
            e, f = crit.get((side, n)), crit.get((side, n.replace("/elastic/", f"/{kind}/")))
            return f["median_s"] / e["median_s"] if e and f else None
        lines.append(f"| {n.replace('/elastic', '')} | {fmt(ratio('base', 'fracture'))} | "
                     f"{fmt(ratio('new', 'fracture'))} | {fmt(ratio('new', 'separate'))} |")
    # thread scaling
    lines += ["", "Two threads over one (rate ratio; with the CPU clock this is the parallel efficiency per "
              "busy core, not a speed-up):", "", "| bench | base | new |", "|---|---|---|"]
    for n in names:
        if not n.endswith("/t1"):
            continue
        n2 = n[:-1] + "2"
        def sc(side):
            a, b = crit.get((side, n)), crit.get((side, n2))
            return b["rate"] / a["rate"] if a and b and a["rate"] and b["rate"] else None
        lines.append(f"| {n[:-3]} | {fmt(sc('base'))} | {fmt(sc('new'))} |")
    # roofline
    if probe:
        nat = [b for b in probe["builds"] if b.get("fma")][0]
        cpu_clock = record["clock"] == "cpu"
        peak = nat["flops_per_cpu_s_1t" if cpu_clock else "flops_1t"]
        bw = nat["triad_bytes_per_cpu_s_1t" if cpu_clock else "triad_bytes_per_s_1t"]
        lines += ["", f"Roofline of the machine's own instruction set (probe: {peak:.3g} flop/s, triad "
                  f"{bw:.3g} B/s per thread): attainable = min(peak / flops, triad / bytes) per update.", "",
                  "| bench | side | flops, bytes per update | attainable [updates/s] | achieved | achieved / attainable |",
                  "|---|---|---|---|---|---|"]
        for n in names:
            if not n.startswith("forces_") or not n.endswith("/t1"):
                continue
            d = 3 if n.startswith("forces_3d") else 2
            for side in ("base", "new"):
                v = crit.get((side, n))
                if not v:
                    continue
                fl, by = WORK[side][d]
                att = min(peak / fl, bw / by)
                lines.append(f"| {n} | {side} | {fl}, {by} | {att:.3g} | {v['rate']:.3g} | {v['rate'] / att:.2f} |")
    others = record["runs"]
    if others:
        lines += ["", "Whole runs (paper-size Poisson block, 100 x 50 x 50 = 250,000 particles):", "",
                  "| run | side | threads | wall [s] | detail | load before |", "|---|---|---|---|---|---|"]
        for r in others:
            if r["bench"] == "lammps":
                continue
            if r["bench"] == "peak_memory":
                x = r["result"]
                lines.append(f"| 300 ADR steps (`peak_memory 100 300`) | {r['side']} | {r['threads']} | "
                             f"{x['steps_s']:.2f} | setup {x['setup_s']:.2f} s, {x['bond_visits_per_s']:.3g} bond "
                             f"visits/s, {x['bond_visits_per_cpu_s']:.3g} per CPU-s, {x['bytes_per_particle']:.0f} "
                             f"B/particle peak | {r['load_before']} |")
            else:
                s = r.get("summary") or {}
                lines.append(f"| static solve (`nlbm case poisson-block --fidelity paper`) | {r['side']} | "
                             f"{r['threads']} | {r['wall_s']:.2f} | solve {s.get('wall_seconds', float('nan')):.2f} s (summary.json), {s.get('steps', '-')} iterations, residual {s.get('residual', float('nan')):.2g} | "
                             f"{r['load_before']} |")
    lammps = [r for r in others if r["bench"] == "lammps"]
    if lammps:
        res = lammps[0]["result"]
        rows = res if isinstance(res, list) else res.get("runs", [res])
        lines += ["", "LAMMPS peri/pmb on the same lattice and steps, in the same run (`bench/lammps/run.sh "
                  "100 50 50 300`), against the new build's 300 ADR steps above (bond visits per second, each "
                  "bond from both ends):", "",
                  "| threads / ranks | nlbm new [bond visits/s] | per CPU-s | LAMMPS | per CPU-s | nlbm / LAMMPS | per CPU-s |",
                  "|---|---|---|---|---|---|---|"]
        for lr in rows:
            np_ = lr.get("ranks") or lr.get("np")
            nl = [r["result"] for r in others if r["bench"] == "peak_memory" and r["side"] == "new"
                  and r["threads"] == np_]
            if not nl:
                continue
            a, b = nl[0]["bond_visits_per_s"], lr.get("bond_visits_per_s")
            ac, bc = nl[0]["bond_visits_per_cpu_s"], lr.get("bond_visits_per_cpu_s")
            lines.append(f"| {np_} | {a:.3g} | {ac:.3g} | {fmt(b)} | {fmt(bc)} | {fmt(b and a / b)} | "
                         f"{fmt(bc and ac / bc)} |")
    OUT_MD.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
