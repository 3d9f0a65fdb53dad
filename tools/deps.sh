#!/usr/bin/env bash
# Installs everything the project needs on a Debian 12 machine, idempotently.
# Quiet and fast (< 1 s) when all is present. Usage: tools/deps.sh [--check]
#   --check   only report what is missing (exit 1 if anything is)
# Run by `make` when its stamp is missing or older than this script.
set -euo pipefail

top=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$top/build}
sysroot=$build/sysroot-aarch64

# Debian packages, amd64 (host). Comments say who needs them.
pkgs=(
  build-essential g++ make pkg-config git ca-certificates   # native build
  liblcm-dev liblcm-bin liblcm-java libglib2.0-dev           # LCM (+glib: pkg-config lcm needs it)
  libode-dev libccd-dev libeigen3-dev libcmocka-dev          # physics, oracle, unit tests
  can-utils iproute2 kmod                                    # candump/cansend/cangen, ip
  libjchart2d-java default-jdk-headless                      # lcm-spy, types jar (javac, jar)
  default-jre                                                # lcm-spy's window: AWT for X11
  gcc-aarch64-linux-gnu g++-aarch64-linux-gnu qemu-user      # cross build, aarch64 tests
  user-mode-linux busybox-static                             # real SocketCAN (vcan) for HIL tests
  clang clang-format libclang-rt-14-dev                      # format check, libFuzzer
  python3 python3-venv python3-pip python3-matplotlib python3-numpy  # figures, cantools
  xvfb xauth                                                 # lcm-spy check (xvfb-run needs xauth)
)
# arm64 .debs unpacked (not installed: arm64 liblcm would replace the amd64 one) into the sysroot.
arm64_debs=(liblcm1 liblcm-dev libglib2.0-0 libglib2.0-dev libpcre2-8-0 libcmocka0 libcmocka-dev
            libode8 libode-dev libccd2 libccd-dev)
py_pkgs=("cantools>=39,<46")

say() { printf 'deps: %s\n' "$*" >&2; }

missing=()
for p in "${pkgs[@]}"; do
  st=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ $st == "install ok installed" ]] || missing+=("$p")
done
need_sysroot=0; [[ -f $sysroot/.complete ]] || need_sysroot=1
need_venv=0; [[ -x $build/venv/bin/cantools ]] || need_venv=1
# apt-get download of the arm64 .debs needs arm64 in dpkg's architecture list (root to add).
need_arch=0
if (( need_sysroot )) && ! dpkg --print-foreign-architectures | grep -qx arm64; then need_arch=1; fi

if [[ ${1:-} == --check ]]; then
  (( ${#missing[@]} )) && say "missing Debian packages: ${missing[*]}"
  (( need_sysroot )) && say "missing aarch64 sysroot: $sysroot"
  (( need_venv )) && say "missing Python venv with cantools: $build/venv"
  (( ${#missing[@]} + need_sysroot + need_venv )) && say "to install them: tools/deps.sh"
  (( ${#missing[@]} + need_sysroot + need_venv == 0 )); exit
fi

# Root (or sudo) only for dpkg/apt-get; the sysroot and the venv are built as the caller, so
# build/ stays theirs. Without sudo: say what root must run, then run this script again.
export DEBIAN_FRONTEND=noninteractive DEBCONF_NOWARNINGS=yes  # no apt-utils on a minimal system
asroot=(sudo DEBIAN_FRONTEND=noninteractive DEBCONF_NOWARNINGS=yes)  # sudo resets the environment
SUDO=() can_root=1
if (( EUID != 0 )); then
  if command -v sudo >/dev/null && sudo -n true 2>/dev/null; then SUDO=("${asroot[@]}")
  elif (( ${#missing[@]} + need_arch )); then
    # sudo that asks for a password: ask, at a terminal.
    if command -v sudo >/dev/null && [[ -t 0 ]] && say "apt-get needs root: asking sudo" &&
       sudo -v; then SUDO=("${asroot[@]}")
    else
      cmd="apt-get update"
      (( need_arch )) && cmd="dpkg --add-architecture arm64 && $cmd"
      (( ${#missing[@]} )) && cmd+=" && apt-get install -y --no-install-recommends ${missing[*]}"
      if ! command -v sudo >/dev/null; then why="no sudo"
      elif [[ -t 0 ]]; then why="sudo failed"
      else why="sudo wants a password and stdin is not a terminal"; fi
      say "not root, $why. As root, run:"
      say "  $cmd"
      rest=(); (( need_sysroot )) && rest+=("$sysroot"); (( need_venv )) && rest+=("$build/venv")
      if (( ${#rest[@]} )); then say "then run tools/deps.sh again as $(id -un) (it builds ${rest[*]})"
      else say "then run tools/deps.sh again as $(id -un)"; fi
      exit 1
    fi
  else can_root=0
  fi
fi

updated=0
apt_update() { (( updated || ! can_root )) || { say "apt-get update"; "${SUDO[@]}" apt-get update -qq; updated=1; }; }

# Before the first apt-get update, so that one update fetches the arm64 lists too.
# Nothing arm64 gets installed.
(( need_arch )) && "${SUDO[@]}" dpkg --add-architecture arm64

if (( ${#missing[@]} )); then
  apt_update
  say "installing: ${missing[*]}"
  "${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if (( need_sysroot )); then
  apt_update
  say "building aarch64 sysroot in $sysroot"
  tmp=$(mktemp -d); chmod 755 "$tmp"; trap 'rm -rf "$tmp"' EXIT
  # As root, apt downloads as _apt: let it write here (else it warns and downloads as root).
  (( EUID == 0 )) && id -u _apt >/dev/null 2>&1 && chown _apt "$tmp"
  (cd "$tmp" && apt-get download -qq "${arm64_debs[@]/%/:arm64}") ||
    { (( can_root )) || say "as root, run: apt-get update; then tools/deps.sh again"; exit 1; }
  rm -rf "$sysroot"; mkdir -p "$sysroot"
  for d in "$tmp"/*.deb; do dpkg-deb -x "$d" "$sysroot"; done
  # Debian's -dev symlinks are absolute-free already; fix any absolute ones to stay in the sysroot.
  find "$sysroot" -type l -lname '/*' | while read -r l; do
    ln -sfn "$sysroot$(readlink "$l")" "$l"; done
  touch "$sysroot/.complete"
fi

if (( need_venv )); then
  say "creating Python venv with ${py_pkgs[*]} in $build/venv"
  mkdir -p "$build"
  /usr/bin/python3 -m venv --system-site-packages "$build/venv"
  "$build/venv/bin/pip" install -q --disable-pip-version-check "${py_pkgs[@]}"
fi
exit 0
