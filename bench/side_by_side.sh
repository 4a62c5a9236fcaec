#!/usr/bin/env bash
# Old and new kernels side by side in one run: builds the
# benchmarks of BASE (a commit, checked out in a worktree under
# target/side-by-side/) and of the working tree with one cargo target dir,
# then runs them alternately, one benchmark group at a time (base, new, and
# the new build with its kernels compiled for the x86-64 baseline,
# NLBM_KERNEL_ISA=baseline), so that both see the same machine and load.
# Results: reports/bench/side_by_side.json (rendered by
# bench/side_by_side.py into reports/bench/side_by_side.md).
#
# Usage: bench/side_by_side.sh BASE [--quick]
#   --quick: kernel and fracture-step benchmarks only (no quick case,
#            paper-size runs or LAMMPS)
# Honours NLBM_BENCH_CLOCK=cpu (time process CPU time: for a shared machine).
# Waits for a quiet machine after the builds and refuses a loaded one
# (bench/quiet.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
base=${1:?usage: bench/side_by_side.sh BASE [--quick]}
quick=0
[ "${2:-}" = "--quick" ] && quick=1
sha=$(git rev-parse --short=12 "$base")
out=target/side-by-side
wt=$out/base-$sha
mkdir -p "$out"
[ -d "$wt" ] || git worktree add --detach "$wt" "$sha" >/dev/null
export CARGO_TARGET_DIR=$root/target

# executables of `cargo bench --no-run` for a crate, by bench name
bins() { # dir pkg bench...
    local dir=$1 pkg=$2; shift 2
    local args=()
    for b in "$@"; do args+=(--bench "$b"); done
    (cd "$dir" && cargo bench -p "$pkg" "${args[@]}" --no-run --message-format=json 2>/dev/null) |
        python3 -c 'import json,sys
for l in sys.stdin:
    m=json.loads(l)
    if m.get("reason")=="compiler-artifact" and m.get("executable") and "bench" in m["target"]["kind"]:
        print(m["target"]["name"], m["executable"])'
}
declare -A exe
while read -r name path; do exe[new/$name]=$path; done < <(bins "$root" nlbm-core kernels fracture_step)
while read -r name path; do exe[base/$name]=$path; done < <(bins "$wt" nlbm-core kernels fracture_step)
if [ $quick = 0 ]; then
    while read -r name path; do exe[new/$name]=$path; done < <(bins "$root" nlbm-cases quick_case)
    while read -r name path; do exe[base/$name]=$path; done < <(bins "$wt" nlbm-cases quick_case)
    for side in new base; do
        dir=$root; [ $side = base ] && dir=$wt
        (cd "$dir" && cargo build --release -q -p nlbm-cases --example peak_memory && cargo build --release -q -p nlbm-verify)
        mkdir -p "$out/$side"
        cp target/release/examples/peak_memory target/release/nlbm "$out/$side/"
    done
fi

source bench/quiet.sh
wait_quiet

echo "== machine probe (triad bandwidth, multiply-add throughput)"
rustc -O --edition 2021 bench/probe/probe.rs -o "$out/probe-baseline"
rustc -O --edition 2021 -C target-cpu=native bench/probe/probe.rs -o "$out/probe-native"
{
    echo "{\"load_1min_before\": $(cut -d' ' -f1 /proc/loadavg), \"builds\": ["
    "$out/probe-baseline"
    echo ","
    "$out/probe-native"
    echo "]}"
} > "$out/probe.json"

runs=$out/runs.jsonl
: > "$runs"
# one criterion run: side, bench, filter; its results in its own CRITERION_HOME
crit() {
    local side=$1 bench=$2 filter=$3 isa=${4:-native}
    local key=$side; [ "$isa" = baseline ] && key=$side-baseline
    local home=$out/criterion/$key
    local load; load=$(cut -d' ' -f1 /proc/loadavg)
    echo "== $key $bench $filter (load $load)"
    CRITERION_HOME=$home NLBM_KERNEL_ISA=$isa "${exe[$side/$bench]}" --bench "$filter" --noplot >/dev/null 2>&1
    echo "{\"side\": \"$key\", \"bench\": \"$bench\", \"filter\": \"$filter\", \"load_before\": $load, \"load_after\": $(cut -d' ' -f1 /proc/loadavg), \"quiet\": $bench_quiet, \"home\": \"$home\"}" >> "$runs"
}
for filter in forces_3d forces_2d adr_step_3d; do
    crit base kernels "$filter"
    crit new kernels "$filter"
    crit new kernels "$filter" baseline
done
for filter in loading_step_3d loading_step_2d; do
    crit base fracture_step "$filter"
    crit new fracture_step "$filter"
done
if [ $quick = 0 ]; then
    crit base quick_case quick_case
    crit new quick_case quick_case
    # the paper-size Poisson block: 300 ADR steps, and the static solve
    for side in base new; do
        for t in 1 2; do
            load=$(cut -d' ' -f1 /proc/loadavg)
            echo "== $side peak_memory t$t (load $load)"
            line=$(RAYON_NUM_THREADS=$t "$out/$side/peak_memory" 100 300)
            echo "{\"side\": \"$side\", \"bench\": \"peak_memory\", \"threads\": $t, \"load_before\": $load, \"result\": $line}" >> "$runs"
            load=$(cut -d' ' -f1 /proc/loadavg)
            echo "== $side static poisson-block paper t$t (load $load)"
            rm -rf "$out/$side/pb"
            t0=$(date +%s.%N)
            "$out/$side/nlbm" case poisson-block --fidelity paper --out "$out/$side/pb" --threads "$t" --quiet >/dev/null 2>&1 || true
            t1=$(date +%s.%N)
            echo "{\"side\": \"$side\", \"bench\": \"static_poisson_block_paper\", \"threads\": $t, \"load_before\": $load, \"load_after\": $(cut -d' ' -f1 /proc/loadavg), \"wall_s\": $(echo "$t1 - $t0" | bc), \"summary\": $(cat "$out/$side/pb/summary.json" 2>/dev/null || echo null)}" >> "$runs"
        done
    done
fi
if [ $quick = 0 ]; then
    echo "== LAMMPS peri/pmb, same lattice and steps (load $(cut -d' ' -f1 /proc/loadavg))"
    bash bench/lammps/run.sh 100 50 50 300 >/dev/null
    echo "{\"side\": \"lammps\", \"bench\": \"lammps\", \"result\": $(cat reports/bench/lammps.json)}" >> "$runs"
fi
python3 bench/side_by_side.py "$runs" --base "$sha"
