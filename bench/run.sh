#!/usr/bin/env bash
# Runs every kernel and whole-run benchmark and records the results with the commit
# and the machine in reports/bench/ (history.csv, latest.json, probe.json,
# nlbm-peer.json: peak memory and whole-run speed, lammps.json). Meant for a quiet machine:
# every record carries the 1-minute load, and timings taken under load are
# not comparable. Takes ~15 minutes on the 2-core machine.
#
# It waits for a quiet machine after its builds and refuses to measure on a
# loaded one (bench/quiet.sh says how to override).
#
# Usage: bench/run.sh [--no-lammps] [--label TEXT]
# It prints bench/compare.py's verdict (regressions over 10 % against the
# previous record) before recording the new run.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
lammps=1 label=""
while [ $# -gt 0 ]; do
    case "$1" in
        --no-lammps) lammps=0 ;;
        --label) label="$2"; shift ;;
        *) echo "unknown option $1 (use --no-lammps, --label TEXT)" >&2; exit 2 ;;
    esac
    shift
done
out=reports/bench
mkdir -p "$out" target/bench-meta
source bench/quiet.sh

echo "== builds"
cargo bench -p nlbm-core --bench kernels --no-run
cargo bench -p nlbm-cases --bench quick_case --no-run
cargo build --release -p nlbm-cases --example peak_memory
wait_quiet
[ "$bench_quiet" = true ] || label="loaded: $label"

echo "== machine probe (triad bandwidth, multiply-add throughput)"
rustc -O --edition 2021 bench/probe/probe.rs -o target/probe-baseline
rustc -O --edition 2021 -C target-cpu=native bench/probe/probe.rs -o target/probe-native
{
    echo "{\"load_1min_before\": $(cut -d' ' -f1 /proc/loadavg), \"builds\": ["
    target/probe-baseline
    echo ","
    target/probe-native
    echo "]}"
} > "$out/probe.json.tmp" && mv "$out/probe.json.tmp" "$out/probe.json"
cat "$out/probe.json"

echo "== criterion benchmarks"
rm -rf target/criterion target/bench-meta/*.json
cargo bench -p nlbm-core --bench kernels
cargo bench -p nlbm-cases --bench quick_case
python3 bench/compare.py || true   # against the previous record, before adding this one
python3 bench/record.py --record --label "$label"

echo "== peak memory and whole-run speed of the paper-size Poisson block (300 ADR steps)"
cargo build --release -p nlbm-cases --example peak_memory
{
    echo "["
    RAYON_NUM_THREADS=1 target/release/examples/peak_memory 100 300
    echo ","
    RAYON_NUM_THREADS=2 target/release/examples/peak_memory 100 300
    echo "]"
} > "$out/nlbm-peer.json.tmp" && mv "$out/nlbm-peer.json.tmp" "$out/nlbm-peer.json"
cat "$out/nlbm-peer.json"

if [ "$lammps" = 1 ]; then
    echo "== LAMMPS peri/pmb, same lattice and steps"
    bash bench/lammps/run.sh 100 50 50 300
fi
python3 bench/report.py
echo "recorded in $out (report.md rendered by bench/report.py)"
