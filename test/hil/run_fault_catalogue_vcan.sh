#!/bin/sh
# Runs the fault catalogue in lockstep on vcan0 + vcan1 (the CAN guest brings them up with
# CANVM_IFACES="vcan0 vcan1"); SKIP (77), saying why, where either is missing.
for i in vcan0 vcan1; do
  if ! ip link show "$i" >/dev/null 2>&1; then
    echo "SKIPPED: no $i (the gateway joins vcan0 and vcan1; inside the CAN guest: CANVM_IFACES=\"vcan0 vcan1\")"
    exit 77
  fi
done
exec "$@"
