#!/usr/bin/env python3
"""Renders reports/bench/events.md from reports/bench/events.json (written by
bench/events.sh): the event-driven scheme's speed against its targets."""
import json
import pathlib

root = pathlib.Path(__file__).resolve().parent.parent
runs = json.loads((root / "reports/bench/events.json").read_text())

# the targets [s of wall time on the 2-core machine], by the start
# of the case name: the paper's lattices
TARGETS = [
    ("sen-plate 100x300", 20.0),
    ("aa-plate 150 cells", 60.0),
    ("jenq-shah-beam 209x20x48", 1200.0),
]


def target_of(case):
    return next((t for name, t in TARGETS if case.startswith(name)), None)


lines = [
    "# Event-driven scheme: speed",
    "",
    "Written by `bash bench/events.sh` (rendered by `bench/events_report.py` from",
    "`events.json`). Wall and CPU time of whole runs to the end of fracture (separation,",
    "or the reaction below the case's stop fraction of its peak), Krylov iterations",
    "(BiCGSTAB + multigrid on the paper's form, tolerance 1e-8, warm-started from the",
    "previous event) and where the wall time goes: setup (hierarchy), solve (right-hand",
    "sides and iterations), scan (forces, strains, energies and every bond's critical",
    "displacement), update (broken bonds into the hierarchy). Each row carries the",
    "1-minute load before and after it: timings under load are not comparable.",
    "",
    "| case | particles | events | broken | iterations per event (first / last third) | wall [s] | CPU [s] | per event [ms] | setup / solve / scan / update [s] | target [s] | threads | load | commit |",
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
]
ratio_lines = []
for rec in runs:
    r = rec["run"]
    load = f"{rec['load_before']:.1f} / {rec['load_after']:.1f}"
    if "ratio_wall" in r:
        ratio_lines.append(
            f"- {r['case']}: quasi-static {r['quasi_static_increments']} increments, "
            f"{r['quasi_static_steps']} ADR steps, {r['quasi_static_wall_s']:.1f} s wall "
            f"({r['quasi_static_cpu_s']:.1f} s CPU); events {r['events']} events, "
            f"{r['events_wall_s']:.2f} s wall ({r['events_cpu_s']:.2f} s CPU): "
            f"**{r['ratio_wall']:.0f}x** wall, {r['ratio_cpu']:.0f}x CPU (load {load}, "
            f"commit {rec['commit']}); peaks {r['quasi_static_peak_n']:.4e} N and "
            f"{r['events_peak_n']:.4e} N"
        )
        continue
    t = target_of(r["case"])
    verdict = "" if t is None else (f"{t:.0f}: met" if r["wall_s"] <= t else f"{t:.0f}: missed by {r['wall_s'] / t:.2f}x")
    lines.append(
        f"| {r['case']} | {r['particles']} | {r['events']} | {r['broken']} | "
        f"{r['iterations_per_event']:.1f} ({r['iterations_first_third']:.1f} / {r['iterations_last_third']:.1f}) | "
        f"{r['wall_s']:.1f} | {r['cpu_s']:.1f} | {r['wall_per_event_ms']:.0f} | "
        f"{r['setup_s']:.1f} / {r['solve_s']:.1f} / {r['scan_s']:.1f} / {r['update_s']:.1f} | "
        f"{verdict} | {r['threads']} | {load} | {rec['commit']} |"
    )
lines += ["", "## The relaxation-based quasi-static scheme against the event scheme", ""] + ratio_lines
if runs:
    lines += ["", f"Machine: {runs[0]['machine']}."]
(root / "reports/bench/events.md").write_text("\n".join(lines) + "\n")
