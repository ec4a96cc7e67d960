#!/usr/bin/env bash
# The README's test command: set up (with the package groups the tests need), build,
# run every test (ctest) from the build tree. Installs nothing outside the checkout
# but the Debian packages (doc/build.md). Extra arguments go to ctest (e.g. -R py.test_deposit).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="${ELLIPACK_BUILD_DIR:-$here/build}"
# package groups of scripts/setup.sh the tests use (a test that needs another group
# adds it here; liggghts: tests/python/test_liggghts.py runs LIGGGHTS)
test_groups=(test gl mpi liggghts)
bash "$here/scripts/build.sh" "${test_groups[@]}"
cd "$build"
ctest --output-on-failure -j"$(nproc)" "$@"
