#!/bin/sh
# The MCU unit end to end against a real kernel: the psocal-mcu-app image under
# qemu-system-arm (mps2-an386) with its UART on a pty, slcand attaching the pty as slcan0 (the
# kernel's slcan line discipline), and psocalctl driving it as it drives any SocketCAN unit.
#
#   mcu-scenarios.sh unit    (RIG_BIN, RIG_WORK, RIG_MCU_IMAGE, RIG_MCU_FLASH set)
#
# The flash starts with records 1 and 2 (RIG_MCU_FLASH, made on the host by check_app.py seed):
# the guest's pty carries only about 100 bytes/s into the emulator. QEMU's CMSDK APB UART model
# takes one byte at a time (can_receive is 1 only while its one-byte receive register is
# empty) and a guest read of DATA does not call qemu_chr_fe_accept_input, so the character
# backend offers the next byte only at the main loop's next turn; in the guest a turn waits
# for the kernel's tick. The 2400 pulse frames of a calibration would take 9 minutes. With RIG_MCU_CALIBRATE=1
# the scenario also runs a CAN-triggered recalibration with the pulse frames replayed on
# slcan0 and commits it by challenge-response.
set -u
IF=slcan0
BIN=$RIG_BIN
W=$RIG_WORK
NODE=3
IMAGE=$RIG_MCU_IMAGE
. "$(dirname "$0")/common.sh"
# Answers wait behind the serial line and, for commands that store, the write (a 250 ms sector
# erase, stepped by the polls; the ack goes out when it has ended).
ctl() { "$BIN/psocalctl" -i "$IF" -n $NODE --timeout 10 "$@"; }

QEMU=
SLCAND=
start_unit() {  # start_unit [BOOT-ARG...]: power on, attach slcand, bring slcan0 up
  args="arg=psocal,arg=flash=$W/flash.bin,arg=node=$NODE,arg=key=$W/device.key"
  for a in "$@"; do args="$args,arg=$a"; done
  : > "$W/qemu.log"
  qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none -serial pty \
    -semihosting-config "enable=on,target=native,$args" -kernel "$IMAGE" >> "$W/qemu.log" 2>&1 &
  QEMU=$!
  pty=
  i=0
  while [ -z "$pty" ] && [ $i -lt 200 ]; do
    pty=$(sed -n 's|.*redirected to \(/dev/pts/[0-9]*\).*|\1|p' "$W/qemu.log" | head -n 1)
    sleep 0.1
    i=$((i + 1))
  done
  [ -n "$pty" ] || return 1
  slcand -F -o -c -s6 "$pty" "$IF" >> "$W/slcand.log" 2>&1 &
  SLCAND=$!
  i=0
  until ip link show "$IF" > /dev/null 2>&1 || [ $i -ge 50 ]; do sleep 0.1; i=$((i + 1)); done
  # Room for a burst of frames while the serial line drains (slcan's default queue is 10).
  ip link set "$IF" txqueuelen 1000
  ip link set up "$IF"
  candump -L "$IF" >> "$W/traffic.log" 2>/dev/null &  # slcan0 lives as long as slcand
  CANDUMP=$!
}

stop_unit() {  # power off: slcand closes the channel, the emulator is killed (no shutdown)
  kill "$CANDUMP" 2>/dev/null; wait "$CANDUMP" 2>/dev/null
  kill -TERM "$SLCAND" 2>/dev/null; wait "$SLCAND" 2>/dev/null
  kill -KILL "$QEMU" 2>/dev/null; wait "$QEMU" 2>/dev/null
  i=0
  while ip link show "$IF" > /dev/null 2>&1 && [ $i -lt 50 ]; do sleep 0.1; i=$((i + 1)); done
}

record_counter() {  # the record counter of the next heartbeat candump records (10 s at most)
  n=$(wc -l < "$W/traffic.log")
  line=
  i=0
  while [ -z "$line" ] && [ $i -lt 50 ]; do
    sleep 0.2
    line=$(tail -n +$((n + 1)) "$W/traffic.log" | grep " 313#" | tail -n 1)
    i=$((i + 1))
  done
  [ -n "$line" ] || return 0
  data=${line#*#}  # bytes 6 and 7: the record counter, little-endian
  printf '%d\n' "0x$(echo "$data" | cut -c15-16)$(echo "$data" | cut -c13-14)"
}

ka11() { ctl --json params | jq -r .parameters.Ka11.value; }

scenario_unit() {
  echo 000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f > "$W/device.key"
  chmod 600 "$W/device.key"  # group- or world-readable key files are refused
  cp "$RIG_MCU_FLASH" "$W/flash.bin"
  : > "$W/traffic.log"
  t0=$(now)
  check "qemu-system-arm runs the image, slcand attaches its UART as $IF" start_unit
  say "power-on to $IF up: $(elapsed "$t0") s"
  check "status: idle on the stored record" wait_for_state idle 60
  check "heartbeat: record 2 active" [ "$(record_counter)" = 2 ]
  second=$(ka11)
  check "params: the active calibration read back" [ -n "$second" ] && [ "$second" != null ]
  say "power-on to params read: $(elapsed "$t0") s; Ka11 = $second"

  if [ "${RIG_MCU_CALIBRATE:-0}" = 1 ]; then
    "$BIN/psocal-frontend-log" -n $NODE -i "$IF" -o "$W/aged.log" --dwell 1.5 --turn 0.5 \
      --log-gap 10 --scale-change 0.01
    t1=$(now)
    ctl --json calibrate > "$W/calibrate.json" &
    CAL=$!
    sleep 1
    canplayer -I "$W/aged.log" "$IF=$IF"
    wait $CAL
    check "CAN-triggered recalibration: psocalctl calibrate exits 0" [ $? -eq 0 ]
    say "CAN-triggered recalibration: $(elapsed "$t1") s"
    ctl commit > /dev/null 2>&1
    check "commit without unlock refused (exit 4)" [ $? -eq 4 ]
    ctl commit --key-file "$W/device.key"
    check "commit with challenge-response" [ $? -eq 0 ]
    second=$(ka11)
  fi

  ctl --json calibrate --stall 60 > "$W/aborted.json" 2>/dev/null &
  CAL=$!
  wait_for_state collecting 60  # psocalctl's start_calibration has been taken
  ctl abort
  check "abort of a running calibration" [ $? -eq 0 ]
  wait $CAL
  check "after abort the unit is idle" wait_for_state idle 20

  ctl revert > /dev/null 2>&1
  check "revert without unlock refused (exit 4)" [ $? -eq 4 ]
  ctl revert --key-file "$W/device.key" > /dev/null
  check "revert with challenge-response" [ $? -eq 0 ]
  first=$(ka11)
  check "revert makes the other calibration active" [ "$first" != "$second" ]

  # The power cycle's boot also arms the first power loss (powerloss=N: the image stops itself
  # at its N-th flash operation, which no read and no status touches).
  at=$(( $(od -An -N2 -tu2 /dev/urandom) % 98 + 1 ))  # of the revert's 64 + 35 operations
  t1=$(now)
  stop_unit
  start_unit "powerloss=$at"
  check "power cycle: idle on the reverted record" wait_for_state idle 60
  say "power cycle to idle: $(elapsed "$t1") s"
  check "power cycle: the same calibration active" [ "$(ka11)" = "$first" ]
  before=$(record_counter)
  say "heartbeat after the power cycle: record $before"
  check "heartbeat: record 3 active" [ "$before" = 3 ]

  # Power lost while the unit rewrites its record in a revert (erase 250 ms, then the program):
  # first at the random flash operation armed at the power cycle, then by a SIGKILL of the
  # emulator at a random moment. A torn revert leaves the record it reverts to (the other
  # slot) active; a finished one its rewrite.
  trial=1
  while [ $trial -le 2 ]; do
    delay=$(awk "BEGIN{printf \"%.2f\", $(od -An -N2 -tu2 /dev/urandom) / 65536 * 0.6}")
    if [ $trial -eq 1 ]; then how="at flash operation $at"
    else how="SIGKILL $delay s after the unlock"; fi
    ctl revert --key-file "$W/device.key" > /dev/null 2>&1 &
    REVERT=$!
    if [ $trial -eq 1 ]; then
      i=0
      while kill -0 "$QEMU" 2>/dev/null && [ $i -lt 300 ]; do sleep 0.1; i=$((i + 1)); done
      grep -a '^powerloss' "$W/qemu.log" > "$W/powerloss$trial.txt"
      how="$how ($(cut -d' ' -f4 "$W/powerloss$trial.txt"))"
    else
      sleep 0.8  # the challenge and the response first
      sleep "$delay"
    fi
    kill -KILL "$QEMU" 2>/dev/null; wait "$REVERT" 2>/dev/null
    stop_unit
    start_unit
    wait_for_state idle 60
    after=$(record_counter)
    say "power loss $trial: $how; record $before before, $after active after"
    check "power loss $trial: a stored record is active after the reboot, never none" \
      sh -c "[ -n '$after' ] && [ '$after' -ge 1 ]"
    before=$after
    trial=$((trial + 1))
  done

  ctl factory-reset > /dev/null 2>&1
  check "factory reset without unlock refused (exit 4)" [ $? -eq 4 ]
  ctl factory-reset --key-file "$W/device.key" > /dev/null
  check "factory reset with challenge-response" [ $? -eq 0 ]
  stop_unit
  start_unit
  check "after factory reset the unit boots into a self-calibration" wait_for_state collecting 60
  stop_unit
  check "candump saw commands, acks, status, heartbeats and result frames" \
    sh -c "grep -q ' 203#' '$W/traffic.log' && grep -q ' 213#' '$W/traffic.log' && grep -q ' 303#' '$W/traffic.log' && grep -q ' 313#' '$W/traffic.log' && grep -q ' 403#' '$W/traffic.log'"
  say "whole scenario: $(elapsed "$t0") s"
  finish
}

"scenario_$1"
