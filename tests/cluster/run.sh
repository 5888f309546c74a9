#!/bin/sh
# tests/cluster/run.sh BIN -- `make test-cluster`: a one-node Slurm cluster on this
# machine runs the smoke study through Snakemake's Slurm executor, and is torn down.
#
# As root (the daemons): munged, slurmctld and slurmd, each on a socket, port and state
# directory of its own under a temporary directory (nothing of the machine's own
# /etc/slurm or /etc/munge is used or changed), no cgroups (proctrack/linuxproc,
# task/none), no accounting database (Snakemake then follows its jobs with scontrol).
# Checked: every smoke case ends with a result, each ran as a Slurm job of its own with
# the case's resources (one CPU, its memory and time limit), the report is written from
# the files; and after the tear-down no daemon or job of the cluster is left running.
# Prints the time the cluster took to come up and the study's wall time.
# CLUSTER_KEEP=DIR keeps the cluster's directory (its configuration and logs) there.
set -u
[ "$(id -u)" = 0 ] || { echo "test-cluster: needs root (it starts munged, slurmctld and slurmd)" >&2; exit 2; }
for p in munged slurmctld slurmd sbatch scontrol sinfo snakemake; do
  command -v $p >/dev/null 2>&1 || { echo "test-cluster: $p not found (Debian: slurm-wlm munge snakemake)" >&2; exit 2; }
done
bin=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
root=$(cd "$(dirname "$0")/../.." && pwd)
PY=${PYTHON:-/usr/bin/python3}
d=${CLUSTER_KEEP:-}
if [ -n "$d" ]; then rm -rf "$d"; mkdir -p "$d"; d=$(cd "$d" && pwd)
else d=$(mktemp -d /tmp/cellwork-cluster-XXXXXX); fi
chmod 755 "$d"
mkdir -p "$d/munge" "$d/state" "$d/spool" "$d/log" "$d/work"
chmod 700 "$d/munge"
fails=0
fail() { echo "FAIL test-cluster: $*"; fails=$((fails + 1)); }

spid=
teardown() {
  # Snakemake first (it would submit more), then the jobs, then the daemons
  if [ -n "$spid" ]; then kill "$spid" 2>/dev/null; sleep 1; kill -9 "$spid" 2>/dev/null; fi
  [ -f "$d/slurm.conf" ] && SLURM_CONF=$d/slurm.conf scancel --user=root >/dev/null 2>&1
  for p in slurmd slurmctld munged; do
    [ -f "$d/$p.pid" ] && kill "$(cat "$d/$p.pid")" 2>/dev/null
  done
  i=0
  while pgrep -f "$d/" >/dev/null 2>&1 && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
  pkill -9 -f "$d/" 2>/dev/null   # "$d/": not a parent shell that names $d in a variable
  if pgrep -af "$d/" >/dev/null 2>&1; then
    echo "FAIL test-cluster: left running after the tear-down: $(pgrep -af "$d/" | head -3)"
    return 1
  fi
  return 0
}
trap 'teardown; [ -n "${CLUSTER_KEEP:-}" ] || rm -rf "$d"' EXIT
trap 'exit 130' INT TERM

t0=$(date +%s.%N)
# ---- munge: a key of its own, its own socket ---------------------------------------------
dd if=/dev/urandom of="$d/munge/munge.key" bs=1024 count=1 2>/dev/null
chmod 400 "$d/munge/munge.key"
munged --force --socket="$d/munge/munge.socket" --key-file="$d/munge/munge.key" \
  --pid-file="$d/munged.pid" --log-file="$d/log/munged.log" --seed-file="$d/munge/seed" ||
  { fail "munged did not start: $(tail -2 "$d/log/munged.log")"; exit 1; }

# ---- slurm: one node, this machine -----------------------------------------------------------
host=$(hostname -s)
cpus=$(nproc)
mem=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.8 }' /proc/meminfo)
cat > "$d/slurm.conf" <<EOF
# a one-node cluster for cellwork's test-cluster (tests/cluster/run.sh)
ClusterName=cellwork-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$d/munge/munge.socket
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool/%n
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/log/slurmctld.log
SlurmdLogFile=$d/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
ReturnToService=2
# keep finished jobs known to scontrol: without accounting, Snakemake asks it
MinJobAge=3600
SchedulerType=sched/backfill
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$d/slurm.conf"
# Snakemake's Slurm executor reads USER (to guess an account); a root shell may not set it
export USER="${USER:-$(id -un)}"
slurmctld -f "$d/slurm.conf" -i || { fail "slurmctld did not start: $(tail -3 "$d/log/slurmctld.log")"; exit 1; }
slurmd -f "$d/slurm.conf" || { fail "slurmd did not start: $(tail -3 "$d/log/slurmd.log")"; exit 1; }
i=0
until sinfo -h -N -o %T 2>/dev/null | grep -q idle; do
  i=$((i + 1))
  [ $i -lt 300 ] || { fail "the node never became idle: $(sinfo -N 2>&1 | tail -2) $(tail -3 "$d/log/slurmd.log")"; exit 1; }
  sleep 0.1
done
t1=$(date +%s.%N)
up=$(echo "$t1 $t0" | awk '{ printf "%.1f", $1 - $2 }')
echo "test-cluster: one-node cluster up in $up s ($host, $cpus CPUs, $mem MB)"

# ---- the smoke study on it ----------------------------------------------------------------
# One status check a second: Snakemake 7.21 replaces any rate above 1 with 0.03 (3 checks
# per 100 s, for a shared cluster's controller), which makes a study of 1-s jobs wait
# minutes between them.
out=$d/studies
snakemake -s "$root/studies/Snakefile" -d "$d/work" --slurm --jobs 8 \
  --default-resources slurm_partition=debug --keep-going --latency-wait 10 \
  --max-status-checks-per-second 1 \
  --config scale=smoke out="$out" bin="$bin" > "$d/log/snakemake.log" 2>&1 &
spid=$!
# waited for in the background, so that a signal to this script tears the cluster down at
# once (Snakemake itself takes its time over SIGTERM)
wait $spid
rc=$?
spid=
t2=$(date +%s.%N)
[ $rc = 0 ] || { fail "snakemake exited $rc"; tail -30 "$d/log/snakemake.log"; }

ncases=$(awk '$1 == "smoke" { n++ } END { print n + 0 }' "$root/studies/cases.txt")
ndone=0
for n in $(awk '$1 == "smoke" { print $3 }' "$root/studies/cases.txt"); do
  if [ "$(cat "$out/smoke/$n.done" 2>/dev/null)" = "exit 0" ]; then ndone=$((ndone + 1))
  else fail "case $n: no result ($(tail -1 "$out/smoke/$n.log" 2>/dev/null))"; fi
done
# each case a Slurm job: the ids Snakemake was given, each with the time limit (minutes) and
# memory of its case (the resources Snakemake printed just before submitting it), and what
# Slurm says of them
awk '/resources:.*runtime=/ {
       match($0, /runtime=[0-9]+/); rt = substr($0, RSTART + 8, RLENGTH - 8)
       match($0, /mem_mb=[0-9]+/); mb = substr($0, RSTART + 7, RLENGTH - 7) }
     /submitted with SLURM jobid/ { for (i = 1; i <= NF; i++) if ($i == "jobid") print $(i + 1), rt, mb }' \
  "$d/log/snakemake.log" | sort -u > "$d/jobids"
njobs=$(wc -l < "$d/jobids")
[ "$njobs" = "$ncases" ] || fail "$njobs Slurm jobs for $ncases cases"
nbad=0
while read -r j rt mb; do
  s=$(scontrol show job "$j" 2>/dev/null)
  tl=$(printf '%02d:%02d:00' $((rt / 60)) $((rt % 60)))
  if ! echo "$s" | grep -q "JobState=COMPLETED" || ! echo "$s" | grep -q "NumCPUs=1 " ||
     ! echo "$s" | grep -q "TimeLimit=$tl " || ! echo "$s" | grep -Eq "mem=${mb}M"; then
    nbad=$((nbad + 1))
    [ $nbad -le 3 ] && echo "  job $j (want $tl, ${mb}M): $(echo "$s" | grep -Eo "JobState=[A-Z]+|NumCPUs=[0-9]+|TimeLimit=[0-9:]+|mem=[0-9]+M" | tr '\n' ' ')"
  fi
done < "$d/jobids"
[ $nbad = 0 ] || fail "$nbad Slurm jobs not COMPLETED with 1 CPU and their case's memory and time limit"
"$PY" "$root/studies/report.py" --scale smoke --out "$out" > "$d/log/report.log" 2>&1 ||
  fail "report: $(tail -2 "$d/log/report.log")"
grep -q "$ncases cases of scale \`smoke\`: $ncases complete" "$out/REPORT.md" 2>/dev/null ||
  fail "the report does not list every case as complete"
study=$(echo "$t2 $t1" | awk '{ printf "%.0f", $1 - $2 }')

teardown || fails=$((fails + 1))
trap '[ -n "${CLUSTER_KEEP:-}" ] || rm -rf "$d"' EXIT
if [ $fails = 0 ]; then
  echo "test-cluster: ok ($ncases cases as $njobs Slurm jobs, all COMPLETED, $ndone with a result; study $study s; cluster up in $up s; torn down, nothing left running)"
else
  echo "test-cluster: $fails failures (cluster logs: ${CLUSTER_KEEP:-set CLUSTER_KEEP=DIR to keep them})"
  exit 1
fi
