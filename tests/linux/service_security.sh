#!/bin/sh
# service_security.sh UNIT_FILE MAX: systemd-analyze security --offline=yes on the unit file;
# fails when its overall exposure is above MAX, exits 77 (skipped) without systemd-analyze.
set -u
command -v systemd-analyze > /dev/null 2>&1 || { echo "no systemd-analyze: skipped"; exit 77; }
out=$(systemd-analyze security --offline=yes "$1" 2>&1)
score=$(printf '%s\n' "$out" | sed -n 's/.*Overall exposure level for [^:]*: \([0-9.]*\).*/\1/p')
if [ -z "$score" ]; then
  printf '%s\n' "$out"
  echo "no exposure level in the output"
  exit 1
fi
echo "exposure $score (at most $2)"
awk "BEGIN{exit !($score <= $2)}"
