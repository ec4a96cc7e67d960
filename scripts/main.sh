#!/usr/bin/env bash
# The main job: set up and build ellipack (scripts/build.sh), then run the two reference
# packings (ellipsoids and equivalent spheres) into out/main/ with the package from the
# build tree. Extra arguments go to scripts/main.py (e.g. --scale 0.5 --cases a).
# Installs nothing but the Debian packages of the core group (doc/build.md).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="${ELLIPACK_BUILD_DIR:-$here/build}"
cd "$here"
bash scripts/build.sh
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
export PYTHONPATH="$build/py${PYTHONPATH:+:$PYTHONPATH}"
# Caches of matplotlib, Mesa, fontconfig and IPython (which YADE starts) go to the build
# tree, not the home folder; no .pyc files are written into Debian's folders.
export XDG_CACHE_HOME="$build/home/cache" XDG_CONFIG_HOME="$build/home/config"
export MPLCONFIGDIR="$build/home/matplotlib" IPYTHONDIR="$build/home/ipython"
export PYTHONDONTWRITEBYTECODE=1
mkdir -p out/main
/usr/bin/python3 scripts/main.py --out out/main "$@" 2>&1 | tee out/main/log.txt
