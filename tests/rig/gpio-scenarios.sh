#!/bin/sh
# The GPIO rig's scenarios, run in the qemu guest of gpio-run.sh: a gpio-sim chip carries the
# board's lines (names as in firmware/linux/dist/psocald.json, plus the six pulse lines);
# writing pull-up / pull-down to a line's sim_gpioN/pull drives an input, sim_gpioN/value
# reads an output. psocald and psocalctl talk over vcan0.
#
#   gpio-scenarios.sh lines | strap | pulses
set -u
IF=$RIG_IF
BIN=$RIG_BIN
W=$RIG_WORK
NODE=5
PAUSE=/run/psocal-rig-pause-$$  # a FIFO nobody writes: busybox read -t on it is a short sleep
. "$(dirname "$0")/common.sh"

# Offsets on the simulated chip.
LED=0 STRAP=1 INTERLOCK=2 XP=3 XM=4 YP=5 YM=6 ZP=7 ZM=8
NAMES="psocal-led psocal-strap psocal-interlock psocal-x+ psocal-x- psocal-y+ psocal-y- psocal-z+ psocal-z-"

make_chip() {
  cfs=/sys/kernel/config/gpio-sim/psocal-rig-$$
  mkdir "$cfs" "$cfs/bank0" || return 1
  echo 9 > "$cfs/bank0/num_lines"
  echo psocal-board > "$cfs/bank0/label"
  i=0
  for name in $NAMES; do
    mkdir "$cfs/bank0/line$i" && echo "$name" > "$cfs/bank0/line$i/name"
    i=$((i + 1))
  done
  echo 1 > "$cfs/live" || return 1
  CHIP=$(cat "$cfs/bank0/chip_name")
  SIM=/sys/devices/platform/$(cat "$cfs/dev_name")/$CHIP
  say "gpio-sim chip $CHIP ($SIM)"
}
remove_chip() {
  rm -f "$PAUSE"
  [ -d "${cfs:-}" ] || return 0
  echo 0 > "$cfs/live"
  for line in "$cfs"/bank0/line*; do rmdir "$line"; done
  rmdir "$cfs/bank0" "$cfs"
}
pull() { echo "pull-$2" > "$SIM/sim_gpio$1/pull"; }  # pull OFFSET up|down
inject() {  # inject OFFSET N [BURST]: N rising edges; a 2 ms pause after every BURST of them
  burst=0
  [ -n "${3:-}" ] && burst=${RIG_BURST:-$3}
  # busybox ash: its read -t takes fractions, a pause without a fork. At nice 19: real edges
  # do not take the reader's CPU, and six injectors at normal priority can starve it.
  nice -n 19 busybox sh -c 'exec 3> "$1" 4<> "$4"; n=0 b=0
    while [ $n -lt "$2" ]; do
      echo pull-up >&3; echo pull-down >&3; n=$((n + 1)) b=$((b + 1))
      if [ "$3" -gt 0 ] && [ $b -ge "$3" ]; then read -t 0.002 x <&4; b=0; fi
    done' inject "$SIM/sim_gpio$1/pull" "$2" "$burst" "$PAUSE"
}

# led_pattern SECONDS: samples the LED line every 10 ms (busybox ash: its read -t takes
# fractions, so the pause costs no fork and the daemon keeps the CPU between samples); prints
# "TRANSITIONS ON-PERCENT SAMPLES".
led_pattern() {
  busybox sh -c 'exec 4<> "$3"; n=0 on=0 changes=0 last=
    while [ $n -lt "$2" ]; do
      read -r v < "$1"
      [ "$v" = 1 ] && on=$((on + 1))
      [ -n "$last" ] && [ "$v" != "$last" ] && changes=$((changes + 1))
      last=$v n=$((n + 1))
      read -t 0.01 x <&4
    done
    echo "$changes $((on * 100 / n)) $n"' led "$SIM/sim_gpio$LED/value" $(($1 * 100)) "$PAUSE"
}

start_daemon() {  # start_daemon CONFIG
  "$BIN/psocald" -c "$1" 2>> "$W/psocald.log" &
  daemon=$!
}
stop_daemon() { kill -TERM $daemon; wait $daemon; }
blinks_fast() { [ $1 -ge 6 ] && [ $2 -ge 25 ] && [ $2 -le 75 ]; }  # blinks_fast CHANGES ON-%

# write_config FILE [STATUS_LED_NAME [STRAP_BIAS [PULSE_SOURCE]]]: the board's configuration;
# pulses from the GPIO lines unless PULSE_SOURCE is can.
write_config() {
  if [ "${4:-gpio}" = can ]; then
    pulses='{"source": "can", "gate_us": 10000}'
  else
    pulses='{"source": "gpio", "gate_us": 10000, "chip": "'$CHIP'",
             "lines": {"x+": "psocal-x+", "x-": "psocal-x-", "y+": "psocal-y+",
                       "y-": "psocal-y-", "z+": "psocal-z+", "z-": "psocal-z-"}}'
  fi
  cat > "$1" <<JSON
{
  "can": {"interface": "$IF", "node_id": $NODE},
  "storage_dir": "$W/store",
  "poll_timeout_ms": 1,
  "pulses": $pulses,
  "gpio": {
    "chip": "$CHIP",
    "status_led": {"name": "${2:-psocal-led}"},
    "calibrate_strap": {"name": "psocal-strap", "active_low": true, "bias": "${3:-pull-up}"},
    "service_interlock": {"name": "psocal-interlock", "active_low": true, "bias": "pull-up"}
  },
  "sensor": {"scale": [560000, 560000, 560000]},
  "thresholds": {"max_dwell_s": 2.5},
  "auth": {"modes": ["interlock"]}
}
JSON
}

flags_have() { ctl --json status > "$W/status.json" 2>/dev/null && jq -r .flags "$W/status.json" | grep -q "$1"; }
flags_lack() { ctl --json status > "$W/status.json" 2>/dev/null && ! jq -r .flags "$W/status.json" | grep -q "$1"; }

scenario_lines() {
  mkdir -p "$W/store"
  write_config "$W/psocald.json"
  gpioinfo "$CHIP" > "$W/gpioinfo-before.txt"
  check "gpioinfo lists the board's named lines" grep -q '"psocal-interlock"' "$W/gpioinfo-before.txt"

  # Empty storage: self-calibration at boot (the strap at boot is the strap scenario's).
  t0=$(now)
  start_daemon "$W/psocald.json"
  check "self-calibration starts at boot (state collecting over CAN)" wait_for_state collecting 20
  say "psocald up and answering in $(elapsed "$t0") s"
  check "psocald logged its GPIO pulse source" grep -q 'pulses from GPIO' "$W/psocald.log"
  check "psocald logged the collecting state" grep -q 'state collecting' "$W/psocald.log"
  gpioinfo "$CHIP" > "$W/gpioinfo-running.txt"
  check "all nine lines are held by consumer psocal" \
    test "$(grep -c '"psocal" *\(input\|output\)' "$W/gpioinfo-running.txt")" -eq 9
  check "the LED is an output" grep -q '"psocal-led" *"psocal" *output' "$W/gpioinfo-running.txt"
  check "strap and interlock are active-low inputs" \
    test "$(grep -c '"psocal-\(strap\|interlock\)" *"psocal" *input *active-low' "$W/gpioinfo-running.txt")" -eq 2
  check "strap and interlock are requested with pull-up" \
    test "$(grep '"psocal-\(strap\|interlock\)"' "$W/gpioinfo-running.txt" | grep -c 'pull-up')" -eq 2

  set -- $(led_pattern 3)
  say "LED while collecting: $1 changes, on $2 % of $3 samples (fast blink: 8 changes/s, 50 %)"
  check "the LED blinks fast while collecting" blinks_fast $1 $2

  check "interlock released: not unlocked" flags_lack unlocked
  pull $INTERLOCK down
  check "interlock asserted (line low): status reports unlocked" flags_have unlocked
  pull $INTERLOCK up
  check "interlock released again: locked" flags_lack unlocked

  inject $XP 200 8
  ctl abort > /dev/null 2>&1
  check "abort of the power-up self-calibration refused while the interlock is released" \
    test $? -eq 4
  pull $INTERLOCK down
  check "abort over CAN with the interlock asserted" ctl abort
  pull $INTERLOCK up
  check "state idle after abort" wait_for_state idle 10
  set -- $(led_pattern 3)
  say "LED while idle without calibration: $1 changes, on $2 % of $3 samples (100 ms flash/s)"
  check "the LED flashes briefly once a second when idle and uncalibrated" \
    sh -c "[ $1 -ge 2 ] && [ $2 -ge 2 ] && [ $2 -le 25 ]"

  stop_daemon
  check "psocald stops on SIGTERM with status 0" test $? -eq 0
  say "$(grep counters "$W/psocald.log")"
  samples=$(sed -n 's/.*counters:.* samples \([0-9]*\) .*/\1/p' "$W/psocald.log")
  check "psocald took pulse samples from the GPIO source" test "${samples:-0}" -gt 100
  check "no pulse overruns" grep -q 'pulse_overruns 0 ' "$W/psocald.log"
  check "the lines are released" sh -c "! gpioinfo $CHIP | grep -q '\"psocal\"'"

  # Faults: a line another consumer holds, a line that does not exist.
  gpioset --mode=signal "$CHIP" $LED=1 &
  holder=$!
  sleep 0.5
  "$BIN/psocald" -c "$W/psocald.json" 2> "$W/psocald-busy.log"; rc=$?
  kill -TERM $holder; wait $holder 2>/dev/null
  check "a busy LED line: exit 2" test $rc -eq 2
  check "a busy LED line: logged" grep -q '<3>psocald: GPIO' "$W/psocald-busy.log"
  write_config "$W/missing.json" psocal-no-such-line
  "$BIN/psocald" -c "$W/missing.json" 2> "$W/psocald-missing.log"; rc=$?
  check "a missing line: exit 2" test $rc -eq 2
  check "a missing line: logged by name" grep -q "psocal-no-such-line' not found" "$W/psocald-missing.log"
}

replay_poses() {  # the twelve poses' pulse frames, paced by the log's timestamps
  canplayer -I "$W/poses.log" "$IF=$IF"
}
calibration_stored() {
  wait_for_state idle 30 && jq -r .flags "$W/status.json" | grep -q calibration_valid
}

scenario_strap() {
  # The strap with bias as-is, as on a board with its own pull-up resistor: gpio-sim's pull,
  # set before psocald starts, is then the level psocald reads at boot. (A bias psocald
  # requests would replace it.) The poses' pulses come over CAN from a simulated front-end.
  mkdir -p "$W/store"
  write_config "$W/psocald.json" psocal-led as-is can
  "$BIN/psocal-frontend-log" -n $NODE -i "$IF" -o "$W/poses.log"
  pull $STRAP up

  start_daemon "$W/psocald.json"
  check "empty storage, strap released: self-calibration at boot" wait_for_state collecting 20
  replay_poses
  check "the self-calibration is stored" calibration_stored
  stop_daemon
  check "psocald stops on SIGTERM with status 0" test $? -eq 0

  t0=$(now)
  start_daemon "$W/psocald.json"
  check "stored calibration, strap released: idle at boot" wait_for_state idle 20
  say "boot to idle with a stored calibration: $(elapsed "$t0") s"
  check "  with the stored calibration valid" flags_have calibration_valid
  check "the strap is requested as-is (no bias)" \
    sh -c "gpioinfo $CHIP | grep '\"psocal-strap\"' | grep -q 'active-low' &&
           ! gpioinfo $CHIP | grep '\"psocal-strap\"' | grep -q 'pull-'"
  set -- $(led_pattern 2)
  say "LED when calibrated: $1 changes, on $2 % of $3 samples (solid)"
  check "the LED is solid on when calibrated" sh -c "[ $1 -eq 0 ] && [ $2 -eq 100 ]"
  stop_daemon

  stored_before=$(cat "$W"/store/* | md5sum)
  pull $STRAP down  # asserted: the line is active-low
  t0=$(now)
  start_daemon "$W/psocald.json"
  check "stored calibration, strap asserted at boot: self-calibration" wait_for_state collecting 20
  say "boot to collecting with the strap asserted: $(elapsed "$t0") s"
  check "  the stored calibration stays active meanwhile" flags_have calibration_valid
  set -- $(led_pattern 2)
  say "LED while self-calibrating: $1 changes, on $2 % of $3 samples (fast blink: 8 changes/s)"
  check "the LED blinks fast while self-calibrating" blinks_fast $1 $2
  pull $STRAP up  # released again: the calibration it started carries on
  replay_poses
  check "the strap's self-calibration is stored" calibration_stored
  check "  as a new record beside the first (two slots)" \
    sh -c "[ \"\$(cat '$W'/store/* | md5sum)\" != '$stored_before' ] && [ \$(ls '$W/store' | wc -l) -eq 2 ]"
  stop_daemon
  check "  and psocald stops with status 0" test $? -eq 0
  say "$(grep counters "$W/psocald.log" | tail -n 1)"
  check "no storage failures" sh -c "! grep counters '$W/psocald.log' | grep -qv 'storage_failures 0'"
}

start_counter() {
  rm -f "$W/ready"
  "$BIN/psocal-gpio-count" --chip "$CHIP" --x-up psocal-x+ --x-down psocal-x- \
    --y-up psocal-y+ --y-down psocal-y- --z-up psocal-z+ --z-down psocal-z- \
    --ready-file "$W/ready" > "$W/count-$1.json" 2> "$W/count-$1.err" &
  counter=$!
  i=0
  while [ ! -f "$W/ready" ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
}
stop_counter() { kill -TERM $counter; wait $counter; }
field() { jq -r "$2" "$W/count-$1.json"; }

lossless() {  # lossless RUN EDGES NETS: all counted, nets right, no overrun, gap or drop
  check "$1: every edge counted" test "$(field $1 .edges)" -eq $2
  check "$1: nets x,y,z = $3" test "$(field $1 '.net | map(tostring) | join(",")')" = "$3"
  check "$1: no overrun, gap or dropped gate" \
    test "$(field $1 '.overruns + .gaps + .buffer_full + .dropped_gates')" -eq 0
}
rate() { awk "BEGIN{printf \"%.0f\", $1 / $2}"; }

scenario_pulses() {
  # Each line its own count, so a swapped or lost line shows in the nets. Paced: a pause after
  # every 8 edges (the kernel buffers 16 per line), one line after the other.
  start_counter paced
  t0=$(now)
  inject $XP 600 8; inject $XM 200 8; inject $YP 150 8
  inject $YM 450 8; inject $ZP 500 8; inject $ZM 100 8
  t=$(elapsed "$t0")
  stop_counter
  say "paced, one line at a time: 2000 edges in $t s ($(rate 2000 $t) edges/s): $(cat "$W/count-paced.json")"
  lossless paced 2000 400,-300,400

  # All six lines at once, each paced.
  start_counter parallel
  t0=$(now)
  inject $XP 300 8 & a=$!; inject $XM 100 8 & b=$!; inject $YP 100 8 & c=$!
  inject $YM 300 8 & d=$!; inject $ZP 250 8 & e=$!; inject $ZM 50 8 & f=$!
  wait $a $b $c $d $e $f
  t=$(elapsed "$t0")
  stop_counter
  say "paced, six lines at once: 1100 edges in $t s ($(rate 1100 $t) edges/s): $(cat "$W/count-parallel.json")"
  lossless parallel 1100 200,-200,200

  # Unpaced on one line, as fast as the guest's shell writes: the reader may fall behind the
  # 16-event buffer; what it must never do is lose edges without reporting an overrun.
  start_counter burst
  t0=$(now)
  inject $XP 1000
  t=$(elapsed "$t0")
  stop_counter
  say "unpaced on x+: 1000 edges in $t s ($(rate 1000 $t) edges/s): $(cat "$W/count-burst.json")"
  check "unpaced: no edge lost without an overrun reported" \
    sh -c "[ $(field burst .edges) -eq 1000 ] || [ $(field burst .overruns) -ge 1 ]"
  check "unpaced: nothing counted that was not injected" \
    sh -c "[ $(field burst .edges) -le 1000 ] && [ $(field burst '.net[0]') -eq $(field burst .edges) ]"

  # Fault: the reader stalls while 40 edges arrive on one line; the kernel keeps 16.
  start_counter stalled
  kill -STOP $counter
  inject $XP 40
  sleep 0.2
  kill -CONT $counter
  sleep 0.2
  inject $YP 10
  stop_counter
  say "stalled reader: 40 edges on x+ while stopped, then 10 on y+: $(cat "$W/count-stalled.json")"
  check "stalled: the full kernel buffer is reported as an overrun" \
    sh -c "[ $(field stalled .buffer_full) -ge 1 ] && [ $(field stalled .overruns) -ge 1 ]"
  check "stalled: x lost edges (16 kept of 40), y counted all 10" \
    test "$(field stalled '.net | map(tostring) | join(",")')" = "16,10,0"
}

trap remove_chip EXIT
mkfifo "$PAUSE"
make_chip || { say "FAIL cannot create the gpio-sim chip"; exit 1; }
case ${1:-} in
  lines) scenario_lines ;;
  strap) scenario_strap ;;
  pulses) scenario_pulses ;;
  *) say "unknown scenario ${1:-}"; exit 1 ;;
esac
finish
