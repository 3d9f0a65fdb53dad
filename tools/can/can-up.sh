#!/usr/bin/env bash
# Brings up the HyQ joint buses on real CAN interfaces (docs/can-bus.md, "Bring-up").
#
#   tools/can/can-up.sh [-b BITRATE] [-r RESTART_MS] [-q TXQUEUELEN] [-d] IF [IF...]
#     -b  bitrate, default 1000000 (the budget in docs/can-bus.md assumes 1 Mbit/s)
#     -r  automatic restart after bus-off, ms, default 100 (the kernel's default is never;
#         the HAL still latches the safe state on bus-off and says so)
#     -q  txqueuelen, default 1000 (CAN's default of 10 overflows with 12 commands a cycle)
#     -d  take the interfaces down instead
# vcan interfaces only get txqueuelen and up. Needs root; refuses otherwise.
set -euo pipefail
bitrate=1000000 restart=100 txq=1000 down=0
usage() { echo "usage: $0 [-b BITRATE] [-r RESTART_MS] [-q TXQUEUELEN] [-d] IF [IF...]" >&2; exit 2; }
while getopts "b:r:q:dh" o; do
  case $o in
    b) bitrate=$OPTARG;; r) restart=$OPTARG;; q) txq=$OPTARG;; d) down=1;; *) usage;;
  esac
done
shift $((OPTIND - 1))
(( $# )) || usage
for v in "$bitrate" "$restart" "$txq"; do [[ $v =~ ^[0-9]+$ ]] || usage; done
if (( EUID != 0 )); then
  echo "can-up: needs root to configure CAN interfaces (ip link set ... type can): run it with sudo" >&2
  exit 1
fi
run() { "$@" || { echo "can-up: '$*' failed (exit $?)" >&2; exit 1; }; }
for ifc in "$@"; do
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
