#!/bin/sh
# studies_smoke.sh BIN -- the whole study chain at smoke scale, as `make test` runs it:
# Snakemake runs every smoke case of studies/cases.txt, is interrupted (SIGINT) part way
# and started again, and studies/report.py writes the report.  Checked:
#   - the interrupt ends Snakemake and every cellwork it started (nothing left running);
#   - the restart runs exactly the cases that had no result, and leaves the files of the
#     finished ones untouched (same bytes, same modification time);
#   - every case ends with a result (its marker says exit 0) and a file the report reads,
#     and no case's log holds a sanitizer report (make asan);
#   - the report has every section, every figure it names exists as a PNG, its CSV tables
#     exist, and no NaN or Inf is printed anywhere in it.
# Prints one line "studies smoke: ok ..." or the failures, and exits 0 only if all hold.
# STUDIES_SMOKE_KEEP=DIR keeps the work directory there.
set -u
bin=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
root=$(cd "$(dirname "$0")/.." && pwd)
PY=${PYTHON:-/usr/bin/python3}
SNAKEMAKE=${SNAKEMAKE:-snakemake}
work=${STUDIES_SMOKE_KEEP:-}
if [ -n "$work" ]; then rm -rf "$work"; mkdir -p "$work"; work=$(cd "$work" && pwd)
else work=$(mktemp -d /tmp/cellwork-studies-XXXXXX); fi
trap '[ -n "${STUDIES_SMOKE_KEEP:-}" ] || rm -rf "$work"' EXIT
trap 'exit 130' INT TERM
out=$work/studies
t0=$(date +%s)
fails=0
fail() { echo "FAIL studies smoke: $*"; fails=$((fails + 1)); }

# one Snakemake run of every smoke case, in its own working directory; with SIGINT reset to
# its default and in a process group of its own (sh ignores SIGINT in a background command)
snake() { # LOG
  exec "$PY" -c 'import os, signal, sys
signal.signal(signal.SIGINT, signal.SIG_DFL)
os.setpgid(0, 0)
os.execvp(sys.argv[1], sys.argv[1:])' "$SNAKEMAKE" -s "$root/studies/Snakefile" -d "$work" \
    --cores 2 --keep-going --rerun-incomplete --rerun-triggers mtime params input \
    --config scale=smoke out="$out" bin="$bin" > "$1" 2>&1
}
ncases=$(awk '$1 == "smoke" { n++ } END { print n + 0 }' "$root/studies/cases.txt")

# ---- 1. interrupt a running study ----------------------------------------------------------
# Ctrl-C in a terminal sends SIGINT to the whole process group: Snakemake and its runs.
# The interrupt waits for a third of the cases, then for a case under way with its output
# written (so that the restart has one to resume).  A smoke case lasts a second or two and
# may end between that look and the signal, leaving nothing to resume (seen once in six
# runs): then the study is started and interrupted again, up to three times.
running() { # a case with an output and without a marker
  for c in "$out"/smoke/*.cmd; do
    n=${c%.cmd}
    [ -f "$n.h5" ] && [ ! -f "$n.done" ] && return 0
  done
  return 1
}
attempt=0
while :; do
  attempt=$((attempt + 1))
  snake "$work/first.log" &
  pid=$!
  i=0
  while [ "$(ls "$out"/smoke/*.done 2>/dev/null | wc -l)" -lt $((ncases / 3)) ] && [ $i -lt 600 ]; do
    kill -0 $pid 2>/dev/null || break
    sleep 0.2; i=$((i + 1))
  done
  i=0
  while ! running && [ $i -lt 300 ]; do
    kill -0 $pid 2>/dev/null || break
    sleep 0.05; i=$((i + 1))
  done
  "$PY" -c 'import os, signal, sys; os.killpg(int(sys.argv[1]), signal.SIGINT)' $pid
  wait $pid; rc1=$?
  # every job of the interrupted run must be gone (within 10 s)
  i=0
  while pgrep -f "$out/smoke/" >/dev/null 2>&1 && [ $i -lt 50 ]; do sleep 0.2; i=$((i + 1)); done
  pgrep -af "$out/smoke/" >/dev/null 2>&1 && fail "processes left after the interrupt: $(pgrep -af "$out/smoke/" | head -3)"
  running && break
  [ $attempt -lt 3 ] || break
done
# Snakemake's own view of what is unfinished: the outputs it recorded as started and not as
# finished (.snakemake/incomplete, one file per output named by its urlsafe base64 path, cut
# into @-prefixed directories when long).  A marker written just as the interrupt came,
# before Snakemake registered the job's end, is incomplete to it and runs again: for the
# restart that case is unfinished (seen once under make check: hz-axi-n96-t15 ran again)
"$PY" - "$work/.snakemake/incomplete" > "$work/incomplete" <<'PYEOF'
import base64, binascii, os, sys
root = sys.argv[1]
for d, _, files in os.walk(root):
    for f in files:
        rel = os.path.relpath(os.path.join(d, f), root)
        b64 = "".join(part.lstrip("@") for part in rel.split(os.sep))
        try:
            path = base64.urlsafe_b64decode(b64).decode()
        except (binascii.Error, UnicodeDecodeError, ValueError):
            continue  # not an output record (Snakemake's migration flag)
        if path.endswith(".done"):
            print(os.path.basename(path)[:-5])
PYEOF
sort -o "$work/incomplete" "$work/incomplete"
for c in "$out"/smoke/*.cmd; do # the cases under way must be among them
  n=${c%.cmd}
  [ -f "$n.h5" ] && [ ! -f "$n.done" ] && ! grep -qx "$(basename "$n")" "$work/incomplete" &&
    fail "case $(basename "$n") was under way at the interrupt but is not incomplete to Snakemake"
done
ls "$out"/smoke/*.done 2>/dev/null | sed 's|.*/||; s|\.done$||' | sort |
  comm -23 - "$work/incomplete" > "$work/done-before"
nbefore=$(wc -l < "$work/done-before")
[ "$rc1" != 0 ] || fail "the interrupted Snakemake exited 0"
[ "$nbefore" -gt 0 ] && [ "$nbefore" -lt "$ncases" ] ||
  fail "$nbefore of $ncases cases done at the interrupt: the interrupt did not fall inside the study"
while read -r n; do
  cksum "$out/smoke/$n.h5" | cut -d' ' -f1,2 > "$work/$n.sum"
  stat -c %Y "$out/smoke/$n.h5" >> "$work/$n.sum"
done < "$work/done-before"

# ---- 2. start it again: only the cases without a result run ---------------------------------
(snake "$work/second.log"); rc2=$?
[ "$rc2" = 0 ] || { fail "the restarted Snakemake exited $rc2"; tail -20 "$work/second.log"; }
sed -n 's/^ *wildcards: name=//p' "$work/second.log" | sort > "$work/ran-after"
resumed=$(grep -l "going on from" "$out"/smoke/*.log 2>/dev/null | wc -l)
awk '$1 == "smoke" { print $3 }' "$root/studies/cases.txt" | sort > "$work/all"
comm -23 "$work/all" "$work/done-before" > "$work/expected-after"
[ "$resumed" -gt 0 ] || fail "no interrupted case went on from its file"
cmp -s "$work/ran-after" "$work/expected-after" ||
  fail "the restart ran other cases than the unfinished ones: $(diff "$work/expected-after" "$work/ran-after" | head -5 | tr '\n' ' ')"
while read -r n; do
  cksum "$out/smoke/$n.h5" | cut -d' ' -f1,2 > "$work/$n.sum2"
  stat -c %Y "$out/smoke/$n.h5" >> "$work/$n.sum2"
  cmp -s "$work/$n.sum" "$work/$n.sum2" || fail "the restart changed the finished case $n"
done < "$work/done-before"
while read -r n; do
  [ "$(cat "$out/smoke/$n.done" 2>/dev/null)" = "exit 0" ] ||
    fail "case $n: marker '$(cat "$out/smoke/$n.done" 2>/dev/null)', log: $(tail -1 "$out/smoke/$n.log" 2>/dev/null)"
done < "$work/all"

# a sanitizer build (make asan) reports in the cases' logs: UBSan goes on after a report
san=$(grep -l "runtime error:\|Sanitizer" "$out"/smoke/*.log 2>/dev/null | head -3)
[ -z "$san" ] || fail "sanitizer reports in $san"

# ---- 3. the report ---------------------------------------------------------------------------
"$PY" "$root/studies/report.py" --scale smoke --out "$out" > "$work/report.log" 2>&1 ||
  fail "report.py: $(tail -3 "$work/report.log")"
"$PY" - "$out" "$ncases" <<'PYEOF' || fails=$((fails + 1))
import os, re, sys
out, ncases = sys.argv[1], int(sys.argv[2])
md = open(os.path.join(out, "REPORT.md")).read()
bad = []
for h in ("## Mesh convergence", "## Cohesion levels at RD 0.979", "## Density sweep",
          "## Contact validation", "### Elastic contact at a = 0.05 R against Hertz",
          "## Speed against error", "## The thesis's statements", "## Runs",
          "### Scene keys of every run"):
    if h not in md:
        bad.append("no section " + h)
if f"{ncases} cases of scale `smoke`: {ncases} complete" not in md:
    bad.append("not every case complete in the report")
figs = re.findall(r"!\[[^]]*\]\(([^)]+)\)", md)
if len(figs) < 6:
    bad.append(f"{len(figs)} figures")
for f in figs:
    p = os.path.join(out, f)
    if not os.path.exists(p) or open(p, "rb").read(8) != b"\x89PNG\r\n\x1a\n":
        bad.append("figure " + f + " is not a PNG")
for c in ("mesh.csv", "cohesion.csv", "density.csv", "speed.csv"):
    if not os.path.exists(os.path.join(out, c)):
        bad.append("no " + c)
if re.search(r"\b(nan|inf)\b", md, re.I):
    bad.append("NaN or Inf in the report")
if md.count("| **agrees** |") + md.count("| **disagrees** |") < 8:
    bad.append("fewer than 8 thesis statements answered")
for b in bad:
    print("FAIL studies smoke: report: " + b)
sys.exit(1 if bad else 0)
PYEOF

t1=$(date +%s)
if [ $fails = 0 ]; then
  echo "studies smoke: ok ($ncases cases; interrupted after $nbefore (interrupts: $attempt), $((ncases - nbefore)) run again, $resumed resumed from their files; report with every section; $((t1 - t0)) s)"
else
  echo "studies smoke: $fails failures"
  exit 1
fi
