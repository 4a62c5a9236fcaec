#!/usr/bin/env python3
"""Render reports/bench/report.md from the recorded results:
reports/bench/latest.json (bench/record.py), probe.json,
nlbm-peer.json and lammps.json (bench/run.sh). Written whole or not at all.

Usage: bench/report.py
"""
import csv
import json
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "reports" / "bench"

# Work per particle update of one force evaluation (strain pass + force
# pass), all bonds intact, counted from nlbm-core/src/strain.rs and
# force.rs (each add, subtract or multiply is one flop; see report text).
FLOPS = {3: 555, 2: 188}
# Bytes per particle update streamed from memory when neighbours' data are
# reused from cache: u, eps, f, bond mask, basis index, cell maps, with
# write allocation of eps and f.
BYTES = {3: 340, 2: 188}
TARGET = {3: 5e6, 2: 15e6}  # particle updates per second per core


def load(name):
    p = OUT / name
    return json.loads(p.read_text()) if p.exists() else None


def g(x, digits=3):
    return "-" if x is None else f"{x:.{digits}g}"


def latest_rows():
    """The last recorded row of every benchmark in history.csv, as
    latest.json would hold them, plus the commit and load of each."""
    p = OUT / "history.csv"
    if not p.exists():
        return None
    last = {}
    with p.open() as f:
        for row in csv.DictReader(f):
            last[row["bench"]] = row
    if not last:
        return None
    num = lambda x: float(x) if x not in ("", None) else None
    results = []
    for name, r in sorted(last.items()):
        results.append({"bench": name, "particles": int(r["particles"]),
                        "bond_visits": int(r["bond_visits"]) if r["bond_visits"] else None,
                        "median_s": num(r["median_s"]), "particle_updates_per_s": num(r["particle_updates_per_s"]),
                        "bond_visits_per_s": num(r["bond_visits_per_s"]), "commit": r["commit"],
                        "dirty": r["dirty"] == "True", "load": r["load_1min"], "date": r["date_utc"]})
    newest = max(last.values(), key=lambda r: r["date_utc"])
    return {"commit": newest["commit"], "dirty": newest["dirty"] == "True", "date_utc": newest["date_utc"],
            "cpu": newest["cpu"], "cores": newest["cores"], "load_1min": float(newest["load_1min"]),
            "label": "", "results": results}


def main():
    latest = latest_rows()
    probe = load("probe.json")
    peer = load("nlbm-peer.json")
    lammps = load("lammps.json")
    lines = ["# Kernel benchmarks", ""]
    if latest:
        cpu_clock = any(r["bench"].split("/")[0].endswith("_cpu") for r in latest["results"])
        lines += [
            f"Latest record {latest['date_utc']}, commit `{latest['commit']}`, {latest['cpu']}, {latest['cores']} cores. "
            "The kernel table shows the last recorded row of every benchmark in `history.csv`, with its own commit and load.",
            "",
            "Clock: wall time, except the groups named `*_cpu`: those are **process CPU time** "
            "(`NLBM_BENCH_CLOCK=cpu`), rates per CPU-second, i.e. per busy core, taken when the machine was shared."
            if cpu_clock else "Clock: wall time.",
            "",
        ]
    base = native = None
    if probe:
        for b in probe["builds"]:
            if b["fma"]:
                native = b
            else:
                base = b
        lines += ["## Machine probe (`bench/probe/probe.rs`)", "",
                  f"Load before: {probe['load_1min_before']}.", "",
                  "| build | triad 1 thread [GB/s] | triad 2 threads [GB/s] | multiply-add 1 thread [GFLOP/s] | 2 threads [GFLOP/s] "
                  "| per CPU-second, one core: triad 1 thread [GB] | triad, each of 2 threads [GB] | multiply-add 1 thread [GFLOP] | each of 2 threads [GFLOP] |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for b in probe["builds"]:
            lines.append(f"| {b['build']} | {b['triad_bytes_per_s_1t']/1e9:.2f} | {b['triad_bytes_per_s_2t']/1e9:.2f} | "
                         f"{b['flops_1t']/1e9:.2f} | {b['flops_2t']/1e9:.2f} | {b['triad_bytes_per_cpu_s_1t']/1e9:.2f} | "
                         f"{b['triad_bytes_per_cpu_s_2t']/1e9:.2f} | {b['flops_per_cpu_s_1t']/1e9:.2f} | {b['flops_per_cpu_s_2t']/1e9:.2f} |")
        lines.append("")
    if latest:
        lines += ["## Kernels", "",
                  "Particle updates per second (one update = the particle's strain and force); bond visits per second "
                  "count every intact bond from both ends. Attainable = min(peak multiply-add rate of the baseline build / "
                  "flops per particle, triad bandwidth / bytes per particle), per thread, from the probe above.", "",
                  "| bench | commit | load | particles | bonds/particle | median [s] | particle updates/s | bond visits/s | target /s per core | attainable /s | achieved / attainable |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        rates = {}
        for r in latest["results"]:
            name = r["bench"]
            grp, bid = name.split("/", 1)
            d = 3 if "3d" in grp or grp.startswith("quick") else 2
            t = 2 if bid.endswith("t2") else 1
            rates[(grp, bid)] = r["particle_updates_per_s"]
            bpp = r["bond_visits"] / r["particles"] if r["bond_visits"] else None
            att = None
            if base and grp.startswith("forces"):
                key = "1t" if t == 1 else "2t"
                if cpu_clock:
                    # per CPU-second: one core's rates, whatever the thread count
                    att = min(base[f"flops_per_cpu_s_{key}"] / FLOPS[d], base[f"triad_bytes_per_cpu_s_{key}"] / BYTES[d])
                else:
                    att = min(base[f"flops_{key}"] / FLOPS[d], base[f"triad_bytes_per_s_{key}"] / BYTES[d])
            tgt = (TARGET[d] if cpu_clock else TARGET[d] * t) if grp.startswith("forces") else None
            lines.append(f"| {name} | `{r['commit']}`{'*' if r['dirty'] else ''} | {r['load']} | {r['particles']} | {g(bpp)} | {g(r['median_s'])} | {g(r['particle_updates_per_s'])} | "
                         f"{g(r['bond_visits_per_s'])} | {g(tgt)} | {g(att)} | {g(r['particle_updates_per_s'] / att if att else None, 2)} |")
        lines += ["", "Thread scaling (rate at 2 threads / rate at 1 thread" + (
            "; with the CPU clock this is the parallel efficiency per busy core, and 2x it the speed-up a quiet "
            "machine would show if both threads ran all the time" if cpu_clock else "") + "):", "",
                  "| bench | 2 threads / 1 thread |", "|---|---|"]
        for (grp, bid), v in sorted(rates.items()):
            if bid.endswith("t1") and (grp, bid[:-1] + "2") in rates:
                lines.append(f"| {grp}/{bid[:-3]} | {rates[(grp, bid[:-1] + '2')] / v:.2f} |")
        lines.append("")
    if peer:
        lines += ["## Memory and whole-run speed: paper-size Poisson block (`peak_memory` example)", "",
                  "| threads | particles | steps | peak RSS [MB] | bytes/particle | setup [s] | steps wall [s] | steps CPU [s] | bond visits/s (wall) | bond visits per CPU-s | load after |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for p in peer:
            lines.append(f"| {p['threads']} | {p['particles']} | {p['steps']} | {p['peak_rss_bytes']/1e6:.1f} | {p['bytes_per_particle']:.1f} | "
                         f"{p['setup_s']:.1f} | {p['steps_s']:.1f} | {p['steps_cpu_s']:.1f} | {p['bond_visits_per_s']:.3g} | {p['bond_visits_per_cpu_s']:.3g} | {p['load_1min_after']} |")
        lines.append("")
    if lammps and peer:
        lines += ["## Peer: LAMMPS `peri/pmb`, same lattice, same steps (`bench/lammps/run.sh`)", "",
                  "| code | threads / ranks | bond visits/s (wall) | bond visits per CPU-s | load before | command |",
                  "|---|---|---|---|---|---|"]
        for p in peer:
            lines.append(f"| nlbm (ADR step: strain + force + update) | {p['threads']} | {p['bond_visits_per_s']:.3g} | {p['bond_visits_per_cpu_s']:.3g} | - | "
                         f"`RAYON_NUM_THREADS={p['threads']} target/release/examples/peak_memory 100 {p['steps']}` |")
        for l in lammps:
            lines.append(f"| {l['code']} | {l['ranks']} | {l['bond_visits_per_s']:.3g} | {l['bond_visits_per_cpu_s']:.3g} | {l['load_1min_before']} | `{l['command']}` |")
        lines += ["", "| threads / ranks | nlbm / LAMMPS per bond (wall) | per CPU-second |", "|---|---|---|"]
        for p in peer:
            for l in lammps:
                if l["ranks"] == p["threads"]:
                    lines.append(f"| {p['threads']} | {p['bond_visits_per_s'] / l['bond_visits_per_s']:.2f} | "
                                 f"{p['bond_visits_per_cpu_s'] / l['bond_visits_per_cpu_s']:.2f} |")
        lines.append("")
    notes = OUT / "notes.md"
    if notes.exists():
        lines += [notes.read_text().rstrip(), ""]
    tmp = OUT / "report.md.tmp"
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(OUT / "report.md")
    print(f"wrote {OUT / 'report.md'}")


if __name__ == "__main__":
    main()
