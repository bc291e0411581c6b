#!/bin/sh
# Runs one rig scenario against a real Linux kernel's CAN stack: natively when this kernel can
# create a vcan interface, otherwise inside User-Mode Linux (Debian's user-mode-linux package),
# which boots with the host's root file system (hostfs), so the built binaries run unchanged.
#
#   run.sh SCENARIO BIN_DIR WORK_DIR
#
# RIG_SCRIPT (environment) names another scenario script (mcu-scenarios.sh: the MCU image
# under qemu-system-arm with slcand); it always runs in User-Mode Linux, whose kernel has slcan.
#
# Exit status: the scenario's (0 = passed); 77 when no kernel with vcan can be had.
set -eu
scenario=$1
bin_dir=$(cd "$2" && pwd)
work_dir=$3
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work_dir"
mkdir -p "$work_dir"
work_dir=$(cd "$work_dir" && pwd)

# Native: a kernel with vcan, and the right to create interfaces.
native_if=psocal$$
if [ -z "${RIG_SCRIPT:-}" ] && ip link add dev "$native_if" type vcan 2>/dev/null; then
  ip link set up "$native_if"
  trap 'ip link del dev "$native_if" 2>/dev/null || true' EXIT
  echo "rig: native kernel $(uname -r), interface $native_if"
  RIG_IF=$native_if RIG_BIN=$bin_dir RIG_WORK=$work_dir sh "$here/scenarios.sh" "$scenario"
  exit $?
fi

uml=$(command -v linux.uml || true)
if [ -z "$uml" ]; then
  echo "rig: neither vcan in this kernel nor linux.uml (Debian user-mode-linux) is available"
  exit 77
fi
modules=$(ls -d /usr/lib/uml/modules/* | sort -V | tail -n 1)
start=$(date +%s.%N)
# Unknown key=value words on the kernel command line become init's environment.
timeout 900 "$uml" mem=384M root=/dev/root rootfstype=hostfs rootflags=/ rw \
  init="$here/uml-init.sh" con=null con0=fd:0,fd:1 \
  RIG_SCENARIO="$scenario" RIG_BIN="$bin_dir" RIG_WORK="$work_dir" RIG_HERE="$here" \
  RIG_MODULES="$modules" RIG_SCRIPT="${RIG_SCRIPT:-scenarios.sh}" \
  RIG_MCU_IMAGE="${RIG_MCU_IMAGE:-}" RIG_MCU_FLASH="${RIG_MCU_FLASH:-}" \
  </dev/null >"$work_dir/console.log" 2>&1 || true
end=$(date +%s.%N)
grep -v '^\s*$' "$work_dir/console.log" | sed -n '/RIG-BEGIN/,/RIG-END/p' | grep -v 'RIG-BEGIN\|RIG-END' || true
echo "rig: UML boot to result $(awk "BEGIN{printf \"%.1f\", $end - $start}") s"
if [ ! -f "$work_dir/exit_code" ]; then
  echo "rig: the UML kernel did not report a result; console:"
  tail -n 40 "$work_dir/console.log"
  exit 1
fi
exit "$(cat "$work_dir/exit_code")"
