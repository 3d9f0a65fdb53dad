#!/usr/bin/env bash
# Installs what the project needs on a Debian 12 machine, by profile, idempotently.
#   tools/deps.sh [--check] [PROFILE...]       (default profile: build)
# Profiles (each includes what it names; docs/build.md says what each make command runs):
#   build   native build, make demo/trials/figures/bench: compilers, LCM, ODE, Eigen, cmocka,
#           matplotlib, stress-ng (Debian packages only)
#   spy     make spy: Java, lcm-spy's jars, X11 for its window
#   cross   make cross: aarch64 compilers, qemu-user, the aarch64 sysroot in build/
#   hil     HIL checks: can-utils, User-mode Linux that boots on this CPU (system or build/uml/)
#   view    hyq-log view, make viewer: node and npm (npm installs three.js and esbuild from
#           tools/log/viewer/package-lock.json into build/viewer/, a make rule)
#   video   hyq-log video, make demo's video: view, chromium (driven by playwright-core), ffmpeg
#   test    make test: all of the above, clang (format check, libFuzzer), the venv build/venv
# Nothing here changes apt's configuration: arm64 .debs and the newer UML are fetched through a
# private apt configuration under build/apt/ (own sources, lists and cache) and unpacked with
# dpkg-deb -x into build/; only the host's own Debian packages are installed with apt-get.
# Each profile done leaves a stamp build/.deps-PROFILE (make re-runs this when the script is
# newer). Quiet and fast (< 1 s) when all is present.
#   --check   only report what is missing (exit 1 if anything is)
# Environment: HYQ_UML=system|unstable forces one User-mode Linux (default: the system's if it
# boots a guest here, else Debian unstable's, unpacked into build/uml/).
set -euo pipefail

top=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$top/build}
sysroot=$build/sysroot-aarch64
umldir=$build/uml

check=0 profiles=()
for a in "$@"; do
  case $a in
    --check) check=1;;
    build|spy|cross|hil|view|video|test) profiles+=("$a");;
    -h|--help) sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; exit 0;;
    *) echo "deps: unknown profile '$a' (build, spy, cross, hil, view, video, test)" >&2; exit 2;;
  esac
done
(( ${#profiles[@]} )) || profiles=(build)
want() { local p; for p in "${profiles[@]}"; do [[ $p == "$1" || $p == test || $p$1 == videoview ]] && return 0; done; return 1; }
want build || profiles+=(build) # every profile builds natively

say() { printf 'deps: %s\n' "$*" >&2; }

# Debian packages (amd64, the host), by profile. Comments say who needs them.
pkgs=(build-essential g++ make pkg-config git ca-certificates   # native build
      liblcm-bin libglib2.0-dev                                 # lcm-gen; glib for our liblcm
      patch                                                     # tools/lcm/build-lcm.sh
      libode-dev libccd-dev libeigen3-dev libcmocka-dev         # physics, oracle, unit tests
      python3 python3-matplotlib python3-numpy                  # make demo's fig4, make figures
      stress-ng)                                                # make bench's load (rt_load.sh)
want spy && pkgs+=(liblcm-java libjchart2d-java default-jdk-headless  # lcm-spy, types jar
                   default-jre xvfb xauth)                            # its window; its check
want cross && pkgs+=(gcc-aarch64-linux-gnu g++-aarch64-linux-gnu qemu-user)
want hil && pkgs+=(can-utils iproute2 kmod busybox-static   # candump/cansend, ip, insmod in UML
                   user-mode-linux patchelf)                # real SocketCAN (vcan) for HIL
# A node from elsewhere (NodeSource) brings its own npm, and Debian's npm conflicts with it.
want view && ! command -v npm >/dev/null && pkgs+=(nodejs npm)  # hyq-log view: npm, esbuild
want video && pkgs+=(chromium ffmpeg)                           # hyq-log video: render, encode
want test && pkgs+=(liblcm-dev                              # Debian's liblcm: the probes' baseline
                    clang clang-format libclang-rt-14-dev   # format check, libFuzzer
                    python3-venv python3-pip                # build/venv (cantools)
                    parallel slurm-wlm munge                # hyq-campaign's engines, its checks
                    lintian systemd)                        # make deb's check (lintian, systemd-analyze)
# arm64 .debs unpacked (not installed: arm64 liblcm would replace the amd64 one) into the sysroot.
arm64_debs=(libglib2.0-0 libglib2.0-dev libpcre2-8-0 libpcre2-dev libcmocka0 libcmocka-dev
            libode8 libode-dev libccd2 libccd-dev)
# build/venv (test profile): cantools decodes the HIL logs with the DBC; mcap writes hyq-log's
# MCAP export; lcm (PyPI's wheel, its own liblcm) is hyq-log's live event tail.
py_pkgs=("cantools>=39,<46" "mcap>=1.1,<2" "lcm==1.5.3")

missing=()
for p in "${pkgs[@]}"; do
  st=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ $st == "install ok installed" ]] || missing+=("$p")
done
need_sysroot=0; want cross && [[ ! -f $sysroot/.complete ]] && need_sysroot=1
need_venv=0
want test && [[ $(cat "$build/venv/.pkgs" 2>/dev/null) != "${py_pkgs[*]}" ]] && need_venv=1
# UML: decided by a boot probe below (needs the packages first); here only whether to look.
need_uml=0; want hil && [[ ! -f $umldir/.choice ]] && need_uml=1
[[ -f $umldir/.choice && -n ${HYQ_UML:-} && $(cat "$umldir/.choice") != "$HYQ_UML"* ]] && need_uml=1

stamp_all() { mkdir -p "$build"; local p; for p in "${profiles[@]}"; do touch "$build/.deps-$p"; done; }

if (( check )); then
  (( ${#missing[@]} )) && say "missing Debian packages: ${missing[*]}"
  (( need_sysroot )) && say "missing aarch64 sysroot: $sysroot"
  (( need_venv )) && say "missing Python venv with cantools: $build/venv"
  (( need_uml )) && say "User-mode Linux not checked yet on this CPU: $umldir/.choice"
  n=$(( ${#missing[@]} + need_sysroot + need_venv + need_uml ))
  (( n )) && say "to install them: tools/deps.sh ${profiles[*]}"
  (( n == 0 )); exit
fi

# Root (or sudo) only for apt-get install; the sysroot, the UML and the venv are built as the
# caller, so build/ stays theirs. Without sudo: say what root must run, then run again.
export DEBIAN_FRONTEND=noninteractive DEBCONF_NOWARNINGS=yes  # no apt-utils on a minimal system
SUDO=()
if (( ${#missing[@]} && EUID != 0 )); then
  asroot=(sudo DEBIAN_FRONTEND=noninteractive DEBCONF_NOWARNINGS=yes)  # sudo resets the env
  if command -v sudo >/dev/null && sudo -n true 2>/dev/null; then SUDO=("${asroot[@]}")
  elif command -v sudo >/dev/null && [[ -t 0 ]] && say "apt-get needs root: asking sudo" && sudo -v
  then SUDO=("${asroot[@]}")
  else
    say "not root and no usable sudo. As root, run:"
    say "  apt-get update && apt-get install -y --no-install-recommends ${missing[*]}"
    say "then run tools/deps.sh ${profiles[*]} again as $(id -un)"
    exit 1
  fi
fi

if (( ${#missing[@]} )); then
  say "apt-get update"
  "${SUDO[@]}" apt-get update -qq
  say "installing: ${missing[*]}"
  "${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# ---- private apt: a sources list of our own, lists and cache under build/apt/NAME ---------
# The system's mirrors, from sources.list (one-line) or *.sources (deb822): "URI SUITE..." lines.
system_mirrors() {
  local f
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [[ -f $f ]] && sed -n 's/^deb \(\[[^]]*\] \)\{0,1\}\([^ ]*\) \([^ ]*\) .*/\2 \3/p' "$f"
  done
  for f in /etc/apt/sources.list.d/*.sources; do
    [[ -f $f ]] && awk '/^URIs:/ {u=$2} /^Suites:/ {s=""; for (i = 2; i <= NF; i++) s = s " " $i}
                       /^$/ {if (u != "") print u s; u=""} END {if (u != "") print u s}' "$f"
  done
}
# papt_setup NAME ARCH SUITE-MAP: writes build/apt/NAME/sources.list for ARCH; SUITE-MAP
# "keep" uses the system's suites, "sid" the system's main Debian mirror with unstable.
papt_setup() {
  local name=$1 arch=$2 mode=$3 d=$build/apt/$1 uri suites s
  mkdir -p "$d/lists/partial" "$d/cache/archives/partial" "$d/dl"
  : >"$d/sources.list"
  while read -r uri suites; do
    [[ -n $uri ]] || continue
    if [[ $mode == sid ]]; then
      [[ $uri == *security* ]] && continue
      echo "deb [arch=$arch signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] $uri sid main" >>"$d/sources.list"
      break
    fi
    for s in $suites; do
      echo "deb [arch=$arch signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] $uri $s main" >>"$d/sources.list"
    done
  done < <(system_mirrors)
  [[ -s $d/sources.list ]] || { say "no Debian mirror found in /etc/apt/sources.list*"; return 1; }
}
papt() {
  local name=$1 d=$build/apt/$1; shift
  apt-get -q -o Dir::Etc::sourcelist="$d/sources.list" -o Dir::Etc::sourceparts=- \
    -o Dir::State::Lists="$d/lists" -o Dir::Cache="$d/cache" -o Dir::Cache::pkgcache= \
    -o Dir::Cache::srcpkgcache= -o Debug::NoLocking=1 -o Acquire::Languages=none \
    -o APT::Sandbox::User="$(id -un)" -o APT::Architectures::="$PAPT_ARCH" \
    "${PAPT_EXTRA[@]}" "$@"
}
# papt_fetch NAME ARCH MODE PKG...: downloads PKG... into build/apt/NAME/dl (fresh each time).
papt_fetch() {
  local name=$1 arch=$2 mode=$3 d=$build/apt/$1; shift 3
  PAPT_ARCH=$arch PAPT_EXTRA=()
  # Unstable's Release is valid for a week only; a mirror that is a snapshot (as here) serves
  # an expired one. Its signature is still checked, and the kernel fetched is boot-probed.
  [[ $mode == sid ]] && PAPT_EXTRA=(-o Acquire::Check-Valid-Until=false)
  papt_setup "$name" "$arch" "$mode"
  say "apt-get update (private: $d)"
  papt "$name" update -qq >/dev/null
  rm -rf "$d/dl" && mkdir -p "$d/dl"
  (cd "$d/dl" && papt "$name" download -qq "$@" >/dev/null)
}

if (( need_sysroot )); then
  say "building aarch64 sysroot in $sysroot"
  papt_fetch arm64 arm64 keep "${arm64_debs[@]/%/:arm64}"
  rm -rf "$sysroot"; mkdir -p "$sysroot"
  for d in "$build"/apt/arm64/dl/*.deb; do dpkg-deb -x "$d" "$sysroot"; done
  # Keep absolute symlinks inside the sysroot.
  find "$sysroot" -type l -lname '/*' | while read -r l; do
    ln -sfn "$sysroot$(readlink "$l")" "$l"; done
  touch "$sysroot/.complete"
fi

# ---- User-mode Linux that boots on this CPU ----------------------------------------------
# Debian 12's linux.uml (6.1) dies before init on hosts with AVX-512/AMX ("ptrace set fp regs
# failed, errno = 14": its FP register buffer is smaller than the host's xstate). Debian
# unstable's (7.x) boots there; it needs a newer glibc, unpacked beside it.
uml_probe() { # uml_probe BINARY MODDIR -> 0 if a trivial guest runs init and halts
  local bin=$1 w; w=$(mktemp -d "$build/uml-probe.XXXXXX")
  printf '#!/bin/sh\necho ok >%s/status\nbusybox halt -f\n' "$w" >"$w/init"; chmod +x "$w/init"
  (timeout 60 "$bin" mem=64M root=/dev/root rootfstype=hostfs rootflags=/ rw init="$w/init" \
    con=null con0=fd:0,fd:1 </dev/null >"$w/console" 2>&1; true) 2>/dev/null # no "Aborted"
  local ok=1; [[ -f $w/status ]] && ok=0
  (( ok )) && cp "$w/console" "$build/uml-probe.console"
  rm -rf "$w"; return $ok
}
if (( need_uml )); then
  mkdir -p "$umldir"
  choice=${HYQ_UML:-}
  if [[ -z $choice ]]; then
    if uml_probe /usr/bin/linux.uml; then choice=system
    else
      say "the system's linux.uml does not boot on this CPU ($(grep -m1 'ptrace set fp regs failed' "$build/uml-probe.console" || tail -n1 "$build/uml-probe.console")): fetching Debian unstable's"
      choice=unstable
    fi
  fi
  case $choice in
    system)
      echo "system /usr/bin/linux.uml $(ls -d /usr/lib/uml/modules/*/kernel | head -n1)" >"$umldir/.choice";;
    unstable)
      papt_fetch uml amd64 sid user-mode-linux libc6
      rm -rf "$umldir/root"; mkdir -p "$umldir/root"
      for d in "$build"/apt/uml/dl/*.deb; do dpkg-deb -x "$d" "$umldir/root"; done
      r=$umldir/root
      # The kernel gets the unpacked loader and libc (run through the loader instead, UML
      # computes a wrong memory layout: "Too few physical memory").
      cp "$r/usr/bin/linux.uml" "$umldir/linux.uml"
      patchelf --set-interpreter "$r/usr/lib64/ld-linux-x86-64.so.2" \
               --set-rpath "$r/usr/lib/x86_64-linux-gnu" "$umldir/linux.uml"
      ver=$(dpkg-deb -f "$build"/apt/uml/dl/user-mode-linux_*.deb Version)
      echo "unstable $umldir/linux.uml $(ls -d "$r"/usr/lib/uml/modules/*/kernel | head -n1) $ver" >"$umldir/.choice";;
    *) say "HYQ_UML must be system or unstable, not '$choice'"; exit 2;;
  esac
  read -r _ bin _ <"$umldir/.choice"
  if ! uml_probe "$bin"; then
    say "User-mode Linux ($choice, $bin) does not boot on this CPU either; its console:"
    tail -n 5 "$build/uml-probe.console" >&2
    say "CPU flags that matter: $(grep -o 'avx512[a-z_]*\|amx[a-z_]*' /proc/cpuinfo | sort -u | tr '\n' ' ')"
    rm -f "$umldir/.choice"; exit 1
  fi
  say "User-mode Linux: $(cat "$umldir/.choice")"
fi

if (( need_venv )); then
  say "Python venv with ${py_pkgs[*]} in $build/venv"
  mkdir -p "$build"
  [[ -x $build/venv/bin/pip ]] || /usr/bin/python3 -m venv --system-site-packages "$build/venv"
  "$build/venv/bin/pip" install -q --disable-pip-version-check "${py_pkgs[@]}"
  # The lcm wheel brings its own lcm-gen, lcm-logger, ... (1.5): an activated venv would
  # shadow Debian's 1.3.1 tools the project is built with.
  rm -f "$build"/venv/bin/lcm-*
  echo "${py_pkgs[*]}" >"$build/venv/.pkgs"
fi
stamp_all
exit 0
