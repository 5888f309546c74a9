#!/bin/sh
# run_case.sh -- one case of a study (studies/Snakefile runs it; usable by hand):
#   sh studies/run_case.sh BIN OUT NAME AFTER COMPARE SCENE [--set k=v ...]
# AFTER is "-" or the case whose compaction this one restarts from (OUT/AFTER.h5);
# COMPARE is "compare" (run `cellwork compare` on the output after the run) or "-".
#
# The output is OUT/NAME.h5; OUT/NAME.cmd holds the command that writes it.  When the
# output of the same command is already there (a case that was killed or interrupted),
# the case goes on from it with `cellwork run --resume` (its checkpoint, or the first stage
# it does not hold); with another command, or none, it starts afresh.  The marker
# OUT/NAME.done is written last, only when the run ended with a result: exit 0, or exit 3
# (no convergence, diagnosed; its file holds the last converged state and the report lists
# it as failed).  Any other end leaves no marker, so the workflow runs the case again.
set -u
# The whole script is one function, read before it runs: a shell reads a script as it goes,
# so an edit of this file under a running case would otherwise run the rest of the new text
# from the old offset (seen: "Syntax error" after a run had ended, its marker not written).
main() {
  [ $# -ge 6 ] || { echo "usage: run_case.sh BIN OUT NAME AFTER COMPARE SCENE [--set k=v ...]" >&2; exit 2; }
  bin=$1 out=$2 name=$3 after=$4 compare=$5
  shift 5
  h5=$out/$name.h5
  mkdir -p "$out" || exit 1
  # never touch an output another run is writing (cellwork holds flock on OUT.h5.lock): a
  # second workflow on the same directory, say
  if [ -f "$h5.lock" ] && ! flock -n "$h5.lock" true; then
    echo "run_case: $name: $h5 is being written by another run"; exit 1
  fi

  rm -f "$out/$name.done"

  from=""
  [ "$after" = "-" ] || from="--from $out/$after.h5:compaction"
  want="$bin run $* $from"

  rc=
  if [ -f "$h5" ] && [ -f "$out/$name.cmd" ] && [ "$(cat "$out/$name.cmd")" = "$want" ]; then
    echo "run_case: $name: going on from $h5 (cellwork run --resume)"
    "$bin" run --resume "$h5" --quiet
    rc=$?
    # 2: the file cannot be resumed (another version, damaged): start afresh
    [ $rc = 2 ] && { echo "run_case: $name: cannot resume, starting afresh"; rc=; }
  fi
  if [ -z "$rc" ]; then
    rm -f "$h5" "$h5.resume" "$out/$name.xdmf"
    printf '%s\n' "$want" > "$out/$name.cmd" || exit 1
    echo "run_case: $name: $want -o $h5"
    # $from is empty or two words: unquoted on purpose
    # shellcheck disable=SC2086
    "$bin" run "$@" $from -o "$h5" --quiet
    rc=$?
  fi
  case $rc in
    0)
      if [ "$compare" = compare ]; then
        "$bin" compare "$h5" > "$out/$name.compare.txt" || exit $?
      fi ;;
    3) echo "run_case: $name: no convergence (exit 3): reported as failed" ;;
    *) echo "run_case: $name: exit $rc"; exit "$rc" ;;
  esac
  printf 'exit %s\n' "$rc" > "$out/$name.done.part" && mv "$out/$name.done.part" "$out/$name.done"
}
main "$@"
exit
