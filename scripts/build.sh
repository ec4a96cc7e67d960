#!/usr/bin/env bash
# Set up the machine (idempotent, scripts/setup.sh), configure and build ellipack in
# build/ (or $ELLIPACK_BUILD_DIR), as the invoking user. Installs nothing: the package
# is assembled in build/py (use it with PYTHONPATH=build/py, or scripts/install.sh).
#   bash scripts/build.sh [GROUP ...]     # package groups for scripts/setup.sh
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="${ELLIPACK_BUILD_DIR:-$here/build}"
cache=$(realpath -m "${ELLIPACK_CACHE:-$here/.cache}")

bash "$here/scripts/setup.sh" "$@"
cmake_args=(-DCMAKE_BUILD_TYPE=Release -DYADE_HEADERS="$cache/yade-2025.2.0")
# with the gl group asked for (test.sh), Gl1_Ellipsoid must build: its tests then run
# instead of being skipped
if [[ " $* ${ELLIPACK_WITH:-} " =~ [\ ,]gl[\ ,] ]]; then cmake_args+=(-DELLIPACK_WITH_GL=ON); fi
cmake -S "$here" -B "$build" "${cmake_args[@]}" >/dev/null
cmake --build "$build" -j"$(nproc)"
echo "build: ellipack built in $build (package: $build/py)"
