#!/usr/bin/env bash
# Brings up the HyQ joint buses on real CAN interfaces (docs/can-bus.md, "Bring-up").
#
#   can-up [-b BITRATE] [-r RESTART_MS] [-q TXQUEUELEN] [-d] IF[,IF...]
#     -b  bitrate, default 1000000 (the budget in docs/can-bus.md assumes 1 Mbit/s)
#     -r  automatic restart after bus-off, ms, default 100 (the kernel's default is never;
#         the HAL still latches the safe state on bus-off and says so)
#     -q  txqueuelen, default 1000 (CAN's default of 10 overflows with 12 commands a cycle)
#     -d  take the interfaces down instead
# Interfaces are one comma-separated argument, as in the HAL URL (socketcan://can0,can1,...).
# vcan interfaces only get txqueuelen and up. Needs root; refuses otherwise.
# make writes build/bin/can-up from this file with the version filled in (tools/can/module.mk).
set -euo pipefail
version="@HYQ_VERSION@"
[[ $version == @*@ ]] && version=unknown # run from the source tree
bitrate=1000000 restart=100 txq=1000 down=0
usage() {
  cat <<EOF2
usage: can-up [-b BITRATE] [-r RESTART_MS] [-q TXQUEUELEN] [-d] IF[,IF...]
       can-up -h|--help | --version
Brings up the HyQ joint buses (as root): bit timing, bus-off restart, queue length, up.
  IF[,IF...]      CAN interfaces, one comma-separated argument, as in the HAL URL
                  (socketcan://can0,can1,...); vcan interfaces get only the queue length
  -b BITRATE      bit rate, bit/s (default 1000000: the bus budget assumes 1 Mbit/s)
  -r RESTART_MS   automatic restart after bus-off, ms (default 100; the kernel's: never)
  -q TXQUEUELEN   transmit queue length (default 1000; CAN's 10 overflows)
  -d              take the interfaces down instead
  -h, --help      this help, exit 0
  --version       the version, exit 0
Exit 0 done, 1 an interface is missing or ip failed, 2 bad usage.
EOF2
}
bad() { echo "can-up: $*" >&2; echo "usage: can-up [-b BITRATE] [-r RESTART_MS] [-q TXQUEUELEN] [-d] IF[,IF...] (can-up --help)" >&2; exit 2; }
case ${1:-} in
  --help) usage; exit 0;;
  --version) echo "can-up $version"; exit 0;;
esac
while getopts ":b:r:q:dh" o; do
  case $o in
    b) bitrate=$OPTARG;; r) restart=$OPTARG;; q) txq=$OPTARG;; d) down=1;;
    h) usage; exit 0;;
    :) bad "option -$OPTARG needs a value";;
    *) bad "unknown option -$OPTARG";;
  esac
done
shift $((OPTIND - 1))
(( $# )) || bad "no interfaces given (IF[,IF...], e.g. can0,can1,can2,can3)"
(( $# == 1 )) || bad "interfaces are one comma-separated argument, as in the HAL URL (socketcan://IF,IF,...), not separate arguments: $(IFS=,; echo "$*")"
IFS=, read -r -a ifaces <<<"$1"
[[ $1 != *, && ${#ifaces[@]} -gt 0 ]] || bad "interface list '$1': an empty name"
for ifc in "${ifaces[@]}"; do
  [[ -n $ifc ]] || bad "interface list '$1': an empty name"
  [[ $ifc =~ ^[A-Za-z0-9_.-]{1,15}$ ]] || bad "interface list '$1': bad name '$ifc'"
done
[[ $bitrate =~ ^[0-9]+$ ]] || bad "-b '$bitrate': expected a bit rate in bit/s"
[[ $restart =~ ^[0-9]+$ ]] || bad "-r '$restart': expected milliseconds"
[[ $txq =~ ^[0-9]+$ ]] || bad "-q '$txq': expected a queue length"
if (( EUID != 0 )); then
  echo "can-up: needs root to configure CAN interfaces (ip link set ... type can): run it with sudo" >&2
  exit 1
fi
run() { "$@" || { echo "can-up: '$*' failed (exit $?)" >&2; exit 1; }; }
for ifc in "${ifaces[@]}"; do
  info=$(ip -details link show dev "$ifc" 2>&1) || { echo "can-up: no interface $ifc: $info" >&2; exit 1; }
  if (( down )); then run ip link set dev "$ifc" down; echo "can-up: $ifc down"; continue; fi
  run ip link set dev "$ifc" down
  if grep -q "vcan" <<<"$info"; then
    kind=vcan
  else
    kind=can
    run ip link set dev "$ifc" type can bitrate "$bitrate" restart-ms "$restart" berr-reporting on
  fi
  run ip link set dev "$ifc" txqueuelen "$txq"
  run ip link set dev "$ifc" up
  state=$(ip -details link show dev "$ifc" | sed -n 's/.*can state \([A-Z-]*\).*/\1/p')
  if [[ $kind == vcan ]]; then
    echo "can-up: $ifc up (vcan: no bit timing; txqueuelen $txq)"
  else
    echo "can-up: $ifc up (state ${state:-?}, bitrate $bitrate, restart-ms $restart, txqueuelen $txq)"
  fi
done
