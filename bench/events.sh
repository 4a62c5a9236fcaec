#!/usr/bin/env bash
# Speed of the event-driven (rate-free) loading scheme on the paper's
# fracture cases (the speed table of the rate-free targets), recorded in reports/bench/:
# events.json (every run with the commit, the machine and the 1-minute load
# before and after it) and events.md (the table, rendered by
# bench/events_report.py). It waits for a quiet machine after its build and
# refuses a loaded one (bench/quiet.sh); each record carries the load and
# whether the machine was quiet when the runs began.
#
# Usage: bench/events.sh [--quick] [--threads N]
#   --quick: the SEN sizes and the quick-plate ratio only (minutes, not the
#   paper-size beam's quarter of an hour)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
quick=0 threads=""
while [ $# -gt 0 ]; do
    case "$1" in
        --quick) quick=1 ;;
        --threads) threads="$2"; shift ;;
        *) echo "unknown option $1 (use --quick, --threads N)" >&2; exit 2 ;;
    esac
    shift
done
[ -n "$threads" ] && export RAYON_NUM_THREADS="$threads"
out=reports/bench
mkdir -p "$out"
cargo build --release -p nlbm-cases --example event_speed
source bench/quiet.sh
wait_quiet
commit=$(git rev-parse --short HEAD)$(git diff --quiet HEAD -- . ':!reports' || echo "+dirty")
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')
runs=(
    "sen 24" "sen 50" "sen 100"
    "sen-qs 24"
)
if [ "$quick" = 0 ]; then
    runs+=("aa 75" "aa 150" "beam 12" "beam 24" "beam 48")
fi
tmp=$(mktemp)
echo "[" > "$tmp"
first=1
for r in "${runs[@]}"; do
    echo "== $r" >&2
    before=$(cut -d' ' -f1 /proc/loadavg)
    line=$(target/release/examples/event_speed $r)
    after=$(cut -d' ' -f1 /proc/loadavg)
    echo "$line" >&2
    [ "$first" = 1 ] || echo "," >> "$tmp"
    first=0
    echo "{\"commit\": \"$commit\", \"machine\": \"$cpu\", \"load_before\": $before, \"load_after\": $after, \"quiet\": $bench_quiet, \"run\": $line}" >> "$tmp"
done
echo "]" >> "$tmp"
mv "$tmp" "$out/events.json"
python3 bench/events_report.py
echo "recorded in $out/events.json and $out/events.md" >&2
