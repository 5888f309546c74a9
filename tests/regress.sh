#!/bin/sh
# regress.sh -- hold the solver's results to frozen golden outputs, exactly.
#
#   sh tests/regress.sh [BIN]            run every case of tests/golden/cases.txt with BIN
#                                        (default bin/cellwork), compare with the goldens
#   sh tests/regress.sh --update [BIN]   rewrite the goldens from BIN's results (only in a
#                                        commit that changes results on purpose and says so)
#   REGRESS_CASES="tiny stuck" ...       only these cases (and nothing they restart from)
#   REGRESS_JOBS=2 (default)             cases run in parallel
#   REGRESS_KEEP=DIR                     keep the outputs of this run in DIR
#
# What is compared, per case (tests/golden/<case>/), with no tolerance anywhere:
#   exit          the run's exit status
#   <stage>.csv   `cellwork history OUT STAGE --csv` without the wall column (column 15):
#                 the CSV prints the shortest text that reads back to the same double
#   stages.txt    each stage's order, status, reason (byte for byte) and solver counters
#                 (increments, iterations, cuts, factorizations, symbolic), from info --json
#   results.txt   /results, each value as the shortest text that reads back exactly
#   decisions.txt the stepper's decisions (`--monitor`) counted per stage and kind, with
#                 Newton's diagnosis of each cut and each remedy's name, numbers as #:
#                 which branches of the stepper a case reaches
#   checkpoints.sha256
#                 SHA-256 of every checkpoint dataset's bytes and every checkpoint
#                 attribute of every stage: exact, and small enough for the N = 360 scene
#   checkpoints.h5
#                 the checkpoint groups themselves, compared with `h5diff` (exact: no -d,
#                 -p or --use-system-epsilon), for the test suite's own runs
#                 (REGRESS_H5_CASES); for the others the digests are exact as well, a
#                 mismatch names the dataset, and REGRESS_KEEP with a run of the golden's
#                 commit gives the two files to h5diff.
# Exit status 0 when every case matches, 1 otherwise (2 on a usage error).
set -u
cd "$(dirname "$0")/.."
GOLDEN=${REGRESS_GOLDEN:-tests/golden}
PY=${PYTHON:-/usr/bin/python3}
H5_CASES=${REGRESS_H5_CASES:-"tiny stuck guard r24 r24-from"}
# the golden text files of every case (besides its <stage>.csv), in the order they are shown
TEXT_FILES="exit stages.txt results.txt checkpoints.sha256 decisions.txt"
update=0 one=""
if [ "${1:-}" = "--one" ]; then one=$2; shift 2; fi
if [ "${1:-}" = "--update" ]; then update=1; shift; fi
BIN=${1:-bin/cellwork}
[ -x "$BIN" ] || { echo "regress: no executable $BIN (make first)" >&2; exit 2; }
case "$BIN" in /*) ;; *) BIN="$PWD/$BIN" ;; esac

work=${REGRESS_KEEP:-}
if [ -n "$work" ]; then mkdir -p "$work"; else work=$(mktemp -d /tmp/cellwork-regress-XXXXXX); fi
trap '[ -n "${REGRESS_KEEP:-}" ] || rm -rf "$work"' EXIT
trap 'exit 130' INT TERM

# ---- one case: run it and extract what is compared into $work/<case>/ ----------------------
# (called as `regress.sh --one NAME` by the parallel driver below)
extract() { # OUT.h5 DIR
  "$PY" - "$1" "$2" "$BIN" <<'PYEOF'
import hashlib, json, subprocess, sys
import h5py, numpy as np
out, d, binp = sys.argv[1], sys.argv[2], sys.argv[3]
info = json.loads(subprocess.run([binp, "info", out, "--json"], check=True,
                                 capture_output=True, text=True).stdout)
stages = sorted(info["stages"].items(), key=lambda kv: kv[1]["order"])
keys = ("order", "status", "reason", "increments", "iterations", "cuts", "factorizations",
        "symbolic", "rows", "frames", "has_checkpoint")
with open(d + "/stages.txt", "w") as f:
    for name, s in stages:
        for k in keys:
            f.write("%s.%s = %s\n" % (name, k, json.dumps(s.get(k))))
with open(d + "/results.txt", "w") as f:
    for k, v in info["results"].items():
        f.write("%s = %s\n" % (k, repr(v)))
with open(d + "/stage-names", "w") as f:
    f.write("".join(name + "\n" for name, _ in stages))
def attr_text(v):
    a = np.asarray(v)
    return a.dtype.str + str(a.shape) + " " + hashlib.sha256(a.tobytes()).hexdigest() \
        if a.dtype.kind != "O" else repr(v)
with h5py.File(out, "r") as h, open(d + "/checkpoints.sha256", "w") as f:
    for name, _ in stages:
        g = h.get("stages/%s/checkpoint" % name)
        if g is None:
            continue
        for k in sorted(g.attrs):
            f.write("%s@%s %s\n" % (name, k, attr_text(g.attrs[k])))
        for k in sorted(g):
            a = g[k][()]
            f.write("%s/%s %s%s %s\n" % (name, k, a.dtype.str, a.shape,
                                          hashlib.sha256(a.tobytes()).hexdigest()))
PYEOF
}

run_one() { # NAME
  name=$1
  line=$(grep -E "^$name[[:space:]]" "$GOLDEN/cases.txt") || { echo "regress: no case $name" >&2; return 2; }
  eval "set -- $line"
  shift; from=$1; shift
  d="$work/$name"
  rm -rf "$d"; mkdir -p "$d"
  if [ "$from" != "-" ]; then set -- "$@" --from "$work/${from%%:*}/out.h5:${from#*:}"; fi
  t0=$(date +%s)
  "$BIN" run "$@" -o "$d/out.h5" --quiet --monitor >"$d/stdout" 2>"$d/stderr"
  echo $? > "$d/exit"
  # the stepper's decisions by kind, with Newton's diagnosis of every cut and the name of
  # every remedy (numbers as #): what each case reaches (x-mech: the mechanism test)
  awk '$3 ~ /^(accept|landed|overshoot|reject|cut|remedy|relax)$/ {
         w = ""
         k = $3
         if ($3 == "cut") {
           if ($4 == "arc") k = "cut on the arc"
           w = $0; sub(/.*iterations  /, "", w); gsub(/[0-9][0-9.e+-]*/, "#", w)
         } else if ($3 == "remedy") { w = $4; for (i = 5; i <= NF; i++) w = w " " $i }
         n[$1 " " k (w != "" ? ": " w : "")]++ }
       END { for (k in n) print k " = " n[k] }' "$d/stdout" | LC_ALL=C sort > "$d/decisions.txt"
  t1=$(date +%s)
  echo "$((t1 - t0))" > "$d/seconds"
  [ -f "$d/out.h5" ] || { echo "regress: $name wrote no file" >&2; return 1; }
  extract "$d/out.h5" "$d" || return 1
  while read -r s; do
    "$BIN" history "$d/out.h5" "$s" --csv | cut -d, -f1-14 > "$d/$s.csv"
  done < "$d/stage-names"
  rm -f "$d/ck.h5"
  while read -r s; do
    h5copy -i "$d/out.h5" -o "$d/ck.h5" -s "/stages/$s/checkpoint" -d "/$s" 2>/dev/null
  done < "$d/stage-names"
  [ -f "$d/ck.h5" ] && h5repack -f SHUF -f GZIP=9 "$d/ck.h5" "$d/checkpoints.h5" && rm -f "$d/ck.h5"
  return 0
}

if [ -n "$one" ]; then run_one "$one"; exit $?; fi

# ---- the driver: restart sources first, then the cases that restart from them -------------
all=$(grep -vE '^[[:space:]]*(#|$)' "$GOLDEN/cases.txt" | awk '{print $1}')
sel=${REGRESS_CASES:-$all}
need=""
for c in $sel; do
  f=$(grep -E "^$c[[:space:]]" "$GOLDEN/cases.txt" | awk '{print $2}')
  [ -n "$f" ] || { echo "regress: no case $c in $GOLDEN/cases.txt" >&2; exit 2; }
  [ "$f" != "-" ] && need="$need ${f%%:*}"
  need="$need $c"
done
wave1=""; wave2=""
for c in $all; do
  case " $need " in *" $c "*) ;; *) continue ;; esac
  f=$(grep -E "^$c[[:space:]]" "$GOLDEN/cases.txt" | awk '{print $2}')
  if [ "$f" = "-" ]; then wave1="$wave1 $c"; else wave2="$wave2 $c"; fi
done
jobs=${REGRESS_JOBS:-2}
# the cases fill the cores already: one assembly thread each, unless told otherwise (the
# results do not depend on the thread count)
[ "$jobs" -gt 1 ] && export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
t0=$(date +%s)
for wave in "$wave1" "$wave2"; do
  [ -n "$wave" ] || continue
  printf '%s\n' $wave | xargs -P "$jobs" -I{} env REGRESS_KEEP="$work" sh tests/regress.sh --one {} "$BIN" \
    || { echo "regress: a case failed to run" >&2; exit 1; }
done
t1=$(date +%s)

# ---- compare (or update) -------------------------------------------------------------------
bad=0
for c in $sel; do
  d="$work/$c" g="$GOLDEN/$c"
  if [ "$update" = 1 ]; then
    rm -rf "$g"; mkdir -p "$g"
    for f in $TEXT_FILES; do cp "$d/$f" "$g/"; done
    cp "$d"/*.csv "$g/"
    case " $H5_CASES " in *" $c "*) [ -f "$d/checkpoints.h5" ] && cp "$d/checkpoints.h5" "$g/" ;; esac
    echo "updated  $c ($(cat "$d/seconds") s)"
    continue
  fi
  msg=""
  [ -d "$g" ] || msg=" no golden files"
  if [ -z "$msg" ]; then
    for f in $TEXT_FILES; do
      cmp -s "$g/$f" "$d/$f" || msg="$msg $f"
    done
    for f in "$g"/*.csv "$d"/*.csv; do
      b=$(basename "$f")
      cmp -s "$g/$b" "$d/$b" 2>/dev/null || case "$msg" in *" $b"*) ;; *) msg="$msg $b" ;; esac
    done
    if [ -f "$g/checkpoints.h5" ]; then
      h5diff -q "$g/checkpoints.h5" "$d/checkpoints.h5" >/dev/null 2>&1 || msg="$msg checkpoints.h5(h5diff)"
    else
      case " $H5_CASES " in *" $c "*) msg="$msg checkpoints.h5(no golden file)" ;; esac
    fi
  fi
  if [ -n "$msg" ]; then
    bad=1
    echo "DIFFERS  $c:$msg"
    for f in $TEXT_FILES; do
      [ -f "$g/$f" ] && ! cmp -s "$g/$f" "$d/$f" && diff "$g/$f" "$d/$f" | head -8 | sed 's/^/    /'
    done
    for b in $msg; do
      case "$b" in *.csv)
        [ -f "$g/$b" ] && [ -f "$d/$b" ] && diff "$g/$b" "$d/$b" | head -6 | sed 's/^/    /' ;;
      esac
    done
    [ -f "$g/checkpoints.h5" ] && h5diff -r "$g/checkpoints.h5" "$d/checkpoints.h5" 2>&1 |
      grep -v -e '^0 differences found' -e '^attribute: <' -e '^dataset: <' | head -12 | sed 's/^/    /'
  else
    echo "same     $c ($(cat "$d/seconds") s)"
  fi
done
echo "regress: $(echo $sel | wc -w) cases in $((t1 - t0)) s: $([ $bad = 0 ] && echo 'all identical to the goldens' || echo 'DIFFERENCES (above)')"
[ "$update" = 1 ] || [ $bad = 0 ]
