#!/usr/bin/env bash
# LAMMPS peri/pmb as nlbm's peer: installs LAMMPS and MPICH from
# PyPI into bench/lammps/.venv (once), runs in.peri-block on 1 and 2 MPI
# ranks and prints, and writes to reports/bench/lammps.json, bond visits per
# second (each bond counted from both ends, as both codes visit it).
# Not run by CI. Usage: bench/lammps/run.sh [NX NY NZ STEPS]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
venv=$here/.venv
nx=${1:-100} ny=${2:-50} nz=${3:-50} steps=${4:-300}
if [ ! -x "$venv/bin/lmp" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q "lammps==2025.7.22.4.0" "mpich==5.0.2"
fi
export LD_LIBRARY_PATH="$venv/lib:${LD_LIBRARY_PATH:-}"
out=$(mktemp -d)
results=()
for np in 1 2; do
    load=$(cut -d' ' -f1 /proc/loadavg)
    cmd="mpirun -np $np lmp -in in.peri-block -var nx $nx -var ny $ny -var nz $nz -var steps $steps"
    (cd "$out" && "$venv/bin/mpirun" -np "$np" "$venv/bin/lmp" -in "$here/in.peri-block" \
        -var nx "$nx" -var ny "$ny" -var nz "$nz" -var steps "$steps" -log "$out/log.$np" -screen none)
    line=$(grep "^Loop time of" "$out/log.$np")
    # Loop time of T on P procs for N steps with M atoms
    t=$(echo "$line" | awk '{print $4}')
    atoms=$(echo "$line" | awk '{print $12}')
    pair=$(grep "^Pair " "$out/log.$np" | awk -F'|' '{gsub(/ /,"",$3); print $3}')
    # "99.3% CPU use with 1 MPI tasks x 1 OpenMP threads": CPU per rank
    cpu=$(grep "% CPU use with" "$out/log.$np" | awk '{sub("%","",$1); print $1}')
    r=$(python3 - "$nx" "$ny" "$nz" "$steps" "$t" "$atoms" "$np" "$load" "$pair" "$cmd" "$cpu" <<'PY'
import json, sys
nx, ny, nz, steps = map(int, sys.argv[1:5])
t, atoms, np_, load, pair = float(sys.argv[5]), int(sys.argv[6]), int(sys.argv[7]), float(sys.argv[8]), float(sys.argv[9] or "nan")
assert atoms == nx * ny * nz, (atoms, nx * ny * nz)
# bonds of the 18-neighbour box: axis bonds, then face diagonals (2 per
# cell face pair of each plane orientation)
axis = (nx - 1) * ny * nz + nx * (ny - 1) * nz + nx * ny * (nz - 1)
diag = 2 * ((nx - 1) * (ny - 1) * nz + (nx - 1) * ny * (nz - 1) + nx * (ny - 1) * (nz - 1))
visits = 2 * (axis + diag)
print(json.dumps({"code": "LAMMPS 2025.7.22 peri/pmb (PyPI lammps 2025.7.22.4.0, mpich 5.0.2)",
                  "ranks": np_, "particles": atoms, "steps": steps, "bond_visits_per_step": visits,
                  "loop_time_s": t, "pair_time_s": pair, "load_1min_before": load,
                  "particle_steps_per_s": atoms * steps / t,
                  "bond_visits_per_s": visits * steps / t,
                  "cpu_percent_per_rank": float(sys.argv[11]),
                  "bond_visits_per_cpu_s": visits * steps / (t * float(sys.argv[11]) / 100 * np_),
                  "command": sys.argv[10]}))
PY
)
    echo "$r"
    results+=("$r")
done
mkdir -p "$root/reports/bench"
printf '%s\n' "${results[@]}" | python3 -c 'import json,sys; print(json.dumps([json.loads(l) for l in sys.stdin], indent=1))' > "$root/reports/bench/lammps.json.tmp"
mv "$root/reports/bench/lammps.json.tmp" "$root/reports/bench/lammps.json"
rm -rf "$out"
