#!/usr/bin/env bash
# Runs a command where vcan interfaces exist: directly if this kernel has vcan, else inside
# User-mode Linux (the host's / through hostfs, real SocketCAN; docs/can-bus.md, "Testing").
#
#   tools/can/uml-run.sh [-n N] [-o OUT] [-m MEM] [-t TIMEOUT_S] -- CMD [ARG...]
#     -n N        vcan0..vcanN-1 (default 4), up, txqueuelen 1000
#     -o OUT      the command's stdout+stderr go to OUT, its exit status to OUT.status
#                 (default build/can/uml-run.out); OUT.console keeps the UML console
#     -m MEM      UML memory (default 512M)
#     -t SECS     kill the guest after SECS (default 300)
# Exit status: the command's (read from OUT.status: linux.uml's own does not carry it);
# 77 with "SKIP: why" if neither vcan nor User-mode Linux is available. Inside the guest:
# can, can-raw, can-dev, vcan loaded with busybox insmod, lo up with the multicast route LCM
# needs, the same working directory and environment variables O, BIN, RUN, PATH.
set -euo pipefail

n=4 out=build/can/uml-run.out mem=512M tmo=300
while getopts "n:o:m:t:" opt; do
  case $opt in
    n) n=$OPTARG;; o) out=$OPTARG;; m) mem=$OPTARG;; t) tmo=$OPTARG;;
    *) echo "usage: $0 [-n N] [-o OUT] [-m MEM] [-t SECS] -- CMD [ARG...]" >&2; exit 2;;
  esac
done
shift $((OPTIND - 1))
(( $# )) || { echo "uml-run: no command" >&2; exit 2; }
[[ $n =~ ^[0-9]+$ ]] && (( n >= 1 && n <= 8 )) || { echo "uml-run: -n must be 1..8" >&2; exit 2; }
mkdir -p "$(dirname "$out")"
out=$(cd "$(dirname "$out")" && pwd)/$(basename "$out")
rm -f "$out" "$out.status" "$out.console"

# 1. This kernel has vcan (a workstation, CI with can modules): run here.
if ip link add dev vcanprobe0 type vcan 2>/dev/null; then
  ip link del dev vcanprobe0
  for ((i = 0; i < n; i++)); do
    ip link show "vcan$i" >/dev/null 2>&1 || ip link add dev "vcan$i" type vcan
    ip link set "vcan$i" txqueuelen 1000 up
  done
  echo "uml-run: host kernel has vcan; running directly" >&2
  set +e
  "$@" >"$out" 2>&1
  rc=$?
  set -e
  echo "$rc" >"$out.status"
  exit "$rc"
fi

# 2. User-mode Linux: the one tools/deps.sh found to boot on this CPU (build/uml/.choice:
# "system|unstable BINARY MODDIR [VERSION]"; the system's 6.1 panics on AVX-512/AMX hosts).
top=$(cd "$(dirname "$0")/../.." && pwd)
choice=$top/build/uml/.choice
if [[ ! -f $choice ]]; then
  if [[ -x /usr/bin/linux.uml ]] || [[ ${CI:-} == true ]]; then
    echo "uml-run: no User-mode Linux checked on this CPU yet: run tools/deps.sh hil" >&2
    exit 1
  fi
  echo "SKIP: no vcan in this kernel and no User-mode Linux (tools/deps.sh hil installs one)"
  exit 77
fi
read -r uml_kind uml moddir uml_ver <"$choice"
if [[ ! -x $uml || ! -d $moddir ]] || ! command -v busybox >/dev/null; then
  echo "uml-run: $choice names $uml / $moddir, not there (or no busybox): run tools/deps.sh hil" >&2
  exit 1
fi
work=$(mktemp -d "$(dirname "$out")/uml.XXXXXX")
trap 'rm -rf "$work"' EXIT
init=$work/guest-init.sh
{
  echo '#!/bin/bash'
  echo '# PID 1 inside User-mode Linux (written by tools/can/uml-run.sh)'
  echo 'mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t tmpfs tmpfs /dev/shm 2>/dev/null'
  echo "read -r up _ </proc/uptime; echo \"uml-run: guest up after \$up s\" >$(printf %q "$out.console.guest")"
  echo "for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do"
  echo "  busybox insmod $(printf %q "$moddir")/\$m || echo \"insmod \$m failed\"; done"
  echo 'ip link set lo up; ip route add 224.0.0.0/4 dev lo'
  echo "for ((i = 0; i < $n; i++)); do ip link add dev vcan\$i type vcan && ip link set vcan\$i txqueuelen 1000 up; done"
  printf 'export PATH=%q O=%q BIN=%q RUN=%q HOME=%q UML_GUEST=1\n' \
    "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin" "${O:-}" "${BIN:-}" "${RUN:-}" "${HOME:-/root}"
  # The test knobs a user may set (HIL_CYCLES, TROT_*, ...) reach the guest as they are here.
  while IFS='=' read -r k _; do
    printf 'export %s=%q\n' "$k" "${!k}"
  done < <(env | grep -E '^(CI|(HIL|TROT|FUZZ|FLOOD|PROBE|EVENT|HYQ|LCM)_[A-Za-z0-9_]*)=' | sort)
  printf 'cd %q\n' "$PWD"
  printf '%q ' "$@"; printf '>%q 2>&1 </dev/null\n' "$out"
  printf 'echo $? >%q\n' "$out.status"
  echo 'sync; busybox halt -f'
} >"$init"
chmod +x "$init"
t0=$(date +%s.%N)
set +e
timeout "$tmo" "$uml" mem="$mem" root=/dev/root rootfstype=hostfs rootflags=/ rw \
  init="$init" con=null con0=fd:0,fd:1 </dev/null >"$out.console" 2>&1
urc=$?
set -e
t1=$(date +%s.%N)
[[ -f $out.console.guest ]] && { cat "$out.console.guest" >>"$out.console"; rm -f "$out.console.guest"; }
awk -v a="$t0" -v b="$t1" 'BEGIN {printf "uml-run: User-mode Linux ran %.1f s\n", b - a}' >>"$out.console"
if [[ ! -f $out.status ]]; then
  echo "uml-run: the guest wrote no status ($uml_kind linux.uml $uml_ver, exit $urc; console: $out.console)" >&2
  if grep -q 'ptrace set fp regs failed\|Kernel panic' "$out.console"; then
    echo "uml-run: it panicked: $(grep -m1 'ptrace set fp regs failed\|Kernel panic' "$out.console")" >&2
    echo "uml-run: CPU flags that matter: $(grep -o 'avx512[a-z_]*\|amx[a-z_]*' /proc/cpuinfo | sort -u | tr '\n' ' ')" >&2
    echo "uml-run: HYQ_UML=unstable tools/deps.sh hil fetches Debian unstable's, which boots on AVX-512/AMX" >&2
  fi
  tail -n 20 "$out.console" >&2
  exit 1
fi
exit "$(cat "$out.status")"
