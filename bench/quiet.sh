# Sourced by the bench scripts: timings are compared only when the machine
# is quiet. `wait_quiet` waits (after the builds, whose load lingers in the
# 1-minute average) until the 1-minute load is at most NLBM_BENCH_MAX_LOAD
# (default 1.5 on this 2-core machine: one busy core beside the bench's
# own), for up to NLBM_BENCH_WAIT seconds (default 300). If the load stays
# above it the script stops with exit code 3, unless NLBM_BENCH_ALLOW_LOAD=1:
# then it runs and marks what it records as loaded (`bench_quiet=false`;
# run.sh prefixes its label with "loaded: ", the JSON records carry
# "quiet": false). NLBM_BENCH_CLOCK=cpu (CPU-time clock, for a shared
# machine) implies NLBM_BENCH_ALLOW_LOAD=1.
bench_max_load=${NLBM_BENCH_MAX_LOAD:-1.5}
bench_quiet=true

load_1min() { cut -d' ' -f1 /proc/loadavg; }

# true when the 1-minute load is at most the limit
load_ok() { awk -v l="$(load_1min)" -v m="$bench_max_load" 'BEGIN { exit !(l <= m) }'; }

wait_quiet() {
    local waited=0 limit=${NLBM_BENCH_WAIT:-300}
    while ! load_ok && [ "$waited" -lt "$limit" ]; do
        [ "$waited" = 0 ] && echo "== waiting up to $limit s for the 1-minute load ($(load_1min)) to fall to $bench_max_load" >&2
        sleep 10
        waited=$((waited + 10))
    done
    if load_ok; then
        bench_quiet=true
        return 0
    fi
    if [ "${NLBM_BENCH_ALLOW_LOAD:-0}" = 1 ] || [ "${NLBM_BENCH_CLOCK:-wall}" = cpu ]; then
        echo "warning: the 1-minute load is $(load_1min), above $bench_max_load: the records are marked loaded and are not comparable with quiet ones" >&2
        bench_quiet=false
        return 0
    fi
    echo "error: the 1-minute load is $(load_1min) after $limit s, above NLBM_BENCH_MAX_LOAD=$bench_max_load: wall-clock timings would not be comparable. Run when the machine is quiet, raise NLBM_BENCH_WAIT, or set NLBM_BENCH_ALLOW_LOAD=1 to record them marked as loaded" >&2
    exit 3
}
