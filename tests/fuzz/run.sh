#!/bin/sh
# Runs every libFuzzer target of the fuzz preset for a bounded time, at the lowest priority:
#   tests/fuzz/run.sh BUILD_DIR SECONDS [TARGET...]
# Each target starts from its seed corpus (tests/fuzz/corpus/<name>) and its regression
# inputs, grows a working corpus in BUILD_DIR/fuzz-corpus/<name>, and leaves any failing
# input in BUILD_DIR/fuzz-findings/<name>/. Prints executions and findings per target; exits
# 1 when any target found something (copy the input to tests/fuzz/regressions/<name>/).
set -u
build=$1; seconds=$2; shift 2
here=$(cd "$(dirname "$0")" && pwd)
targets=${*:-"app storage codec candump recording daemon_config calibrator"}
status=0
for t in $targets; do
  bin=$build/bin/psocal-fuzz-$t
  work=$build/fuzz-corpus/$t
  findings=$build/fuzz-findings/$t
  mkdir -p "$work" "$findings"
  seeds=$here/corpus/$t
  regressions=$here/regressions/$t
  [ -d "$regressions" ] || regressions=
  log=$build/fuzz-$t.log
  nice -n 19 "$bin" -max_total_time="$seconds" -print_final_stats=1 -rss_limit_mb=2048 \
    -timeout=10 -artifact_prefix="$findings/" "$work" "$seeds" $regressions >"$log" 2>&1
  rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  found=$(find "$findings" -type f | wc -l)
  echo "$t: ${runs:-?} executions, ${rate:-?}/s, $found finding(s), exit $rc (log $log)"
  [ "$rc" -eq 0 ] && [ "$found" -eq 0 ] || status=1
done
exit $status
