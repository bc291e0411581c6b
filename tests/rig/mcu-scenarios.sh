#!/bin/sh
# The MCU unit end to end against a real kernel: the psocal-mcu-app image under
# qemu-system-arm (mps2-an386) with its UART on a pty, slcand attaching the pty as slcan0 (the
# kernel's slcan line discipline), and psocalctl driving it as it drives any SocketCAN unit.
#
#   mcu-scenarios.sh unit    (RIG_BIN, RIG_WORK, RIG_MCU_IMAGE, RIG_MCU_FLASH set)
#
# The flash starts with records 1 and 2 (RIG_MCU_FLASH, made on the host by check_app.py
# seed). Then: status, params, the temperature frame, a guided CAN-triggered recalibration with
# the pulse frames replayed on slcan0, commit by challenge-response, a power cycle that
# self-checks the committed record, abort, revert, power losses during a revert, factory reset.
#
# The serial line into the emulator is slow in this guest. QEMU's CMSDK APB UART model has a
# one-byte receive register: it takes a byte only while that is empty, and a guest read of
# DATA does not ask the character backend for the next byte (no qemu_chr_fe_accept_input), so
# the pty is read again only at the next turn of QEMU's main loop. On the host a turn comes
# at once (13-15 KB/s over a Unix socket, check_app.py); in the UML guest a turn waits for a
# timer or another wakeup, each paid in the guest's slow system calls: about 100 bytes/s
# without -icount, less on a loaded machine. With -icount shift=0,sleep=on, as here, the line
# carried about 140 bytes/s on the loaded machine (going idle after a byte wakes the main
# loop's icount timer). A calibration at the front-end's 10 ms gate is 2409 pulse frames
# (53 KB, minutes on this line), so the rig runs the unit and the front-end at a 100 ms gate
# with a 10-sample static window (boot arguments gate=100000 window=10, psocal-frontend-log
# --gate 0.1 --dwell 2): 20 frames per pose, 350 in all; the host test mcu.app calibrates at
# the 10 ms gate.
set -u
IF=slcan0
BIN=$RIG_BIN
W=$RIG_WORK
NODE=3
IMAGE=$RIG_MCU_IMAGE
# The front-end's gate here: 100 ms (the unit's default is 10 ms), with a 10-sample static
# window, so a pose takes 20 pulse frames of 2 s instead of 200 (see the top).
GATE_US=100000
WINDOW=10
. "$(dirname "$0")/common.sh"
# Answers wait behind the serial line and, for commands that store, the write (a 250 ms sector
# erase, stepped by the polls; the ack goes out when it has ended).
ctl() { "$BIN/psocalctl" -i "$IF" -n $NODE --timeout 10 "$@"; }

QEMU=
SLCAND=
start_unit() {  # start_unit [BOOT-ARG...]: power on, attach slcand, bring slcan0 up
  args="arg=psocal,arg=flash=$W/flash.bin,arg=node=$NODE,arg=key=$W/device.key"
  args="$args,arg=gate=$GATE_US,arg=window=$WINDOW"
  for a in "$@"; do args="$args,arg=$a"; done
  : > "$W/qemu.log"
  qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none -serial pty \
    -icount shift=0,sleep=on \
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

record_counter() {  # the record counter of the next heartbeat candump records (30 s at most)
  n=$(wc -l < "$W/traffic.log")
  line=
  i=0
  while [ -z "$line" ] && [ $i -lt 150 ]; do
    sleep 0.2
    line=$(tail -n +$((n + 1)) "$W/traffic.log" | grep " 313#" | tail -n 1)
    i=$((i + 1))
  done
  [ -n "$line" ] || return 0
  data=${line#*#}  # bytes 6 and 7: the record counter, little-endian
  printf '%d\n' "0x$(echo "$data" | cut -c15-16)$(echo "$data" | cut -c13-14)"
}

wait_for_line() {  # wait_for_line REGEX SECONDS: candump has recorded a matching frame
  i=0
  while [ $i -lt $(($2 * 5)) ]; do
    grep -Eq "$1" "$W/traffic.log" && return 0
    sleep 0.2
    i=$((i + 1))
  done
  return 1
}

ka11() { ctl --json params | jq -r .parameters.Ka11.value; }

scenario_unit() {
  echo 000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f > "$W/device.key"
  chmod 600 "$W/device.key"  # group- or world-readable key files are refused
  cp "$RIG_MCU_FLASH" "$W/flash.bin"
  # The MPS2 temperature stand-in: a host file of millidegrees C, here 21.50 C.
  echo 21500 > "$W/chip-temperature"
  : > "$W/traffic.log"
  t0=$(now)
  check "qemu-system-arm runs the image, slcand attaches its UART as $IF" \
    start_unit "temperature=$W/chip-temperature"
  say "power-on to $IF up: $(elapsed "$t0") s"
  check "status: idle on the stored record" wait_for_state idle 60
  check "heartbeat: record 2 active" [ "$(record_counter)" = 2 ]
  stored=$(ka11)
  check "params: the active calibration read back" [ -n "$stored" ] && [ "$stored" != null ]
  say "power-on to params read: $(elapsed "$t0") s; Ka11 = $stored"
  # 0x603: temperature 2150 (0.01 C, int16 little-endian: 66 08), state ok (byte 6).
  check "candump: the temperature frame, 21.50 C from the stand-in, state ok" \
    wait_for_line ' 603#6608.{8}00' 30
  say "temperature frame: $(grep ' 603#' "$W/traffic.log" | tail -n 1)"

  # Guided CAN-triggered recalibration, the front-end's pulse frames (a sensor aged further
  # than record 2's: x scale +2 %, record 2's +1 %) replayed on the same bus at their pace,
  # 10 frames/s (100 ms gates); slcan0's queue takes up what the line has not yet carried.
  "$BIN/psocal-frontend-log" -n $NODE -i "$IF" -o "$W/aged.log" --dwell 2 --turn 0.5 \
    --gate 0.1 --log-gap 100 --scale-change 0.02
  t1=$(now)
  ctl --json calibrate --stall 60 > "$W/calibrate.json" &
  CAL=$!
  sleep 1
  canplayer -I "$W/aged.log" "$IF=$IF"
  wait $CAL
  check "CAN-triggered recalibration: psocalctl calibrate exits 0" [ $? -eq 0 ]
  say "CAN-triggered recalibration ($(wc -l < "$W/aged.log") pulse frames): $(elapsed "$t1") s"
  ctl commit > /dev/null 2>&1
  check "commit without unlock refused (exit 4)" [ $? -eq 4 ]
  ctl commit --key-file "$W/device.key"
  check "commit with challenge-response" [ $? -eq 0 ]
  second=$(ka11)
  check "params: the committed Ka11 is about 1 % above the one before (0.5-1.5 %)" \
    awk "BEGIN{r = ($second) / ($stored) - 1; exit !(r > 0.005 && r < 0.015)}"
  say "committed Ka11 = $second"
  t1=$(now)
  stop_unit
  start_unit
  check "power cycle: the committed record self-checked, idle" wait_for_state idle 60
  check "power cycle: the committed calibration active (record 3)" \
    sh -c "[ '$(ka11)' = '$second' ] && [ '$(record_counter)' = 3 ]"
  say "power cycle to idle on the committed record: $(elapsed "$t1") s"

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
  check "revert makes the other calibration active (record 2's Ka11 again)" \
    awk "BEGIN{r = ($first) / ($stored) - 1; exit !(r > -0.001 && r < 0.001)}"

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
  check "heartbeat: record 4 active (the revert's rewrite)" [ "$before" = 4 ]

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
