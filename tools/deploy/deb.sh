#!/usr/bin/env bash
# Builds the Debian package hyqctl for one build tree (make deb runs it for build/ and
# build/aarch64/; tools/deploy/README.md). Builds nothing else: the tree must be built.
#
#   deb.sh --tree DIR --arch amd64|arm64 --version V --out DIR [--run CMD]
#     --version V   git describe of the tree (the package version is made from it)
#     --run CMD     how to run the tree's programs here (qemu-aarch64 ... for arm64)
# Depends: for amd64 dpkg-shlibdeps on the programs; for arm64 tools/deploy/shlibdeps_cross.py
# over the sysroot's .debs (dpkg-shlibdeps asks the host's dpkg, which has no arm64 libraries).
# liblcm is the project's static patched one, so it is no dependency. Prints the .deb's path.
set -euo pipefail

top=$(cd "$(dirname "$0")/../.." && pwd)
tree='' arch='' version='' out='' run=''
die() { echo "deb: $*" >&2; exit 2; }
while (( $# )); do
  case $1 in
    --tree) tree=${2:?}; shift;;
    --arch) arch=${2:?}; shift;;
    --version) version=${2:?}; shift;;
    --out) out=${2:?}; shift;;
    --run) run=${2-}; shift;;
    -h|--help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0;;
    *) die "unknown option '$1'";;
  esac
  shift
done
[[ -n $tree && -n $version && -n $out ]] || die "--tree, --version and --out are required"
case $arch in
  amd64) strip=strip objdump=objdump;;
  arm64) strip=aarch64-linux-gnu-strip objdump=aarch64-linux-gnu-objdump;;
  *) die "--arch must be amd64 or arm64, not '$arch'";;
esac
tree=$(cd "$tree" && pwd)
mkdir -p "$out"; out=$(cd "$out" && pwd)

# Package version: upstream has no release tags yet, so 0.0+git<commit date>.<hash>, and
# +dirty for a tree with uncommitted changes (a tag vX.Y gives X.Y, X.Y+N.g<hash> after it).
hash=${version%-dirty}; hash=${hash##*-g}
dirty=''; [[ $version == *-dirty ]] && dirty=+dirty
if [[ $version =~ ^v?([0-9][0-9.]*)(-([0-9]+)-g[0-9a-f]+)?(-dirty)?$ ]]; then
  debver=${BASH_REMATCH[1]}${BASH_REMATCH[3]:++${BASH_REMATCH[3]}.g$hash}$dirty
elif [[ $version =~ ^[0-9a-f]{4,}(-dirty)?$ ]]; then
  date=$(git -C "$top" log -1 --format=%cd --date=format:%Y%m%d 2>/dev/null || date -u +%Y%m%d)
  debver=0.0+git$date.$hash$dirty
else
  debver=0.0+unknown
fi

stage=$tree/deb-stage/hyqctl_$arch
rm -rf "$stage"
mkdir -p "$stage/DEBIAN"
"$top/tools/deploy/install.sh" --tree "$tree" --version "$version" --prefix /usr --destdir "$stage" \
  --deb --strip "$strip" --run "$run" >/dev/null

doc=$stage/usr/share/doc/hyqctl
mkdir -p "$doc"
install -m 0644 "$top/tools/deploy/copyright" "$doc/copyright"
install -m 0644 "$top/tools/deploy/README.Debian" "$doc/README.Debian"
# A native package's changelog: one entry, this build (the project's history is git's).
stamp=$(git -C "$top" log -1 --format=%cD 2>/dev/null || date -R)
maint=${DEB_MAINTAINER:-$(git -C "$top" log -1 --format='%an <%ae>' 2>/dev/null || true)}
[[ $maint == *@* ]] || die "no maintainer: set DEB_MAINTAINER='Name <address>'"
{ echo "hyqctl ($debver) unstable; urgency=medium"; echo
  echo "  * Built from the project's tree at $version (git describe)."; echo
  echo " -- $maint  $stamp"; } | gzip -9n >"$doc/changelog.gz"
chmod 0644 "$doc/changelog.gz"

# Depends: the shared libraries the programs need, then hyq-log's Python.
elfs=()
for f in "$stage"/usr/bin/*; do
  [[ $(head -c 4 "$f" | od -An -c | tr -d ' ') == 177ELF ]] && elfs+=("$f")
done
if [[ $arch == amd64 ]]; then
  w=$(mktemp -d); trap 'rm -rf "$w"' EXIT
  mkdir -p "$w/debian"
  printf 'Source: hyqctl\n\nPackage: hyqctl\nArchitecture: amd64\n' >"$w/debian/control"
  shl=$(cd "$w" && dpkg-shlibdeps -O "${elfs[@]}" 2>/dev/null) || die "dpkg-shlibdeps failed"
  shl=${shl#shlibs:Depends=}
else
  shl=$(python3 "$top/tools/deploy/shlibdeps_cross.py" --objdump "$objdump" \
        --debs "$top/build/apt/arm64/dl" "${elfs[@]}") || die "shlibdeps_cross.py failed"
fi
[[ $shl == *libglib2.0-0* ]] || die "the programs do not need glib? Depends: '$shl'"

size=$(du -sk --exclude=DEBIAN "$stage" | cut -f1)
cat >"$stage/DEBIAN/control" <<EOF
Package: hyqctl
Version: $debver
Architecture: $arch
Maintainer: $maint
Installed-Size: $size
Depends: $shl, python3
Recommends: python3-matplotlib, python3-numpy, can-utils, iproute2
Section: misc
Priority: optional
Description: HyQ quadruped controller with the local elevator reflex
 The 1 kHz controller of the hydraulic quadruped HyQ that trots blind over
 obstacles (CPG trot, ground-force estimation, touchdown and impact detection,
 the local elevator reflex, joint and trunk control), driving the valve boards
 over SocketCAN and talking LCM. Also hyq-gait (operator gait commands),
 hyq-log (event tail, loss statistics, CSV and MCAP export, Fig. 4 from LCM
 logs), hyq-canmon (joint-bus monitor) and can-up (bus bring-up), a systemd
 unit (not enabled at install) and the documented configuration.
 .
 LCM is linked in statically (the project's patched liblcm 1.3.1).
EOF
printf '/etc/hyqctl.conf\n/etc/default/hyqctl\n' >"$stage/DEBIAN/conffiles"
(cd "$stage" && find . -path ./DEBIAN -prune -o -type f -printf '%P\0' | sort -z |
   xargs -0 md5sum) >"$stage/DEBIAN/md5sums"
chmod 0644 "$stage/DEBIAN/control" "$stage/DEBIAN/conffiles" "$stage/DEBIAN/md5sums"
find "$stage" -type d -exec chmod 0755 {} +

deb=$out/hyqctl_${debver}_$arch.deb
rm -f "$out"/hyqctl_*_"$arch".deb
dpkg-deb --root-owner-group -Zxz --build "$stage" "$deb" >/dev/null
echo "$deb"
