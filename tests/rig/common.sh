# Helpers shared by the rig's scenario scripts (scenarios.sh, gpio-scenarios.sh), sourced
# after IF, BIN, W and NODE are set.
failures=0
say() { echo "rig: $*"; }
check() {  # check DESCRIPTION COMMAND...: records a failure, carries on
  what=$1; shift
  if "$@"; then say "ok   $what"; else say "FAIL $what"; failures=$((failures + 1)); fi
}
ctl() { "$BIN/psocalctl" -i "$IF" -n $NODE "$@"; }
now() { date +%s.%N; }
elapsed() { awk "BEGIN{printf \"%.2f\", $(now) - $1}"; }

wait_for_state() {  # wait_for_state STATE SECONDS: polls the unit's status, leaves it in status.json
  i=0
  while [ $i -lt $(($2 * 5)) ]; do
    ctl --json status > "$W/status.json" 2>/dev/null &&
      [ "$(jq -r .state "$W/status.json")" = "$1" ] && return 0
    sleep 0.2
    i=$((i + 1))
  done
  return 1
}

finish() {  # the scenario's verdict as the exit status
  say "$failures failure(s)"
  [ $failures -eq 0 ]
}
