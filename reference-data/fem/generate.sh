#!/usr/bin/env bash
# Regenerate the FEM reference data in reference-data/<case>/.
# Usage (from anywhere):  bash reference-data/fem/generate.sh [extra generate.py args]
#                         bash reference-data/fem/generate.sh sen-plate
# Creates reference-data/fem/.venv, installs the pinned requirements, runs all six problems
# (poisson-block, block-cylinder-hole and block-hole, each with clamped and roller support)
# at 3 mesh levels, then the SEN plate's stress intensity factor (sen_plate_sif.py, writes
# reference-data/sen-plate/). With the single argument `sen-plate` it runs only the latter.
#                         bash reference-data/fem/generate.sh crack-paths [crack_paths.py args]
# runs only the incremental-LEFM crack paths (crack_paths.py: writes
# reference-data/{aa-plate,jenq-shah-beam,lattice-orientation}/crack_path_*; about 30 min for
# all, or e.g. `crack-paths --specimen jenq-shah`).
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
VENV="$HERE/.venv"
PY="${PYTHON:-python3}"

if [ ! -x "$VENV/bin/python" ]; then
    "$PY" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r "$HERE/requirements.txt"

# The gmsh wheel links a few X11/OpenGL shared libraries even when used headless.
if ! "$VENV/bin/python" -c "import gmsh" 2>/dev/null; then
    echo "gmsh import failed; installing its shared-library dependencies with apt-get" >&2
    SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    $SUDO apt-get update
    $SUDO apt-get install -y --no-install-recommends libglu1-mesa libgl1 libxrender1 libxcursor1 \
        libxfixes3 libxext6 libxft2 libfontconfig1 libxinerama1 libx11-6 libgomp1
    "$VENV/bin/python" -c "import gmsh"
fi

cd "$ROOT"
start=$(date +%s)
if [ "${1:-}" = "sen-plate" ] && [ "$#" -eq 1 ]; then
    "$VENV/bin/python" "$HERE/sen_plate_sif.py"
elif [ "${1:-}" = "crack-paths" ]; then
    shift
    "$VENV/bin/python" "$HERE/crack_paths.py" "$@"
else
    for case in poisson-block block-cylinder-hole block-hole; do
        "$VENV/bin/python" "$HERE/generate.py" --case "$case" --support all --mesh-levels 3 "$@"
    done
    "$VENV/bin/python" "$HERE/sen_plate_sif.py"
fi
echo "generate.sh: total wall time $(( $(date +%s) - start )) s"
