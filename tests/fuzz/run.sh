#!/bin/sh
# Runs every libFuzzer target of the fuzz preset for a bounded time, at the lowest priority:
#   tests/fuzz/run.sh BUILD_DIR SECONDS [TARGET...]
# Each target starts from its seed corpus (tests/fuzz/corpus/<name>) and its regression
# inputs, grows a working corpus in BUILD_DIR/fuzz-corpus/<name>, and leaves every failing
# input in BUILD_DIR/fuzz-findings/<name>/: libFuzzer runs in fork mode and carries on after
# a finding, so one known open finding does not end the run. The timeout per input is
# generous (60 s) because the runs are at nice 19 on a shared machine. Prints executions and
# findings per target; exits 1 when any target found something (triage each input: a fixed
# bug's goes to tests/fuzz/regressions/<name>/, an open one's to tests/fuzz/open/<name>/).
set -u
build=$1; seconds=$2; shift 2
here=$(cd "$(dirname "$0")" && pwd)
targets=${*:-"app storage codec candump recording daemon_config calibrator slcan"}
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
  # The text readers' seeds are whole recordings (up to 19 KB), which libFuzzer would take as
  # its input size limit: at 1 KB (about 25 lines) a run is some forty times faster and
  # reaches more of the readers' branches, none of which needs a longer input.
  case $t in candump | recording) max_len=-max_len=1024 ;; *) max_len= ;; esac
  nice -n 19 "$bin" -fork=1 $max_len -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
    -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=60 \
    -artifact_prefix="$findings/" "$work" "$seeds" $regressions >"$log" 2>&1
  rc=$?
  # Fork mode's status lines: "#RUNS: cov: .. exec/s RATE .. crash: ..".
  runs=$(sed -n 's/^#\([0-9]*\): cov.*/\1/p' "$log" | tail -1)
  rate=$(sed -n 's/^#[0-9]*: cov.* exec\/s \([0-9]*\).*/\1/p' "$log" | tail -1)
  found=$(find "$findings" -type f | wc -l)
  echo "$t: ${runs:-?} executions, ${rate:-?}/s, $found finding(s), exit $rc (log $log)"
  [ "$rc" -eq 0 ] && [ "$found" -eq 0 ] || status=1
done
exit $status
