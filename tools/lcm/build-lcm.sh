#!/usr/bin/env bash
# Builds the project's liblcm: Debian's LCM 1.3.1 source with tools/lcm/patches applied, the C
# library only, static. Usage: tools/lcm/build-lcm.sh native|aarch64 OUTDIR
#   OUTDIR/include/lcm/*.h   the public headers (unchanged by the patches)
#   OUTDIR/lib/liblcm.a      the library; link it with glib-2.0 and gthread-2.0
#   OUTDIR/share/lcm/        LGPL-2.1 text, the patches applied, build flags
#   OUTDIR/.stamp            hash of everything the build depends on: a rerun with the same
#                            inputs returns at once
# The source is fetched once into build/lcm/cache with a private apt configuration (deb-src
# lines derived from the system's own sources; /etc/apt is only read) and checked against the
# pinned SHA-256. CC overrides the compiler; SYSROOT the aarch64 sysroot (glib headers).
set -euo pipefail

top=$(cd "$(dirname "$0")/../.." && pwd)
here=$top/tools/lcm
arch=${1:-}
out=${2:-}
[[ ($arch == native || $arch == aarch64) && -n $out ]] ||
  { echo "usage: build-lcm.sh native|aarch64 OUTDIR" >&2; exit 2; }
mkdir -p "$out"
out=$(cd "$out" && pwd)

# The source package the patches are made against (the system's liblcm1 is built from it).
src_pkg=lcm
src_ver=1.3.1+repack1-3
orig=lcm_1.3.1+repack1.orig.tar.gz
orig_sha256=abf293e54aff3d073cb4f9d4d5a261eab0e5ffea02e13fd601715c11612b85e8
dsc=lcm_${src_ver}.dsc
dsc_sha256=9514a6b3c3f7415b2a113b55f77f46d18b6bd234a8f304f402e213a6712efa25
# liblcm_la_SOURCES of lcm/Makefile.am (headers aside).
srcs=(lcm.c lcm_udpm.c lcm_file.c lcm_memq.c lcm_mpudpm.c lcm_tcpq.c ringbuffer.c udpm_util.c
      eventlog.c lcmtypes/channel_to_port_t.c lcmtypes/channel_port_map_update_t.c)
headers=(eventlog.h lcm.h lcm_coretypes.h lcm-cpp.hpp lcm-cpp-impl.hpp)

say() { printf 'build-lcm: %s\n' "$*" >&2; }
die() { say "error: $*"; exit 1; }

if [[ $arch == native ]]; then
  cc=${CC:-gcc}; ar=${AR:-ar}
  glib_cflags=$(pkg-config --cflags glib-2.0) ||
    die "pkg-config finds no glib-2.0 (Debian: libglib2.0-dev)"
else
  cc=${CC:-aarch64-linux-gnu-gcc}; ar=${AR:-aarch64-linux-gnu-ar}
  sysroot=${SYSROOT:-$top/build/sysroot-aarch64}
  [[ -d $sysroot/usr/lib/aarch64-linux-gnu/pkgconfig ]] ||
    die "no aarch64 sysroot at $sysroot (tools/deps.sh builds it)"
  pc() { PKG_CONFIG_SYSROOT_DIR=$sysroot \
    PKG_CONFIG_LIBDIR=$sysroot/usr/lib/aarch64-linux-gnu/pkgconfig:$sysroot/usr/share/pkgconfig \
    pkg-config "$@"; }
  # --cflags also wants glib's Requires.private (libpcre2-8.pc), which the sysroot lacks
  # (libpcre2-dev:arm64 is not unpacked): then glib-2.0.pc's own Cflags, from its variables.
  if ! glib_cflags=$(pc --cflags glib-2.0 2>/dev/null); then
    inc=$(pc --variable=includedir glib-2.0) && lib=$(pc --variable=libdir glib-2.0) ||
      die "no glib-2.0.pc in $sysroot"
    glib_cflags="-I$inc/glib-2.0 -I$lib/glib-2.0/include"
  fi
fi
command -v "$cc" >/dev/null || die "compiler $cc not found"
# Debian's hardening flags for the library; the caps are the patches' defaults (lcm_limits.h).
cflags="-std=gnu99 -O2 -g -fPIC -fstack-protector-strong -D_FORTIFY_SOURCE=2 -Wall \
  -Wno-deprecated-declarations -DGLIB_DISABLE_DEPRECATION_WARNINGS -D_FILE_OFFSET_BITS=64"

# Fast path: everything the result depends on, hashed.
inputs=$( { echo "$arch $cc $("$cc" -dumpfullversion -dumpmachine | tr '\n' ' ') $cflags $glib_cflags"
            echo "$src_ver $orig_sha256"
            cat "$here/build-lcm.sh" "$here/patches/series"
            while read -r p; do [[ -z $p || $p == \#* ]] || cat "$here/patches/$p"; done \
              <"$here/patches/series"; } | sha256sum | cut -d' ' -f1)
if [[ -f $out/.stamp && $(cat "$out/.stamp") == "$inputs" && -f $out/lib/liblcm.a ]]; then
  exit 0
fi

# One build per OUTDIR at a time (make runs the sanitizer and native trees in turn, a user may
# run two makes); the cache has a lock of its own.
exec 9>"$out/.lock"
flock 9
[[ -f $out/.stamp && $(cat "$out/.stamp") == "$inputs" && -f $out/lib/liblcm.a ]] && exit 0
t0=$(date +%s.%N)

# ---- fetch (once) ------------------------------------------------------------------------
cache=$top/build/lcm/cache
mkdir -p "$cache"
check() { [[ -f $cache/$1 ]] && echo "$2  $cache/$1" | sha256sum -c --status; }
fetch() {
  local apt=$cache/apt
  mkdir -p "$apt/lists/partial" "$apt/archives/partial"
  # deb-src twins of the system's deb entries, one-line format (deb822 .sources and .list).
  {
    for f in /etc/apt/sources.list.d/*.sources; do
      [[ -f $f ]] || continue
      awk '
        function flush() {
          if (types ~ /(^| )deb( |$)/ && enabled != "no" && uris != "" && suites != "") {
            n = split(uris, u, " "); m = split(suites, s, " ")
            opt = signed != "" ? "[signed-by=" signed "] " : ""
            for (i = 1; i <= n; i++) for (j = 1; j <= m; j++)
              print "deb-src " opt u[i] " " s[j] " " comps
          }
          types = uris = suites = comps = signed = enabled = ""
        }
        /^#/ { next }
        /^[ \t]*$/ { flush(); next }
        { key = tolower($1); sub(/:$/, "", key); $1 = ""; sub(/^ +/, "")
          if (key == "types") types = $0; else if (key == "uris") uris = $0
          else if (key == "suites") suites = $0; else if (key == "components") comps = $0
          else if (key == "signed-by") signed = $0; else if (key == "enabled") enabled = tolower($0) }
        END { flush() }' "$f"
    done
    for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
      if [[ -f $f ]]; then sed -n 's/^[ \t]*deb[ \t]\+/deb-src /p' "$f"; fi
    done
  } | sort -u >"$apt/sources.list"
  [[ -s $apt/sources.list ]] || die "no Debian 'deb' entry in /etc/apt to derive deb-src from"
  local opts=(-o "Dir::Etc::sourcelist=$apt/sources.list" -o Dir::Etc::sourceparts=-
              -o "Dir::State::Lists=$apt/lists" -o "Dir::Cache=$apt")
  (( EUID == 0 )) && opts+=(-o APT::Sandbox::User=root)  # the private dirs are root's
  say "fetching source $src_pkg $src_ver (private apt lists in $apt)"
  apt-get "${opts[@]}" -qq update || die "apt-get update (private sources $apt/sources.list) failed"
  local uris
  uris=$(apt-get "${opts[@]}" -qq source --print-uris "$src_pkg=$src_ver") ||
    die "apt-get source --print-uris $src_pkg=$src_ver failed"
  local f sha
  for f in "$dsc" "$orig"; do
    # 'URI' NAME SIZE SHA256:HASH, from the signed Sources index
    read -r uri sha < <(awk -v f="$f" '$2 == f { gsub("\047", "", $1); print $1, $4 }' <<<"$uris")
    [[ -n ${uri:-} ]] || die "$f is not in the Sources index"
    /usr/lib/apt/apt-helper "${opts[@]}" download-file "$uri" "$cache/$f.part" "$sha" >/dev/null ||
      die "download of $f failed"
    mv "$cache/$f.part" "$cache/$f"
  done
}
if ! check "$orig" "$orig_sha256" || ! check "$dsc" "$dsc_sha256"; then
  exec 8>"$cache/.lock"; flock 8
  check "$orig" "$orig_sha256" && check "$dsc" "$dsc_sha256" || fetch
  check "$orig" "$orig_sha256" || die "$orig does not match its pinned SHA-256"
  check "$dsc" "$dsc_sha256" || die "$dsc does not match its pinned SHA-256"
  grep -q " $orig_sha256 [0-9]* $orig\$" "$cache/$dsc" || die "$dsc does not list $orig"
fi

# ---- unpack, patch -----------------------------------------------------------------------
# The .dsc's debian.tar.xz (Debian's packaging: Java 17, no Python 2, no epydoc) is not
# needed for the C library, whose sources are the .orig tarball's: unpacked as dpkg-source
# would, then the series applied in order, as quilt would.
src=$out/src
rm -rf "$src"; mkdir -p "$src"
tar -xzf "$cache/$orig" -C "$src" --strip-components=1
while read -r p; do
  [[ -z $p || $p == \#* ]] && continue
  patch -d "$src" -p1 -s --no-backup-if-mismatch <"$here/patches/$p" || die "patch $p does not apply"
done <"$here/patches/series"

# ---- compile -----------------------------------------------------------------------------
obj=$out/obj
rm -rf "$obj"; mkdir -p "$obj"
log=$out/build.log
: >"$log"
export cc cflags glib_cflags src obj log
# shellcheck disable=SC2016
printf '%s\n' "${srcs[@]}" | xargs -P "$(nproc)" -I{} bash -c '
  n=$(basename {} .c)
  # shellcheck disable=SC2086
  $cc $cflags $glib_cflags -I"$src/lcm" -c "$src/lcm/{}" -o "$obj/$n.o" 2>"$log.$n" ||
    { echo "build-lcm: compiling {} failed:" >&2; cat "$log.$n" >&2; exit 255; }' ||
  die "compile failed (see above)"
cat "$log".* >>"$log" 2>/dev/null || true; rm -f "$log".*
mkdir -p "$out/lib" "$out/include/lcm" "$out/share/lcm"
rm -f "$out/lib/liblcm.a"
"$ar" rcs "$out/lib/liblcm.a" "$obj"/*.o
for h in "${headers[@]}"; do install -m 644 "$src/lcm/$h" "$out/include/lcm/$h"; done
install -m 644 "$src/COPYING" "$out/share/lcm/COPYING.LGPL-2.1"
cp "$here/patches/series" "$here"/patches/*.patch "$out/share/lcm/"
echo "$cc $cflags" >"$out/share/lcm/cflags"
echo "$inputs" >"$out/.stamp"
dt=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}')
warn=$(grep -c 'warning:' "$log" || true)
say "liblcm $src_ver + $(grep -cv '^#\|^$' "$here/patches/series") patches for $arch in $out" \
    "(${dt} s, $warn compiler warnings in $log)"
