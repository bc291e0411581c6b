#!/bin/sh
# The rig's scenarios, run on a kernel with a vcan interface $RIG_IF: psocald is the unit,
# psocalctl the host, canplayer replays a simulated front-end, candump records the bus.
#
#   scenarios.sh recalibration | faults
set -u
IF=$RIG_IF
BIN=$RIG_BIN
W=$RIG_WORK
NODE=3
. "$(dirname "$0")/common.sh"

json_field() {  # json_field FILE JQ-FILTER
  jq -r "$2" "$1"
}

setup() {  # setup POSE_TIMEOUT_MS
  mkdir -p "$W/store"
  echo 000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f > "$W/device.key"
  chmod 600 "$W/device.key"  # group- or world-readable key files are refused
  cat > "$W/psocald.json" <<JSON
{
  "can": {"interface": "$IF", "node_id": $NODE},
  "storage_dir": "$W/store",
  "device_key_file": "$W/device.key",
  "pulses": {"source": "can", "gate_us": 10000},
  "sensor": {"scale": [560000, 560000, 560000]},
  "thresholds": {"max_dwell_s": 2.5},
  "calibration": {"pose_timeout_ms": $1, "calibration_timeout_ms": 120000},
  "auth": {"modes": ["interlock", "challenge"]}
}
JSON
  "$BIN/psocal-frontend-log" -n $NODE -i "$IF" -o "$W/poses.log"
  "$BIN/psocal-frontend-log" -n $NODE -i "$IF" -o "$W/aged.log" --scale-change 0.01
  candump -L "$IF" > "$W/traffic.log" 2>/dev/null &
  CANDUMP=$!
}

start_daemon() {
  "$BIN/psocald" -c "$W/psocald.json" 2>> "$W/psocald.log" &
  DAEMON=$!
  sleep 0.3
}

wait_for_log() {  # wait_for_log FILE PATTERN SECONDS: until the daemon has logged PATTERN
  i=0
  while [ $i -lt $(($3 * 10)) ] && ! grep -q "$2" "$1" 2>/dev/null; do
    sleep 0.1
    i=$((i + 1))
  done
}

stop_daemon() {
  kill -TERM "$DAEMON" 2>/dev/null
  wait "$DAEMON"
  DAEMON_RC=$?
}

replay() {  # replay LOG [fast]: paced by the log's timestamps, or as fast as canplayer can
  frames=$(grep -c '^(' "$1")
  t0=$(now)
  if [ "${2:-}" = fast ]; then
    canplayer -I "$1" -t -g 0 "$IF=$IF"
  else
    canplayer -I "$1" "$IF=$IF"
  fi
  awk "BEGIN{printf \"%.0f\", $frames / ($(now) - $t0)}"
}

self_calibrate() {
  check "empty storage: the unit self-calibrates at power-up" wait_for_state collecting 5
  rate=$(replay "$W/poses.log")
  say "self-calibration poses replayed at $rate frames/s"
  check "self-calibration stored" wait_for_state idle 30
  check "calibration_valid after self-calibration" \
    grep -q calibration_valid "$W/status.json"
}

scenario_recalibration() {
  setup 20000
  start_daemon
  self_calibrate

  t0=$(now)
  ctl --json calibrate > "$W/calibrate.json" &
  CAL=$!
  sleep 0.5
  ctl --json monitor --duration 2 > "$W/monitor.json" &
  MONITOR=$!
  rate=$(replay "$W/aged.log")
  wait $MONITOR
  wait $CAL
  cal_rc=$?
  say "CAN-triggered recalibration: $(elapsed "$t0") s, poses replayed at $rate frames/s"
  check "psocalctl calibrate exits 0" [ $cal_rc -eq 0 ]
  check "result passes" [ "$(json_field "$W/calibrate.json" .pass)" = true ]
  check "unit awaits commit" [ "$(json_field "$W/calibrate.json" .state)" = awaiting_commit ]

  # monitor: decoded frames, kernel receive timestamps (SO_TIMESTAMP) in order and on the
  # wall clock.
  check "monitor decoded the replayed pulse frames and the unit's status frames" \
    sh -c "jq -r .type '$W/monitor.json' | grep -qx pulse && jq -r .type '$W/monitor.json' | grep -qx status"
  check "monitor: every frame decoded" sh -c "! jq -r .type '$W/monitor.json' | grep -qx undecodable"
  check "monitor: kernel timestamps non-decreasing, within a minute of the wall clock" \
    jq -se --argjson now "$(date +%s)" \
      '[.[].timestamp_us / 1e6] | (. == sort) and all(. > $now - 60 and . < $now + 1)' \
      "$W/monitor.json" > /dev/null

  ctl commit > /dev/null 2>&1
  check "commit without authorisation refused (exit 4)" [ $? -eq 4 ]
  ctl factory-reset > /dev/null 2>&1
  check "factory reset without authorisation refused (exit 4)" [ $? -eq 4 ]
  ctl abort > /dev/null 2>&1
  check "abort of the pending result without authorisation refused (exit 4)" [ $? -eq 4 ]
  ctl calibrate --auto-commit > /dev/null 2>&1
  check "an auto-committing start without authorisation refused (exit 4)" [ $? -eq 4 ]
  chmod 644 "$W/device.key"
  ctl commit --key-file "$W/device.key" > /dev/null 2>&1
  check "a world-readable key file is refused (exit 1)" [ $? -eq 1 ]
  chmod 600 "$W/device.key"
  ctl commit --key-file "$W/wrong.key" > /dev/null 2>&1
  check "commit with an unreadable key file is a usage error (exit 1)" [ $? -eq 1 ]
  ctl commit --key-file "$W/device.key"
  check "commit with challenge-response" [ $? -eq 0 ]

  ctl --json params > "$W/params.json"
  check "params read back" [ $? -eq 0 ]
  ka11=$(json_field "$W/params.json" .parameters.Ka11.value)
  say "Ka11 = $ka11 (aged sensor: 569559.2)"
  check "Ka11 matches the aged sensor within 60 counts/g" \
    awk "BEGIN{d = $ka11 - 569559.2; exit !(d < 60 && d > -60)}"

  stop_daemon
  check "psocald stops cleanly on SIGTERM" [ "$DAEMON_RC" -eq 0 ]
  start_daemon  # power cycle
  check "after restart the unit is idle" wait_for_state idle 5
  ctl --json params > "$W/params2.json"
  check "the committed calibration survived the restart" \
    [ "$(json_field "$W/params2.json" .parameters.Ka11.value)" = "$ka11" ]
  ctl revert --key-file "$W/device.key" > /dev/null
  check "revert with challenge-response" [ $? -eq 0 ]
  ctl --json params > "$W/params3.json"
  check "revert restores the self-calibration" \
    [ "$(json_field "$W/params3.json" .parameters.Ka11.value)" != "$ka11" ]
  stop_daemon

  kill "$CANDUMP" 2>/dev/null
  check "candump saw pulse frames" grep -q " 103#" "$W/traffic.log"
  check "candump saw acks" grep -q " 213#" "$W/traffic.log"
  check "candump saw status frames" grep -q " 303#" "$W/traffic.log"
  check "candump saw heartbeats" grep -q " 313#" "$W/traffic.log"
  check "candump saw all ten result items" \
    [ "$(grep -o ' 4[0-9]3#' "$W/traffic.log" | sort -u | wc -l)" -eq 10 ]
  check "journald priorities on stderr" grep -q '^<6>psocald: ' "$W/psocald.log"
}

scenario_faults() {
  setup 5000
  start_daemon
  self_calibrate

  # A flood on another identifier must not disturb a calibration. The flooding node is another
  # board on a real bus; here it shares the unit's CPU, so it runs at the lowest priority.
  nice -n 19 cangen "$IF" -I 555 -L 8 -D i -g 0 -p 1 > /dev/null 2>&1 &
  FLOOD=$!
  sleep 0.3
  ctl --json calibrate > "$W/flood.json" &
  CAL=$!
  sleep 0.5
  rate=$(replay "$W/aged.log")
  wait $CAL
  cal_rc=$?
  kill "$FLOOD" 2>/dev/null
  wait "$FLOOD" 2>/dev/null
  flood_frames=$(grep -c ' 555#' "$W/traffic.log")
  say "flood: $flood_frames frames of 0x555 logged; poses replayed at $rate frames/s"
  check "calibration under a cangen flood passes" [ $cal_rc -eq 0 ]
  ctl abort --key-file "$W/device.key" > /dev/null
  check "authorised abort of the result awaiting commit" [ $? -eq 0 ]

  # Pulse frames at the fastest rate canplayer sends; psocalctl as a technician sees it.
  ctl calibrate > "$W/fast.txt" 2>&1 &
  CAL=$!
  sleep 0.5
  rate=$(replay "$W/aged.log" fast)
  wait $CAL
  fast_rc=$?
  say "unpaced replay: $rate frames/s, calibrate exit $fast_rc"
  check "unpaced replay: the calibration passes" [ $fast_rc -eq 0 ]
  check "calibrate: a progress bar, the poses to take in words, the verdict" \
    sh -c "grep -q '\] 100%' '$W/fast.txt' && grep -q '^turn the unit: z axis up' '$W/fast.txt' &&
           grep -q '^verdict: pass' '$W/fast.txt'"
  ctl abort --key-file "$W/device.key" > /dev/null 2>&1

  # Lost and reordered pulse frames are seen and reported.
  "$BIN/psocal-frontend-log" -n $NODE -i "$IF" -o "$W/lossy.log" --drop-every 40 --swap-every 97
  ctl --json calibrate > "$W/lossy.json" &
  CAL=$!
  sleep 0.5
  replay "$W/lossy.log" > /dev/null
  wait $CAL
  ctl abort --key-file "$W/device.key" > /dev/null 2>&1
  check "lost / out-of-order pulse frames logged" \
    grep -q 'lost or out-of-order pulse frames' "$W/psocald.log"

  # The interface goes down and comes back: the daemon carries on.
  ip link set "$IF" down
  sleep 1
  ip link set "$IF" up
  sleep 0.3
  check "daemon survives interface down/up" kill -0 "$DAEMON"
  check "unit answers after interface down/up" wait_for_state idle 5

  # Controller error frames, as a CAN driver reports them (on vcan, sent by another socket):
  # error-passive, bus-off, restarted. Each is logged as the bus state changes and counted.
  for frame in 20000004#0020000000000000 20000040#0000000000000000 20000100#0000000000000000; do
    cansend "$IF" "$frame"
    sleep 0.3
  done
  check "error frame: error-passive logged" grep -q 'CAN controller error-passive' "$W/psocald.log"
  check "error frame: bus-off logged" grep -q 'CAN controller bus-off' "$W/psocald.log"
  check "error frame: restarted, error-active logged" \
    grep -q 'CAN controller error-active' "$W/psocald.log"
  check "unit answers after the error frames" wait_for_state idle 5

  # A slow bus: a token bucket on the interface passes about 150 frames/s and holds a few, so the
  # unit's burst of ten result frames (params) meets ENOBUFS; the frames wait in its bounded
  # queue and are retried, none dropped.
  tc qdisc add dev "$IF" root tbf rate 20kbit burst 80 limit 32
  ctl --json params > "$W/params-slow.json"
  slow_rc=$?
  tc qdisc del dev "$IF" root
  check "slow bus: params read back in full" \
    sh -c "[ $slow_rc -eq 0 ] && [ \"\$(jq '.parameters | length' '$W/params-slow.json')\" -ge 9 ]"

  # CAN FD: with the interface's MTU at CANFD_MTU and "can": {"fd": true}, an FD pulse frame
  # of 8 bytes is taken like a classic one and a 12-byte one is counted as malformed.
  stop_daemon
  mtu=$(cat "/sys/class/net/$IF/mtu")
  ip link set "$IF" down && ip link set "$IF" mtu 72 && ip link set "$IF" up
  jq '.can.fd = true' "$W/psocald.json" > "$W/psocald-fd.json"
  "$BIN/psocald" -c "$W/psocald-fd.json" 2> "$W/psocald-fd.log" &
  DAEMON=$!
  wait_for_log "$W/psocald-fd.log" 'started: node' 10
  check "CAN FD: psocald accepts FD frames on an FD interface" \
    grep -q 'CAN FD frames accepted' "$W/psocald-fd.log"
  cansend "$IF" 10$NODE##0DAFFCB01A0660100
  cansend "$IF" 10$NODE##0DAFFCB01A0660100DAFFCB01
  sleep 0.3
  stop_daemon
  check "CAN FD: the 8-byte FD frame received, the 12-byte one malformed" \
    sh -c "grep -q 'counters: frames 1 ' '$W/psocald-fd.log' && grep -q ' malformed 1 ' '$W/psocald-fd.log'"
  ip link set "$IF" down && ip link set "$IF" mtu 16 && ip link set "$IF" up
  "$BIN/psocald" -c "$W/psocald-fd.json" 2> "$W/psocald-classic.log" &
  DAEMON=$!
  wait_for_log "$W/psocald-classic.log" 'started: node' 10
  stop_daemon
  check "CAN FD asked for on a classic interface: not enabled" \
    sh -c "grep -q 'started: node' '$W/psocald-classic.log' &&
           ! grep -q 'CAN FD frames accepted' '$W/psocald-classic.log'"
  ip link set "$IF" down && ip link set "$IF" mtu "$mtu" && ip link set "$IF" up
  start_daemon
  check "unit answers again after the MTU changes" wait_for_state idle 5

  # The front-end stops mid-calibration: the pose timeout ends it, reported as timeout.
  "$BIN/psocal-frontend-log" -n $NODE -i "$IF" -o "$W/short.log" --poses 3
  ctl --json calibrate --stall 20 > "$W/stopped.json" &
  CAL=$!
  sleep 0.5
  replay "$W/short.log" > /dev/null
  wait $CAL
  stopped_rc=$?
  check "stopped front-end: calibrate exits 5" [ $stopped_rc -eq 5 ]
  check "stopped front-end reported as timeout" \
    [ "$(json_field "$W/stopped.json" .last_error)" = timeout ]

  stop_daemon
  kill "$CANDUMP" 2>/dev/null
  check "psocald stops cleanly" [ "$DAEMON_RC" -eq 0 ]
  grep 'counters\|can:' "$W/psocald.log" | tail -n 2
  check "pulse gaps counted" grep -q 'pulse_gaps [1-9]' "$W/psocald.log"
  check "ENOBUFS on the slow bus: frames retried" grep -q ' retried [1-9]' "$W/psocald.log"
  check "error frames counted: bus_off 1 controller 1 restarted 1" \
    grep -q 'bus_off 1 controller 1 restarted 1 ' "$W/psocald.log"
}

scenario_fleet() {
  # A production line: sixteen units, node ids 0-15, on one bus. Each psocald has its own
  # configuration and storage; each unit its own front-end's pulse frames (the sixteen logs
  # merged by time); psocalctl fleet calibrates all sixteen at once. Kept short for UML's one
  # CPU: 1 s dwells (0.5 s minimum) and 0.3 s turns, and a 20 ms poll timeout, so sixteen idle
  # daemons do not wake 16,000 times a second (frames still wake them at once).
  units=$(seq 0 15)
  mkdir -p "$W"
  echo 000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f > "$W/device.key"
  chmod 600 "$W/device.key"
  for n in $units; do
    mkdir -p "$W/store$n"
    cat > "$W/psocald$n.json" <<JSON
{
  "can": {"interface": "$IF", "node_id": $n},
  "storage_dir": "$W/store$n",
  "device_key_file": "$W/device.key",
  "pulses": {"source": "can", "gate_us": 10000},
  "sensor": {"scale": [560000, 560000, 560000]},
  "poll_timeout_ms": 20,
  "thresholds": {"min_dwell_s": 0.5, "max_dwell_s": 2.5},
  "calibration": {"pose_timeout_ms": 120000, "calibration_timeout_ms": 300000},
  "auth": {"modes": ["interlock", "challenge"]}
}
JSON
    "$BIN/psocal-frontend-log" -n $n -i "$IF" -o "$W/poses$n.log" --dwell 1 --turn 0.3
  done
  sort -s -k1,1 "$W"/poses*.log > "$W/fleet.log"
  # A large receive buffer: on UML's one CPU candump falls behind sixteen daemons' traffic.
  candump -r 8388608 -L "$IF" > "$W/traffic.log" 2>/dev/null &
  CANDUMP=$!
  pids=""
  for n in $units; do
    "$BIN/psocald" -c "$W/psocald$n.json" 2>> "$W/psocald$n.log" &
    pids="$pids $!"
  done
  sleep 1
  # Blank storage: each unit starts its power-up self-calibration; the line aborts them (an
  # abort of a self-calibration needs authorisation: challenge-response with the device key)
  # and calibrates all sixteen at once instead.
  aborted=0
  for n in $units; do
    "$BIN/psocalctl" -i "$IF" -n $n abort --key-file "$W/device.key" > /dev/null 2>&1 &&
      aborted=$((aborted + 1))
  done
  check "all sixteen units answer (self-calibrations aborted)" [ $aborted -eq 16 ]

  t0=$(now)
  "$BIN/psocalctl" -i "$IF" --json fleet --nodes 0-15 --stall 120 > "$W/fleet.json" &
  FLEET=$!
  sleep 0.5
  rate=$(replay "$W/fleet.log" fast)
  wait $FLEET
  fleet_rc=$?
  say "sixteen units calibrated at once in $(elapsed "$t0") s; $(grep -c '^(' "$W/fleet.log") pulse frames replayed at $rate frames/s"
  check "psocalctl fleet exits 0" [ $fleet_rc -eq 0 ]
  check "sixteen results, all passing" \
    [ "$(jq -s '[.[] | select(.node != null and .pass)] | length' "$W/fleet.json")" -eq 16 ]
  check "every unit's Ka11 within 60 counts/g of the sensor's 563920" \
    jq -se '[.[] | select(.node != null) | .parameters.Ka11.value - 563920 |
             (if . < 0 then -. else . end) < 60] | length == 16 and all' "$W/fleet.json"
  check "psocalctl lost no frame in the kernel" \
    [ "$(jq -s '.[] | select(.summary) | .summary.lost_in_kernel' "$W/fleet.json")" -eq 0 ]

  for pid in $pids; do kill -TERM "$pid" 2>/dev/null; done
  for pid in $pids; do wait "$pid"; done
  kill "$CANDUMP" 2>/dev/null
  gaps=0
  for n in $units; do
    grep -q 'pulse_gaps 0 ' "$W/psocald$n.log" || gaps=$((gaps + 1))
    grep -q 'lost_in_kernel 0' "$W/psocald$n.log" || gaps=$((gaps + 1))
  done
  check "no unit saw a lost pulse frame or lost one in the kernel" [ $gaps -eq 0 ]
  say "bus: $("$BIN/psocal-sim" busload "$W/traffic.log")"
}

scenario_soak() {
  # A real-time soak of one psocald, bounded to about a minute: recalibrations, commits
  # without authorisation (refused), commits with challenge-response, commits while the
  # storage fails (a directory where the slot's temporary file goes: every write fails), and
  # restarts (SIGTERM and SIGKILL). The committed calibration is never changed by what was
  # refused or failed, survives every restart, and the daemon's open files and resident
  # memory stay flat across cycles.
  setup 20000
  jq '.poll_timeout_ms = 20 | .thresholds.min_dwell_s = 0.5' "$W/psocald.json" > "$W/soak.json"
  mv "$W/soak.json" "$W/psocald.json"
  "$BIN/psocal-frontend-log" -n $NODE -i "$IF" -o "$W/soak-a.log" --dwell 1 --turn 0.3
  "$BIN/psocal-frontend-log" -n $NODE -i "$IF" -o "$W/soak-b.log" --dwell 1 --turn 0.3 \
    --scale-change 0.01
  start_daemon
  check "soak: the unit self-calibrates at power-up" wait_for_state collecting 5
  replay "$W/soak-a.log" fast > /dev/null
  check "soak: self-calibration stored" wait_for_state idle 30
  ka11() { ctl --json params > "$W/p.json" 2>/dev/null && json_field "$W/p.json" .parameters.Ka11.value; }
  committed=$(ka11)
  fds() { ls "/proc/$DAEMON/fd" | wc -l; }
  rss() { awk '/^VmRSS/ {print $2}' "/proc/$DAEMON/status"; }
  fds0=$(fds)
  cycles=0 refused=0 commits=0 storage_errors=0 restarts=0 lost=0 changed=0 leaks=0 failed=0
  growth=0
  soak_t0=$(now)  # not t0: replay() sets that
  # 45 s of cycles, at least three (a storage error and a restart among them).
  while awk "BEGIN{exit !($(now) - $soak_t0 < 45)}" || [ $cycles -lt 3 ]; do
    cycles=$((cycles + 1))
    log=$W/soak-a.log
    [ $((cycles % 2)) -eq 0 ] && log=$W/soak-b.log
    ctl calibrate > /dev/null 2>&1 &
    CAL=$!
    wait_for_state collecting 10  # psocalctl may start slowly; the poses must not go first
    replay "$log" fast > /dev/null
    wait $CAL || { say "cycle $cycles: calibrate exit $?"; failed=$((failed + 1)); }
    ctl commit > /dev/null 2>&1
    [ $? -eq 4 ] && refused=$((refused + 1))
    [ "$(ka11)" = "$committed" ] || changed=$((changed + 1))
    case $((cycles % 3)) in
      0)  # the storage fails: the commit must say so and lose nothing
        mkdir "$W/store/slot0.bin.tmp" "$W/store/slot1.bin.tmp"
        ctl commit --key-file "$W/device.key" > /dev/null 2>&1 && changed=$((changed + 1))
        storage_errors=$((storage_errors + 1))
        rmdir "$W/store/slot0.bin.tmp" "$W/store/slot1.bin.tmp"
        ctl abort --key-file "$W/device.key" > /dev/null 2>&1
        [ "$(ka11)" = "$committed" ] || changed=$((changed + 1)) ;;
      *)
        if ctl commit --key-file "$W/device.key" > /dev/null 2>&1; then
          commits=$((commits + 1))
          committed=$(ka11)
        fi ;;
    esac
    [ "$(fds)" -eq "$fds0" ] || leaks=$((leaks + 1))
    # Resident memory over one daemon's life (two cycles): after its first and its second.
    [ $((cycles % 2)) -eq 1 ] && rss_first=$(rss)
    if [ $((cycles % 2)) -eq 0 ]; then
      rss_last=$(rss)
      [ $((rss_last - rss_first)) -gt $growth ] && growth=$((rss_last - rss_first))
    fi
    if [ $((cycles % 2)) -eq 0 ]; then  # a restart, every other one a crash
      if [ $((cycles % 4)) -eq 0 ]; then kill -KILL "$DAEMON"; wait "$DAEMON" 2>/dev/null; else stop_daemon; fi
      start_daemon
      restarts=$((restarts + 1))
      wait_for_state idle 5 || lost=$((lost + 1))
      [ "$(ka11)" = "$committed" ] || lost=$((lost + 1))
      [ "$(fds)" -eq "$fds0" ] || leaks=$((leaks + 1))
    fi
  done
  say "soak: $cycles cycles in $(elapsed "$soak_t0") s: $commits commits, $refused unauthorised commits refused, $storage_errors failed writes, $restarts restarts; open files $fds0 -> $(fds), resident memory grew at most $growth kB over a daemon's two cycles"
  check "soak: at least three cycles" [ $cycles -ge 3 ]
  check "soak: every recalibration finished" [ $failed -eq 0 ]
  check "soak: resident memory flat (under 256 kB growth over a daemon's two cycles)" [ $growth -lt 256 ]
  check "soak: every commit without authorisation refused" [ $refused -eq $cycles ]
  check "soak: commits with challenge-response" [ $commits -ge 1 ]
  check "soak: nothing refused or failed changed the calibration" [ $changed -eq 0 ]
  check "soak: every restart kept the committed calibration" [ $lost -eq 0 ]
  check "soak: open files flat" [ $leaks -eq 0 ]
  stop_daemon
  kill "$CANDUMP" 2>/dev/null
  check "soak: psocald stops cleanly" [ "$DAEMON_RC" -eq 0 ]
}

case "$1" in
  recalibration) scenario_recalibration ;;
  faults) scenario_faults ;;
  fleet) scenario_fleet ;;
  soak) scenario_soak ;;
  *) echo "unknown scenario $1"; exit 2 ;;
esac
finish
