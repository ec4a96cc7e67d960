#!/usr/bin/env bash
# Footprint check: runs a command (CI: the README's test command) and fails if it
# changed anything outside the checkout beyond the Debian packages it installed.
#
#   bash scripts/check_footprint.sh COMMAND [ARG ...]    # record, run, record, compare
#   bash scripts/check_footprint.sh --record FILE
#   bash scripts/check_footprint.sh --compare BEFORE AFTER
#
# Recorded (each excluding the checkout, $ELLIPACK_CACHE and $ELLIPACK_BUILD_DIR):
#   exact    /etc/apt: sha256 of every file, every directory and link. Any change fails.
#   home     the invoking user's dot-folders Python, pip, CMake, matplotlib, IPython,
#            Mesa or YADE could write (~/.local ~/.cache ~/.config ~/.cmake ...), and
#            the names directly in $HOME (a new ~/.something fails too).
#   local    /usr/local (site folder /usr/local/lib/python3.11/dist-packages): any change
#            fails, except new empty folders made while Debian packages were installed
#            (maintainer scripts create /usr/local/lib/python3.11/dist-packages etc.).
#   dpkg     Debian's Python folders (/usr/lib/python3, /usr/lib/python3.11) and YADE's
#            (/usr/lib/*/yade-*): a change is allowed only for a file of a Debian package
#            installed or upgraded during the run (dpkg -L), or the byte-code Debian's
#            py3compile writes for it in /usr/lib/python3{,.11}.
#   aptstate /var/lib/apt/lists: may change only if Debian packages were installed
#            (apt-get update before apt-get install); the private apt configuration of
#            scripts/setup.sh never writes there.
# plus the list of installed Debian packages. Files are compared by type, size, mtime,
# mode and owner (by content in /etc/apt). Records and the report are written into
# $ELLIPACK_FOOTPRINT_DIR (default out/footprint in the checkout).
set -uo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=$(realpath -m "${ELLIPACK_FOOTPRINT_DIR:-$here/out/footprint}")

excludes=("$here" "$(realpath -m "${ELLIPACK_CACHE:-$here/.cache}")"
          "$(realpath -m "${ELLIPACK_BUILD_DIR:-$here/build}")" "$out")

homes() {
  echo "$HOME"
  if [ -n "${SUDO_USER:-}" ]; then getent passwd "$SUDO_USER" | cut -d: -f6; fi
}
home_dotfolders=(.local .cache .config .cmake .pip .ipython .matplotlib .fontconfig .fonts
                 .python_history .pydistutils.cfg .pypirc .Xauthority .mpi4py .openmpi)

# find ROOT... with the excluded paths pruned; one line per entry: CLASS<TAB>PATH<TAB>META
stat_entries() {
  local class=$1; shift
  local roots=() r prune=(-path /nonexistent.ellipack)
  for r in "$@"; do [ -e "$r" ] || [ -L "$r" ] && roots+=("$r"); done
  [ ${#roots[@]} -gt 0 ] || return 0
  for r in "${excludes[@]}"; do prune+=(-o -path "$r"); done
  find "${roots[@]}" \( "${prune[@]}" \) -prune -o \
    \( -type d -printf "$class\t%p\td %m %U\n" \) -o -printf "$class\t%p\t%y %s %T@ %m %U %l\n" 2>/dev/null
}

record() {
  local h d
  {
    dpkg-query -W -f='#pkg\t${Package}:${Architecture}\t${Version}\t${db:Status-Status}\n' |
      awk -F'\t' '$4 == "installed"'
    if [ -d /etc/apt ]; then
      find /etc/apt ! -type f -printf 'exact\t%p\t%y %m %U %l\n'
      find /etc/apt -type f -print0 | xargs -0 -r sha256sum |
        awk '{h = $1; p = substr($0, 67); print "exact\t" p "\tf " h}'
    fi
    stat_entries local /usr/local
    stat_entries dpkg /usr/lib/python3 /usr/lib/python3.11 /usr/lib/*/yade-*
    stat_entries aptstate /var/lib/apt/lists
    for h in $(homes | sort -u); do
      [ -d "$h" ] || continue
      local dots=()
      for d in "${home_dotfolders[@]}" .yade*; do dots+=("$h/$d"); done
      stat_entries home "${dots[@]}"
      find "$h" -mindepth 1 -maxdepth 1 -printf 'homeroot\t%p\t%y\n'
    done
  } | LC_ALL=C sort -u >"$1"
}

compare() {
  local before=$1 after=$2 allowed n_new
  allowed=$(mktemp)
  # packages installed or upgraded during the run, and the files they own
  n_new=$(LC_ALL=C comm -13 <(grep '^#pkg' "$before") <(grep '^#pkg' "$after") | wc -l)
  LC_ALL=C comm -13 <(grep '^#pkg' "$before") <(grep '^#pkg' "$after") | cut -f2 |
    xargs -r dpkg-query -L 2>/dev/null | grep '^/' >"$allowed"
  local n_gone
  n_gone=$(LC_ALL=C comm -23 <(grep '^#pkg' "$before" | cut -f2) <(grep '^#pkg' "$after" | cut -f2) | wc -l)
  echo "footprint: $n_new Debian packages installed or upgraded, $n_gone removed"
  LC_ALL=C comm -13 <(grep '^#pkg' "$before") <(grep '^#pkg' "$after") | cut -f2,3 | sed 's/^/footprint:   + /; s/\t/ /'
  LC_ALL=C awk -F'\t' -v n_new="$n_new" -v n_gone="$n_gone" '
    FILENAME == ARGV[1] { own[$0] = 1; next }
    $1 == "#pkg" { next }
    { k = $1 "\t" $2; cls[k] = $1; path[k] = $2 }
    FILENAME == ARGV[2] { b[k] = $3; next }
    FILENAME == ARGV[3] { a[k] = $3; next }
    function pycache_ok(p,   src, dir) {       # Debian byte-code of a package file
      if (p !~ /^\/usr\/lib\/python3(\.11)?\//) return 0
      if (p ~ /\/__pycache__$/) { dir = p; sub(/\/__pycache__$/, "", dir); return dir in own }
      if (p !~ /\/__pycache__\/[^\/]+\.cpython-[0-9]+(\.opt-[12])?\.pyc$/) return 0
      src = p; sub(/\/__pycache__\//, "/", src); sub(/\.cpython-[0-9]+(\.opt-[12])?\.pyc$/, ".py", src)
      return src in own
    }
    function judge(sign, class, p, meta) {
      if (class == "exact" || class == "home" || class == "homeroot") return 0
      if (class == "aptstate") return n_new > 0
      if (class == "local") return sign == "+" && meta ~ /^d / && n_new > 0
      if (class == "dpkg") return (p in own) || pycache_ok(p)
      return 0
    }
    function report(sign, k, meta) {
      if (judge(sign, cls[k], path[k], meta)) { ok[cls[k]]++; return }
      bad++; printf "1\t%s\tfootprint: UNEXPECTED %s %-8s %s  (%s)\n", path[k], sign, cls[k], path[k], meta
    }
    END {
      for (k in a) if (!(k in b)) report("+", k, a[k]); else if (a[k] != b[k]) report("~", k, b[k] " -> " a[k])
      for (k in b) if (!(k in a)) report("-", k, b[k])
      for (c in ok) printf "2\t%s\tfootprint: %d changes in %s come from the installed Debian packages\n", c, ok[c], c
      if (n_gone > 0) { print "3\t\tfootprint: UNEXPECTED: Debian packages were removed"; bad++ }
      if (bad) { printf "3\t\tfootprint: FAILED: %d unexpected changes outside the checkout\n", bad; exit 1 }
      print "3\t\tfootprint: ok: nothing changed outside the checkout beyond the Debian packages"
    }' "$allowed" "$before" "$after" | LC_ALL=C sort -t"$(printf '\t')" -k1,1 -k2,2 | cut -f3-
  local rc=${PIPESTATUS[0]}
  rm -f "$allowed"
  return $rc
}

case "${1:-}" in
  --record) record "$2" ;;
  --compare) compare "$2" "$3" ;;
  ""|-h|--help) sed -n '2,27p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 2 ;;
  *)
    mkdir -p "$out"
    record "$out/before.txt"
    echo "footprint: recorded $(grep -vc '^#pkg' "$out/before.txt") entries before: $*"
    "$@"
    rc=$?
    record "$out/after.txt"
    compare "$out/before.txt" "$out/after.txt" | tee "$out/report.txt"
    frc=${PIPESTATUS[0]}
    if [ $rc != 0 ]; then echo "footprint: the command failed (exit $rc)" >&2; exit $rc; fi
    exit $frc ;;
esac
