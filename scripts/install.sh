#!/usr/bin/env bash
# Make ellipack importable by /usr/bin/python3, `yade` and `yade-batch` without
# PYTHONPATH. The one step of ellipack that writes outside the checkout on purpose; the
# main job and the tests do not need it (they use build/py).
#
#   bash scripts/install.sh               # system-wide (root; sudo is asked for if needed):
#                                         #   builds, then copies the package to
#                                         #   /usr/local/lib/python3.11/dist-packages/ellipack
#   bash scripts/install.sh --uninstall   # removes that folder
#   bash scripts/install.sh --user        # for the invoking user only, no root, no copy:
#                                         #   writes ~/.local/lib/python3.11/site-packages/ellipack.pth
#                                         #   naming build/py (keep the build tree)
#   bash scripts/install.sh --user --uninstall   # removes that .pth file
# DESTDIR=/some/root bash scripts/install.sh [--uninstall] stages the system-wide install
# under that folder instead (for packaging, or to look at what would be written).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$(realpath -m "${ELLIPACK_BUILD_DIR:-$here/build}")
python=/usr/bin/python3

user=0
uninstall=0
for a in "$@"; do
  case "$a" in
    --user) user=1 ;;
    --uninstall) uninstall=1 ;;
    -h|--help) sed -n '2,15p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "install: unknown argument $a (see --help)" >&2; exit 2 ;;
  esac
done

as_root=()
need_root() {
  if [ "$(id -u)" != 0 ] && [ -z "${DESTDIR:-}" ]; then
    command -v sudo >/dev/null || { echo "install: $1 needs root (no sudo here): run it as root" >&2; exit 1; }
    as_root=(sudo)
  fi
}

if [ $user = 1 ]; then
  site=$("$python" -c 'import site; print(site.getusersitepackages())')
  pth="$site/ellipack.pth"
  if [ $uninstall = 1 ]; then
    if [ -f "$pth" ]; then rm -f "$pth"; echo "install: removed $pth"; else echo "install: no $pth"; fi
    # and the folders --user made, if nothing else is in them (never $HOME itself)
    d=$site
    while [ "$d" != "$HOME" ] && [ "${d#"$HOME"/}" != "$d" ] && rmdir "$d" 2>/dev/null; do d=$(dirname "$d"); done
    exit 0
  fi
  [ -f "$build/py/ellipack/__init__.py" ] || bash "$here/scripts/build.sh"
  mkdir -p "$site"
  echo "$build/py" >"$pth"
  echo "install: wrote $pth (one line: $build/py); undo: bash scripts/install.sh --user --uninstall"
  exit 0
fi

# system-wide: the folder is the one CMake installs to (ELLIPACK_PYTHON_INSTALL_DIR)
dest=""
if [ -f "$build/CMakeCache.txt" ]; then
  dest=$(sed -n 's/^ELLIPACK_PYTHON_INSTALL_DIR:PATH=//p' "$build/CMakeCache.txt")
fi
[ -n "$dest" ] || dest=$("$python" -c "import sysconfig; print(sysconfig.get_path('platlib'))")
dest="${DESTDIR:-}$dest"

if [ $uninstall = 1 ]; then
  if [ ! -e "$dest/ellipack" ]; then echo "install: nothing installed in $dest/ellipack"; exit 0; fi
  [ -f "$dest/ellipack/_buildinfo.py" ] ||
    { echo "install: $dest/ellipack was not installed by ellipack (no _buildinfo.py): left alone" >&2; exit 1; }
  need_root "removing $dest/ellipack"
  "${as_root[@]}" rm -rf "$dest/ellipack"
  echo "install: removed $dest/ellipack"
  exit 0
fi

bash "$here/scripts/build.sh"
need_root "installing into $dest"
"${as_root[@]}" env DESTDIR="${DESTDIR:-}" cmake --install "$build"
# the manifest cmake wrote into the build tree belongs to the build tree's owner
"${as_root[@]}" chown --reference="$build" "$build/install_manifest.txt" 2>/dev/null || true
echo "install: wrote $dest/ellipack (files: $build/install_manifest.txt); undo: bash scripts/install.sh --uninstall"
