#!/usr/bin/env bash
# Checks that tools/setup.sh installs every Debian package the build and the tests use, so that
# a fresh Debian 12 machine gets them all from setup.sh. It maps to Debian packages (dpkg -S):
#   - the config file of every find_package in BUILD_DIR/CMakeCache.txt (<Pkg>_DIR under /usr),
#   - the shared libraries that the built executables (the tests, the paplan tool) load directly,
#   - the tools the tests run: the shell, cmake and ctest, the C++ compiler and make of the
#     install-consumer build, and what this script itself runs.
# Each package must be in setup.sh's packages=(...) list, unless the base system already has it
# (an Essential package or what they depend on). A file under /usr (not /usr/local) that no
# package owns fails too: setup.sh could not reproduce it. Exit 1 names every missing package.
#
# A cross build (tools/setup.sh --arch arm64; PAPLAN_SYSROOT in the cache) is checked the same way
# on both sides: what it finds and loads in the sysroot against setup.sh's arm64_packages=(...),
# mapped through the sysroot's file list (var/lib/paplan-sysroot/files), and the tools it runs on
# this machine (the cross compiler, the emulator) against cross_packages=(...).
#
#   tools/check_packages.sh BUILD_DIR [SETUP_SH]
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${1:?usage: check_packages.sh BUILD_DIR [SETUP_SH]}"
setup_sh="${2:-$root/tools/setup.sh}"
cache="$build_dir/CMakeCache.txt"
[ -f "$cache" ] || { echo "check_packages: no $cache (configure first: tools/setup.sh)" >&2; exit 2; }
[ -f "$setup_sh" ] || { echo "check_packages: no $setup_sh" >&2; exit 2; }

sysroot="$(sed -n 's|^PAPLAN_SYSROOT:[A-Z]*=||p' "$cache" | head -n1)"
if [ -n "$sysroot" ]; then
  sysroot_files="$sysroot/var/lib/paplan-sysroot/files"
  [ -f "$sysroot_files" ] || { echo "check_packages: no $sysroot_files (make the sysroot: tools/setup.sh --arch arm64)" >&2; exit 2; }
fi

# A NAME=( ... ) list of setup.sh, comments dropped, into the associative array OUT.
read_list() {  # read_list NAME OUT
  local -n out="$2"
  local line p in_list=0 done_list
  while IFS= read -r line; do
    line="${line%%#*}"
    if ((in_list == 0)); then
      [[ "$line" =~ ^$1=\( ]] || continue
      in_list=1
      line="${line#"$1"=(}"
    fi
    done_list=0
    if [[ "$line" == *")"* ]]; then line="${line%%)*}"; done_list=1; fi
    for p in $line; do out[$p]=1; done
    ((done_list)) && break
  done <"$setup_sh"
  ((${#out[@]})) || { echo "check_packages: no $1=(...) list in $setup_sh" >&2; exit 2; }
}
# listed: this machine's packages; listed_target: the sysroot's (a cross build only).
declare -A listed=() listed_target=()
if [ -n "$sysroot" ]; then
  read_list cross_packages listed
  read_list arm64_packages listed_target
else
  read_list packages listed
fi

# The base system: the installed Essential packages and everything they (pre-)depend on (the
# first alternative of each dependency, as apt picks it).
declare -A base=() deps=()
queue=()
sep=$'\x1f'  # not whitespace: an empty field must stay a field
while IFS="$sep" read -r status pkg essential depends; do
  [ "$status" = "ii " ] || continue
  deps[$pkg]="$depends"
  if [ "$essential" = "yes" ]; then base[$pkg]=1; queue+=("$pkg"); fi
done < <(dpkg-query -W -f="\${db:Status-Abbrev}$sep\${Package}$sep\${Essential}$sep\${Pre-Depends}, \${Depends}\n")
while ((${#queue[@]})); do
  pkg="${queue[-1]}"
  unset 'queue[-1]'
  IFS=',' read -ra ds <<<"${deps[$pkg]:-}"
  for d in "${ds[@]}"; do
    d="${d%%|*}"
    d="${d%%(*}"
    d="${d%%:*}"
    d="${d//[[:space:]]/}"
    [ -n "$d" ] && [ -z "${base[$d]:-}" ] || continue
    base[$d]=1
    queue+=("$d")
  done
done

# The files to map: files[i] with why[i]; mapped at the end with one dpkg-query call. A file in
# the sysroot goes to target_files (its path inside the sysroot) instead.
files=() whys=() target_files=() target_whys=()
declare -A seen=()
need_file() {  # need_file FILE WHY
  if [ -n "$sysroot" ] && [[ "$1" == "$sysroot"/* ]]; then
    [ -z "${seen[$1]:-}" ] || return 0
    seen[$1]=1
    target_files+=("$1")
    target_whys+=("$2")
    return 0
  fi
  case "$1" in
    /usr/local/*) return 0 ;;  # not from Debian (the CUDA toolkit, for one): not setup.sh's
    /usr/* | /bin/* | /lib/* | /lib64/* | /sbin/* | /etc/*) ;;
    *) return 0 ;;
  esac
  [ -z "${seen[$1]:-}" ] || return 0
  seen[$1]=1
  files+=("$1")
  whys+=("$2")
}

# 1. find_package: every <Pkg>_DIR holding a config file.
while IFS= read -r entry; do
  name="${entry%%_DIR:*}"
  dir="${entry#*=}"
  [ -d "$dir" ] || continue
  config=""
  for f in "$dir/${name}Config.cmake" "$dir/${name,,}-config.cmake"; do
    if [ -f "$f" ]; then config="$f"; break; fi
  done
  [ -n "$config" ] || continue
  need_file "$(realpath "$config")" "find_package($name): $config"
done < <(grep -E '^[A-Za-z0-9_.+-]+_DIR:[A-Z]+=' "$cache")

# 2. The shared libraries the built executables load directly (NEEDED), resolved by ldd. No
# RPATH points into /usr, so a soname resolves the same for every executable: ldd runs only for
# an executable with a soname not seen before.
declare -A so_path=()
while IFS= read -r -d '' exe; do
  readelf -h "$exe" >/dev/null 2>&1 || continue  # not an ELF file
  mapfile -t sonames < <(readelf -d "$exe" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
  if [ -n "$sysroot" ]; then
    # A cross build's executables cannot run here (ldd): the loader's directories of the sysroot.
    for so in "${sonames[@]}"; do
      [ -z "${so_path[$so]:-}" ] || continue
      for d in lib/aarch64-linux-gnu usr/lib/aarch64-linux-gnu lib usr/lib; do
        if [ -e "$sysroot/$d/$so" ]; then so_path[$so]="$sysroot/$d/$so"; break; fi
      done
      [ -n "${so_path[$so]:-}" ] || { echo "check_packages: $exe needs $so, which is not in $sysroot" >&2; exit 1; }
      need_file "${so_path[$so]}" "$so, loaded by ${exe#"$build_dir"/}"
    done
    continue
  fi
  ldd_out=""
  for so in "${sonames[@]}"; do
    if [ -z "${so_path[$so]:-}" ]; then
      [ -n "$ldd_out" ] || ldd_out="$(ldd "$exe")"
      so_re="${so//./\\.}"
      # "libx.so.1 => /path (0x...)", or for the dynamic loader "/lib64/ld-linux-x86-64.so.2 (0x...)".
      so_path[$so]="$(sed -n -e "s|^[[:space:]]*$so_re => \(/[^ ]*\) .*|\1|p" \
                             -e "s|^[[:space:]]*\(/[^ ]*/$so_re\) (.*|\1|p" <<<"$ldd_out" | head -n1)"
      if [ -z "${so_path[$so]}" ]; then
        echo "check_packages: $exe needs $so, which ldd does not find" >&2
        exit 1
      fi
      need_file "${so_path[$so]}" "$so, loaded by ${exe#"$build_dir"/}"
    fi
  done
done < <(find "$build_dir" -path "$build_dir/CMakeFiles" -prune -o -type f -perm -u+x -print0 | sort -z)

# 3. The tools: what the tests and this script run.
cache_value() { sed -n "s|^$1:[A-Z]*=||p" "$cache" | head -n1; }
tools=(bash sh cmake ctest dpkg-query readelf grep sed find realpath mktemp)
[ -n "$sysroot" ] || tools+=(ldd)
for t in "${tools[@]}"; do
  path="$(command -v "$t")" || { echo "check_packages: $t is not installed" >&2; exit 1; }
  need_file "$path" "the tests run $t"
done
for var in CMAKE_CXX_COMPILER CMAKE_MAKE_PROGRAM; do
  path="$(cache_value "$var")"
  [ -n "$path" ] && need_file "$path" "$var ($path), for the install-consumer build"
done
if [ -n "$sysroot" ]; then
  # A toolchain file sets the compiler outside the cache: CMake records it per language.
  compiler="$(sed -n 's|^set(CMAKE_CXX_COMPILER "\(.*\)")$|\1|p' "$build_dir"/CMakeFiles/*/CMakeCXXCompiler.cmake | head -n1)"
  [ -n "$compiler" ] && need_file "$compiler" "the cross compiler ($compiler)"
  qemu="$(cache_value PAPLAN_QEMU_AARCH64)"
  [ -n "$qemu" ] && need_file "$qemu" "the emulator that runs the tests ($qemu)"
fi

# The paths that may name a file's package: the file, its merged-/usr twin (/bin/x is /usr/bin/x
# on Debian 12), then the same for each symlink it leads through (/usr/bin/c++ ->
# /etc/alternatives/c++ -> /usr/bin/g++): the first one a package owns names it.
chain_of() {
  local path="$1" hop target
  for hop in 1 2 3 4 5 6 7 8; do
    echo "$path"
    if [[ "$path" == /usr/* ]]; then echo "${path#/usr}"; else echo "/usr$path"; fi
    [ -L "$path" ] || return 0
    target="$(readlink "$path")"
    [[ "$target" == /* ]] || target="$(dirname "$path")/$target"
    path="$target"
  done
}
declare -A chains=() owner=()
all_paths=()
for f in "${files[@]}"; do
  chains[$f]="$(chain_of "$f")"
  mapfile -t -O "${#all_paths[@]}" all_paths <<<"${chains[$f]}"
done
# "pkg[:arch][, pkg2...]: /path" per owned path; "diversion by ..." lines are not owners.
while IFS= read -r line; do
  [[ "$line" == "diversion by"* ]] && continue
  path="/${line#*: /}"
  pkg="${line%%: /*}"
  pkg="${pkg%%,*}"
  owner[$path]="${pkg%%:*}"
done < <(dpkg-query -S "${all_paths[@]}" 2>/dev/null || true)

declare -A needed=()
unowned=()
for i in "${!files[@]}"; do
  pkg=""
  while IFS= read -r p; do
    if [ -n "${owner[$p]:-}" ]; then pkg="${owner[$p]}"; break; fi
  done <<<"${chains[${files[$i]}]}"
  if [ -z "$pkg" ]; then
    unowned+=("${files[$i]} (${whys[$i]})")
  elif [ -z "${needed[$pkg]:-}" ]; then
    needed[$pkg]="${whys[$i]}"
  fi
done

missing=()
for pkg in "${!needed[@]}"; do
  [ -n "${listed[$pkg]:-}" ] || [ -n "${base[$pkg]:-}" ] || missing+=("$pkg")
done
status=0
if ((${#missing[@]})); then
  echo "check_packages: $setup_sh does not install these packages:" >&2
  for pkg in $(printf '%s\n' "${missing[@]}" | sort); do echo "  $pkg  (${needed[$pkg]})" >&2; done
  status=1
fi

# The sysroot's files, each by its path inside the sysroot, then by where its symlinks lead.
declare -A needed_target=()
if [ -n "$sysroot" ]; then
  declare -A target_owner=()
  while IFS=$'\t' read -r path pkg; do target_owner[$path]="$pkg"; done <"$sysroot_files"
  missing_target=()
  for i in "${!target_files[@]}"; do
    f="${target_files[$i]}"
    pkg="${target_owner[${f#"$sysroot"}]:-}"
    [ -n "$pkg" ] || pkg="${target_owner[$(realpath -m "$f" | sed "s|^$sysroot||")]:-}"
    if [ -z "$pkg" ]; then
      unowned+=("$f (${target_whys[$i]})")
    elif [ -z "${needed_target[$pkg]:-}" ]; then
      needed_target[$pkg]="${target_whys[$i]}"
      [ -n "${listed_target[$pkg]:-}" ] || missing_target+=("$pkg")
    fi
  done
  if ((${#missing_target[@]})); then
    echo "check_packages: $setup_sh's arm64_packages do not name these arm64 packages:" >&2
    for pkg in $(printf '%s\n' "${missing_target[@]}" | sort); do echo "  $pkg  (${needed_target[$pkg]})" >&2; done
    status=1
  fi
fi
if ((${#unowned[@]})); then
  echo "check_packages: files under /usr that no Debian package owns:" >&2
  printf '  %s\n' "${unowned[@]}" >&2
  status=1
fi
if ((status == 0)); then
  echo "check_packages: ${#needed[@]} packages used, each in $(basename "$setup_sh")'s list or the base system:"
  for pkg in $(printf '%s\n' "${!needed[@]}" | sort); do
    if [ -n "${listed[$pkg]:-}" ]; then where="listed"; else where="base system"; fi
    echo "  $pkg  [$where]  ${needed[$pkg]}"
  done
  if [ -n "$sysroot" ]; then
    echo "check_packages: ${#needed_target[@]} arm64 packages used in $sysroot, each in arm64_packages:"
    for pkg in $(printf '%s\n' "${!needed_target[@]}" | sort); do echo "  $pkg:arm64  ${needed_target[$pkg]}"; done
  fi
fi
exit "$status"
