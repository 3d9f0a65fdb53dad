#!/usr/bin/env bash
# Installs the controller's programs from a build tree (tools/deploy/README.md). make install and
# make deb (tools/deploy/deb.sh) call it; it builds nothing.
#
#   install.sh --tree DIR --version V [--prefix P] [--sysconfdir S] [--destdir D] [--deb]
#              [--strip TOOL] [--run CMD]
#     --tree DIR      the build tree: build (native) or build/aarch64
#     --version V     the version (git describe): hyq-log's launcher, the pkg-config file
#     --prefix P      default /usr/local
#     --sysconfdir S  default P/etc, /etc for P = /usr
#     --destdir D     staging root (DESTDIR): files go to D/P/..., the paths in them stay P/...
#     --deb           the Debian package's set: no hyq-canrec, no development files; the
#                     systemd unit and /etc/default/hyqctl (under D/lib/systemd, D/etc/default)
#     --strip TOOL    strip the programs with TOOL (the package's programs carry no symbols)
#     --run CMD       how to run the tree's programs (qemu-aarch64 ... for the aarch64 tree): the
#                     config is `hyqctl --print-config`, the man pages are made from --help
# Installed (P = prefix, L = P/lib, S = sysconfdir):
#   P/bin/          hyqctl hyq-gait hyq-log hyq-grade hyq-canmon hyq-canrec can-up
#   S/hyqctl.conf   hyqctl --print-config (every key documented, the defaults); an existing one
#                   is kept and the new one written beside it as hyqctl.conf.new
#   P/share/hyqctl/python/   hyq-log (hyqlog) and the generated LCM types (hyq, with the .lcm)
#   P/share/hyqctl/viewer/   hyq-log view's page, its bundle (if make viewer ran), the robot's dimensions
#   P/share/man/man1/        a page per program, from its --help
#   development: P/include/hyq/ (the generated C types, lcm_types/hyq_channels.h,
#   lcm_types/hyq_lcm_url.h, LCM's headers), L/hyq/libhyqlcm.a and the project's patched
#   static L/hyq/liblcm.a, L/pkgconfig/hyq-lcm.pc, P/share/hyqctl/lcm/*.lcm
set -euo pipefail

top=$(cd "$(dirname "$0")/../.." && pwd)
tree='' version='' prefix=/usr/local sysconfdir='' destdir='' deb=0 strip='' run=''
die() { echo "install: $*" >&2; exit 2; }
while (( $# )); do
  case $1 in
    --tree) tree=${2:?}; shift;;
    --version) version=${2:?}; shift;;
    --prefix) prefix=${2:?}; shift;;
    --sysconfdir) sysconfdir=${2:?}; shift;;
    --destdir) destdir=${2-}; shift;;
    --deb) deb=1;;
    --strip) strip=${2:?}; shift;;
    --run) run=${2-}; shift;;
    -h|--help) sed -n '2,27p' "$0" | sed 's/^# \{0,1\}//'; exit 0;;
    *) die "unknown option '$1' (install.sh --help)";;
  esac
  shift
done
[[ -n $tree && -n $version ]] || die "--tree and --version are required"
[[ $prefix == /* ]] || die "--prefix '$prefix': must be an absolute path"
[[ -z $destdir || $destdir == /* ]] || destdir=$(pwd)/$destdir
[[ -n $sysconfdir ]] || { [[ $prefix == /usr ]] && sysconfdir=/etc || sysconfdir=$prefix/etc; }
tree=$(cd "$tree" && pwd)
bin=$tree/bin
datadir=$prefix/share/hyqctl
libdir=$prefix/lib

progs=(hyqctl hyq-gait hyq-canmon hyq-grade)
(( deb )) || progs+=(hyq-canrec)
for p in "${progs[@]}" can-up; do
  [[ -x $bin/$p ]] || die "$bin/$p is not built (make$([[ $tree == */aarch64 ]] && echo ' cross'))"
done
pydir=$top/build/python/hyq
[[ -f $pydir/.stamp ]] || die "$pydir is not generated (make, in the native tree)"

D=$destdir
mkdir -p "$D$prefix/bin" "$D$sysconfdir" "$D$datadir/python/hyqlog" "$D$datadir/python/hyq/lcm" \
         "$D$prefix/share/man/man1"

# Programs: the ELF ones (stripped for the package), can-up (make put the version in).
for p in "${progs[@]}"; do
  install -m 0755 "$bin/$p" "$D$prefix/bin/$p"
  [[ -n $strip ]] && "$strip" --strip-unneeded --remove-section=.comment --remove-section=.note \
                      "$D$prefix/bin/$p"
done
install -m 0755 "$bin/can-up" "$D$prefix/bin/can-up"

# hyq-log: the Python package and the types, and a launcher for them. The system's Python by
# default (Debian's numpy and matplotlib for fig4); HYQ_LOG_PYTHON names another (a venv with
# mcap and lcm for the MCAP export and the live tail). No bytecode written into P/share.
install -m 0644 "$top"/tools/log/hyqlog/*.py "$D$datadir/python/hyqlog/"
install -m 0644 "$pydir"/*.py "$D$datadir/python/hyq/"
install -m 0644 "$pydir"/lcm/*.lcm "$D$datadir/python/hyq/lcm/"
# hyq-log view: the page, its bundle (make viewer; three.js inside) and the robot's dimensions
# as the source tree has them (the installed viewer reads no source file). video needs the
# source tree's playwright-core and is not installed.
mkdir -p "$D$datadir/viewer"
install -m 0644 "$top/tools/log/viewer/page.html" "$D$datadir/viewer/"
PYTHONPATH=$top/tools/log PYTHONDONTWRITEBYTECODE=1 /usr/bin/python3 -c \
  'import json, hyqlog.view as v; print(json.dumps(v.geometry_from_source(), indent=1))' \
  >"$D$datadir/viewer/geometry.json" || die "the robot's dimensions for the viewer failed"
if [[ -f $top/build/viewer/viewer.js ]]; then
  install -m 0644 "$top/build/viewer/viewer.js" "$D$datadir/viewer/"
else
  echo "install: no $top/build/viewer/viewer.js (make viewer): the installed hyq-log view will say so" >&2
fi
cat >"$D$prefix/bin/hyq-log" <<EOF
#!/bin/sh
# hyq-log: watch and analyse the HyQ controller's LCM traffic (hyq-log --help).
# HYQ_LOG_PYTHON: the Python to run it with (default /usr/bin/python3).
export HYQ_LOG_VERSION="$version"
export HYQ_GRADE="$prefix/bin/hyq-grade"
export PYTHONDONTWRITEBYTECODE=1
PYTHONPATH="$datadir/python\${PYTHONPATH:+:\$PYTHONPATH}" exec "\${HYQ_LOG_PYTHON:-/usr/bin/python3}" -m hyqlog "\$@"
EOF
chmod 0755 "$D$prefix/bin/hyq-log"

# The config: the program's own documented defaults.
conf=$D$sysconfdir/hyqctl.conf
new=$conf
[[ -e $conf ]] && new=$conf.new
$run "$bin/hyqctl" --print-config >"$new.tmp" || die "hyqctl --print-config failed"
mv "$new.tmp" "$new" && chmod 0644 "$new"
[[ $new != "$conf" ]] && echo "install: $conf exists, kept; the defaults are in $new" >&2

# Man pages from each program's --help (what it prints is the reference, docs/ has the rest).
manpage() { # NAME HELP-FILE VERSION-LINE -> stdout
  local name=$1 help=$2 ver=$3 desc
  # the first sentence of the first unindented lines after the usage
  desc=$(awk '/^ *usage:/ || /^ / || /^$/ { if (d != "") exit; next }
              { d = d (d == "" ? "" : " ") $0 } END { print d }' "$help" | sed 's/\. .*//; s/[.:]$//')
  [[ -n $desc ]] || desc="$name"
  printf '.TH %s 1 "" "%s" "HyQ controller"\n' "$(tr a-z A-Z <<<"$name" | sed 's/-/\\-/g')" "$ver"
  printf '.SH NAME\n%s \\- %s\n' "$(sed 's/-/\\-/g' <<<"$name")" "$(sed 's/\\/\\e/g; s/-/\\-/g' <<<"$desc")"
  printf '.SH DESCRIPTION\n.nf\n'
  # preformatted: backslashes escaped, lines starting with . or ' protected
  sed 's/\\/\\e/g; s/-/\\-/g; s/^\([.'"'"']\)/\\\&\1/' "$help"
  printf '.fi\n.SH SEE ALSO\nThe project'"'"'s docs/ and README.md; %s\n' \
    "$([[ $name == hyqctl ]] && echo "$sysconfdir/hyqctl.conf (every key documented)" || echo "hyqctl(1)")"
}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
for p in "${progs[@]}" can-up hyq-log; do
  case $p in
    hyq-log) PYTHONPATH=$D$datadir/python HYQ_LOG_VERSION=$version PYTHONDONTWRITEBYTECODE=1 \
               /usr/bin/python3 -m hyqlog --help >"$tmp/help";;
    can-up) bash "$bin/can-up" --help >"$tmp/help";;
    *) $run "$bin/$p" --help >"$tmp/help";;
  esac || die "$p --help failed"
  manpage "$p" "$tmp/help" "$p $version" | gzip -9n >"$D$prefix/share/man/man1/$p.1.gz"
done

if (( deb )); then
  install -D -m 0644 "$top/tools/deploy/hyqctl.service" "$D/lib/systemd/system/hyqctl.service"
  install -D -m 0644 "$top/tools/deploy/hyqctl.default" "$D/etc/default/hyqctl"
else
  # Development: the message types for a user's own program (pkg-config hyq-lcm).
  inc=$prefix/include/hyq
  mkdir -p "$D$inc/lcm_types" "$D$inc/lcm" "$D$libdir/hyq" "$D$libdir/pkgconfig" "$D$datadir/lcm"
  install -m 0644 "$top"/build/gen/lcm/hyq_*_t.h "$D$inc/"
  install -m 0644 "$top/lcm_types/hyq_channels.h" "$top/lcm_types/hyq_lcm_url.h" "$D$inc/lcm_types/"
  lcmdir=$top/build/lcm/$([[ $tree == */aarch64 ]] && echo aarch64 || echo native)
  install -m 0644 "$lcmdir"/include/lcm/*.h "$D$inc/lcm/"
  install -m 0644 "$tree/lib/libhyqlcm.a" "$D$libdir/hyq/libhyqlcm.a"
  install -m 0644 "$lcmdir/lib/liblcm.a" "$D$libdir/hyq/liblcm.a"
  install -m 0644 "$top"/lcm_types/*.lcm "$D$datadir/lcm/"
  sed -e "s|@PREFIX@|$prefix|; s|@LIBDIR@|$libdir|; s|@VERSION@|$version|" \
    "$top/tools/deploy/hyq-lcm.pc.in" >"$D$libdir/pkgconfig/hyq-lcm.pc"
  chmod 0644 "$D$libdir/pkgconfig/hyq-lcm.pc"
fi
echo "install: $(find "$D$prefix" "$D$sysconfdir" -type f 2>/dev/null | wc -l) files under ${D:-}$prefix (config ${D:-}$sysconfdir/hyqctl.conf)"
