#!/usr/bin/env bash
# Set up the machine (idempotent), configure, build and install ellipack.
# Installs the Python package into the folder Debian's python3 reads
# (/usr/local/lib/python3.11/dist-packages), so `yade` and `/usr/bin/python3`
# find `ellipack` without any environment variable.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="${ELLIPACK_BUILD_DIR:-$here/build}"
SUDO=""; if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi

$SUDO bash "$here/scripts/setup.sh"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j"$(nproc)"
$SUDO cmake --install "$build" >/dev/null
echo "build: ellipack built in $build and installed for /usr/bin/python3"
