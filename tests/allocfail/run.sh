#!/bin/sh
# tests/allocfail/run.sh AFBIN BIN -- allocation-failure injection (make allocfail).
# AFBIN is cellwork linked with tests/allocfail/wrap.c (ASan+UBSan); BIN the normal
# binary, used to check files.  For a small run and for each reader command on its
# output, the allocations are counted, and then each one in turn (k = 1 .. count) is made
# to fail.  Each must end cleanly: exit status 1 -- out of memory is not bad input (2) --
# or 0 where the failed allocation has a fallback (counted and printed), a message on
# stderr, no sanitizer report, and the output valid (`info` reads it) or absent, with no
# working copy or lock left.  Prints, per command, the
# allocation sites reached and the failures; any unclean end is shown and fails.
set -u
af=$1
bin=$2
dir=$(mktemp -d /tmp/cw_allocfail_XXXXXX)
trap 'rm -rf "$dir"' EXIT
export ASAN_OPTIONS=detect_leaks=1:exitcode=99
export UBSAN_OPTIONS=halt_on_error=1:exitcode=98
export LSAN_OPTIONS=suppressions=$dir/lsan.supp:print_suppressions=0
printf 'leak:recombineIntoQuads\nleak:libgmsh.so\n' > "$dir/lsan.supp"
scene=tests/scenes/minimal.ini
run="run $scene --set geometry.hoop_elements=12 --set compaction.rd=0.80 --set run.stages=compaction --quiet"
"$bin" $run -o "$dir/ref.h5" || { echo "allocfail: the reference run failed"; exit 1; }
bad=0
check() { # name, then the command (with OUT for the output of a run)
  name=$1; shift
  [ -n "${PREP:-}" ] && eval "$PREP"
  CW_ALLOC_COUNT=$dir/count "$af" "$@" >/dev/null 2>"$dir/err0"
  rc0=$?
  n=$(cat "$dir/count" 2>/dev/null || echo 0)
  fails=0
  fellback=0
  k=1
  while [ "$k" -le "$n" ]; do
    rm -f "$dir/out.h5" "$dir/out.xdmf" "$dir/out.h5.resume"
    [ -n "${PREP:-}" ] && eval "$PREP"
    CW_FAIL_ALLOC=$k "$af" "$@" >/dev/null 2>"$dir/err"
    rc=$?
    ok=1
    case $rc in 0|1) ;; *) ok=0 ;; esac
    if grep -q -E "ERROR: AddressSanitizer|ERROR: LeakSanitizer|runtime error:" "$dir/err"; then ok=0; fi
    if [ "$rc" -ne 0 ] && ! [ -s "$dir/err" ]; then ok=0; fi
    if [ -e "$dir/out.h5" ] && ! "$bin" info "$dir/out.h5" >/dev/null 2>&1; then ok=0; fi
    if [ -e "$dir/out.h5.part" ] || [ -e "$dir/out.h5.lock" ]; then ok=0; fi
    [ "$rc" -eq 1 ] && fails=$((fails + 1))
    [ "$rc" -eq 0 ] && fellback=$((fellback + 1))
    if [ $ok -eq 0 ]; then
      bad=$((bad + 1))
      echo "UNCLEAN: $name, allocation $k of $n: exit $rc"
      grep -v "^    #" "$dir/err" | head -12
      rm -f "$dir/out.h5.part" "$dir/out.h5.lock"
    fi
    k=$((k + 1))
  done
  echo "allocfail: $name: $n allocation sites reached, each failed once: $fails ended with exit 1, $fellback with exit 0 (a fallback)"
}
check "run" $run -o "$dir/out.h5"
check "info" info "$dir/ref.h5"
check "info --json" info "$dir/ref.h5" --json
check "history" history "$dir/ref.h5" compaction
check "profile" profile "$dir/ref.h5" compaction 3 --plane top
check "report" report "$dir/ref.h5"
check "uniformity" uniformity "$dir/ref.h5"
# --resume of a killed run: SIGKILL as soon as its first checkpoint exists (a checkpoint
# at every increment), and every attempt resumes a fresh copy of what the kill left
"$bin" $run --set run.checkpoint_every=0 -o "$dir/ck.h5" &
pid=$!
while [ ! -e "$dir/ck.h5.resume" ] && kill -0 $pid 2>/dev/null; do sleep 0.01; done
kill -9 $pid 2>/dev/null
wait $pid 2>/dev/null
if [ -e "$dir/ck.h5.resume" ]; then
  PREP='cp "$dir/ck.h5" "$dir/out.h5"; cp "$dir/ck.h5.resume" "$dir/out.h5.resume"'
  check "run --resume" run --resume "$dir/out.h5" --quiet
  PREP=
else
  echo "allocfail: the run to resume ended before its first checkpoint"; bad=$((bad + 1))
fi
if [ $bad -ne 0 ]; then echo "allocfail: $bad unclean ends"; exit 1; fi
echo "allocfail: every end clean"
