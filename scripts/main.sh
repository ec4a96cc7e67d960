#!/usr/bin/env bash
# The main job: build and install ellipack, then run the two reference packings
# (ellipsoids and equivalent spheres) into out/main/. Extra arguments go to
# scripts/main.py (e.g. --scale 0.5 --cases a).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
bash scripts/build.sh
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
# the freshly built package first (build.sh also installs it for /usr/bin/python3)
export PYTHONPATH="${ELLIPACK_BUILD_DIR:-$here/build}/py${PYTHONPATH:+:$PYTHONPATH}"
mkdir -p out/main
/usr/bin/python3 scripts/main.py --out out/main "$@" 2>&1 | tee out/main/log.txt
