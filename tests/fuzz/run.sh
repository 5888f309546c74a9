#!/bin/sh
# tests/fuzz/run.sh BUILD SECONDS -- run each libFuzzer target of tests/fuzz for SECONDS
# (make fuzz SECONDS=...), from the project root.  The working corpus grows in
# BUILD/corpus-<target>; tests/fuzz/<target>/ holds the small seed corpus kept in the
# repository (refresh it with -merge=1 after a long run).  Prints, per target, the
# executions per second and the corpus size; a finding (crash, leak, timeout) stops the
# target, leaves its reproducer in BUILD/ and fails the script.
set -u
build=$1
secs=$2
status=0
for t in scene output; do
  mkdir -p "$build/corpus-$t" "tests/fuzz/$t"
  log="$build/fuzz-$t.log"
  echo "fuzz_$t: $secs s (log $log)"
  "$build/fuzz_$t" -max_total_time="$secs" -timeout=20 -rss_limit_mb=2048 -max_len=4096 \
    -close_fd_mask=3 -artifact_prefix="$build/fuzz_$t-" -print_final_stats=1 \
    "$build/corpus-$t" "tests/fuzz/$t" >"$log" 2>&1
  rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  corp=$(ls "$build/corpus-$t" | wc -l)
  echo "fuzz_$t: exit $rc, ${execs:-?} executions, ${rate:-?} per second, corpus $corp inputs"
  if [ $rc -ne 0 ]; then
    status=1
    grep -E "ERROR|SUMMARY|Test unit written" "$log" | head -5
  fi
done
exit $status
