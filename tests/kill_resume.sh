#!/bin/sh
# kill_resume.sh -- SIGKILL a run at random moments, continue each with --resume, and hold
# the continued runs to the uninterrupted one (issue 13: "SIGKILL at 20 random moments of
# the default scene, each followed by --resume: every resumed run ends with the
# uninterrupted run's SN and ST (1e-10), and the wall time lost per kill").
#
#   sh tests/kill_resume.sh [KILLS [SEED]] [-- run arguments]
#       KILLS  kills (default 20), SEED the random moments' seed (default 1)
#       the run arguments default to the default scene: studies/default.ini
#   e.g. sh tests/kill_resume.sh 20 1 -- studies/default.ini --set run.checkpoint_every=5
#
# Each kill k: the run starts on its own output, is killed (SIGKILL) at a moment drawn
# uniformly over the uninterrupted run's wall time, and `run --resume` continues it to its
# end (a kill before the output exists leaves nothing to resume: the run starts again, as
# a user would).  Every history value but the wall time, every checkpoint array and every
# result of the continued run is compared with the uninterrupted run's, exactly; SN and ST
# are printed with their difference.  Lost = (time until the kill + time of the resumed
# run) - the uninterrupted run's time: what the kill cost.  The runs go one after the
# other (each uses both cores); the uninterrupted run is timed once, at the start.
# Exit 0 when every continued run equals the uninterrupted one.
set -u
cd "$(dirname "$0")/.."
KILLS=20 SEED=1
if [ $# -gt 0 ] && [ "$1" != "--" ]; then KILLS=$1; shift; fi
if [ $# -gt 0 ] && [ "$1" != "--" ]; then SEED=$1; shift; fi
[ "${1:-}" = "--" ] && shift
[ $# -gt 0 ] || set -- studies/default.ini
BIN=${CELLWORK_BIN:-$PWD/bin/cellwork}   # (a copy, to keep building while it runs)
PY=${PYTHON:-/usr/bin/python3}
[ -x "$BIN" ] || { echo "kill_resume: no $BIN (make first)" >&2; exit 2; }
work=$(mktemp -d /tmp/cellwork-kill-XXXXXX)
trap 'rm -rf "$work"' EXIT
trap 'kill -9 "${pid:-0}" 2>/dev/null; exit 130' INT TERM
now() { date +%s.%N; }

t0=$(now)
"$BIN" run "$@" -o "$work/u.h5" --quiet || { echo "kill_resume: the uninterrupted run failed" >&2; exit 1; }
T=$(awk "BEGIN { printf \"%.3f\", $(now) - $t0 }")
echo "uninterrupted run: $T s ($*)"
printf '%4s %8s %8s  %-12s %-60s %s\n' kill "at (s)" "lost (s)" result "resumed from" "SN, ST difference"
fail=0 lost_sum=0
k=1
while [ "$k" -le "$KILLS" ]; do
  at=$("$PY" -c "import random; r = random.Random($SEED * 1000 + $k); print('%.3f' % (r.random() * $T))")
  out="$work/k$k.h5"
  "$BIN" run "$@" -o "$out" --quiet &
  pid=$!
  sleep "$at"
  kill -9 "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  t1=$(now)
  if [ -f "$out" ]; then
    "$BIN" run --resume "$out" --quiet 2>"$work/resume.err"
    st=$?
    from=$(sed -n 's/.*--resume [^:]*: //p' "$work/resume.err" | head -1 | sed 's/^stages done: [^;]*; //; s/ (the file has no checkpoint of it)//; s/its checkpoint after //' | cut -c1-60)
  else
    "$BIN" run "$@" -o "$out" --quiet 2>"$work/resume.err"
    st=$?
    from="(killed before the output existed: run again)"
  fi
  t2=$(now)
  lost=$(awk "BEGIN { printf \"%.3f\", $at + $t2 - $t1 - $T }")
  lost_sum=$(awk "BEGIN { print $lost_sum + $lost }")
  if [ "$st" -ne 0 ]; then
    res="exit $st"
    fail=1
    diff="-"
  else
    diff=$("$PY" - "$work/u.h5" "$out" <<'PYEOF'
import sys
import h5py, numpy as np
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
bad = []
sa = sorted(k for k in a["stages"] if "." not in k)
sb = sorted(k for k in b["stages"] if "." not in k)
if sa != sb: bad.append("stages %s / %s" % (sa, sb))
for st in sa:
    if st not in sb: continue
    ha, hb = a["stages/" + st + "/history"][:], b["stages/" + st + "/history"][:]
    for c in ha.dtype.names:
        if c != "wall" and not np.array_equal(ha[c], hb[c]): bad.append(st + " history " + c)
    for grp in ("checkpoint", "profiles"):
        for d in a["stages/" + st + "/" + grp]:
            if not np.array_equal(a["stages/%s/%s/%s" % (st, grp, d)][()],
                                  b["stages/%s/%s/%s" % (st, grp, d)][()]):
                bad.append("%s %s/%s" % (st, grp, d))
for k in a["results"].attrs:
    if k not in b["results"].attrs or a["results"].attrs[k] != b["results"].attrs[k]:
        bad.append("result " + k)
# SN and ST only where the run has them (a scene without its probes has neither)
d = ["%.1e" % abs(b["results"].attrs[k] - a["results"].attrs[k])
     for k in ("SN", "ST") if k in a["results"].attrs and k in b["results"].attrs]
print((" ".join(d) or "-") + ("" if not bad else "  DIFFERENT: " + ", ".join(bad[:5])))
PYEOF
)
    # a comparison that did not finish (no output, a traceback on stderr) is a failure,
    # not "identical"
    case "$diff" in *DIFFERENT*) res=different; fail=1 ;; "") res=unchecked; fail=1 ;;
      *) res=identical ;; esac
  fi
  printf '%4d %8.2f %8.2f  %-12s %-60s %s\n' "$k" "$at" "$lost" "$res" "$from" "$diff"
  rm -f "$out" "${out%.h5}.xdmf" "$out.resume" "$out.lock"
  k=$((k + 1))
done
echo "mean time lost per kill: $(awk "BEGIN { printf \"%.2f\", $lost_sum / $KILLS }") s (uninterrupted run $T s)"
[ "$fail" -eq 0 ] && echo "every continued run identical to the uninterrupted one" || echo "DIFFERENCES (above)"
exit "$fail"
