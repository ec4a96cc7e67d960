#!/usr/bin/env bash
# The README's test command: set up, build, install, run every test (ctest).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="${ELLIPACK_BUILD_DIR:-$here/build}"
bash "$here/scripts/build.sh"
cd "$build"
ctest --output-on-failure -j"$(nproc)" "$@"
