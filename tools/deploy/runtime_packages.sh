#!/usr/bin/env bash
# Lists the Debian packages that executables need at run time, one name a line (sorted): the
# packages that own the executables' shared libraries (ldd, all of them, transitively) and, for an
# executable that belongs to a package itself (e.g. /usr/bin/fast-discovery-server), that package.
# Used by deploy/docker/Dockerfile's builder stage to make the runtime stage's package list:
#   tools/deploy/runtime_packages.sh build/bin/* /usr/bin/fast-discovery-server > packages.txt
# Fails when a library is not found or belongs to no package (it would be missing at run time).
set -euo pipefail
(($#)) || { echo "usage: $0 EXECUTABLE..." >&2; exit 2; }

bad=0
files=()   # the executables owned by packages, and every library
for exe in "$@"; do
  [ -x "$exe" ] && [ -f "$exe" ] || { echo "runtime_packages: $exe is not an executable file" >&2; bad=1; continue; }
  case $(readlink -f "$exe") in /usr/* | /bin/* | /sbin/*) files+=("$exe") ;; esac
  out=$(ldd "$exe" 2>&1) || { echo "runtime_packages: ldd $exe failed: $out" >&2; bad=1; continue; }
  if grep -q 'not found' <<<"$out"; then
    echo "runtime_packages: $exe: $(grep 'not found' <<<"$out" | tr -s ' \t' ' ')" >&2; bad=1
  fi
  # "libx.so.1 => /path (0x...)" and the loader's "/lib64/ld-linux-x86-64.so.2 (0x...)"; not linux-vdso.
  mapfile -t -O "${#files[@]}" files < <(awk '$2 == "=>" && $3 ~ /^\// {print $3} $1 ~ /^\// {print $1}' <<<"$out")
done
((bad == 0)) || exit 1
mapfile -t files < <(printf '%s\n' "${files[@]}" | sort -u)

# Each file's spellings: as given and resolved, and (usrmerge: a package may ship a file under /lib
# that ldd finds as /usr/lib, or the other way round) with /usr/lib <-> /lib, /usr/bin <-> /bin.
spell() {
  local p
  for p in "$1" "$(readlink -f "$1")"; do
    printf '%s\n' "$p" "${p/#\/usr\/lib\//\/lib\/}" "${p/#\/lib\//\/usr\/lib\/}" "${p/#\/usr\/bin\//\/bin\/}" "${p/#\/bin\//\/usr\/bin\/}"
  done | sort -u
}
declare -A owner=()
mapfile -t all < <(for f in "${files[@]}"; do spell "$f"; done | sort -u)
# One dpkg -S for them all (one call per path takes minutes): "pkg1, pkg2:arch: /path".
while IFS= read -r line; do
  [[ $line == diversion* ]] && continue
  path=${line##*: }
  pkg=${line%%: /*}
  pkg=${pkg%%,*}
  owner[$path]=${pkg%%:*}
done < <(dpkg -S "${all[@]}" 2>/dev/null || true)

declare -A pkgs=()
for f in "${files[@]}"; do
  p=""
  while read -r s; do [ -n "${owner[$s]:-}" ] && { p=${owner[$s]}; break; }; done < <(spell "$f")
  if [ -n "$p" ]; then pkgs[$p]=1; else echo "runtime_packages: $f belongs to no package" >&2; bad=1; fi
done
((bad == 0)) || exit 1
printf '%s\n' "${!pkgs[@]}" | sort
