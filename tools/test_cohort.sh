#!/usr/bin/env bash
# tools/test_cohort.sh [BUILD_DIR]: `vseg cohort` end to end, with both of Snakemake's
# executors on this machine (issue 18). Run by hand or as a CI step of its own; it needs
# snakemake, and for the second half slurm-wlm and munge (Debian: apt-get install snakemake
# slurm-wlm munge); the unit tests (tests/test_cohort.cpp) do not.
#
#   1. a study of five head phantoms (48..64 voxels a side, different seeds and noise, each
#      with its labels beside it as the truth) and one corrupted file;
#   2. locally, --run --cores 2: five cases done, one failed with its error line in
#      summary.csv; the rerun does nothing; deleting one case's folder reruns that case
#      only; changing run_options in config.yaml would rerun every case (snakemake -n);
#   3. on Slurm: a single-node cluster on localhost started here in a private folder (its
#      own munge key and socket, slurm.conf with this node's CPUs and memory from slurmd -C,
#      slurmctld + slurmd on ports 6917/6918, job completions in a text file), the study
#      submitted with --run --slurm, the summary checked, `sacct -c` listing the jobs; the
#      daemons are stopped at the end, whatever happens.
#
# Heavy work runs at nice 19 with one thread per case. KEEP=1 keeps the work folder.
set -euo pipefail

SRC=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${1:-$SRC/build}
VSEG=${VSEG:-$BUILD/bin/vseg}
[ -x "$VSEG" ] || { echo "test_cohort: no vseg binary at $VSEG (build first, or give BUILD_DIR)" >&2; exit 2; }
command -v snakemake >/dev/null || { echo "test_cohort: snakemake is missing (apt-get install snakemake)" >&2; exit 2; }
export USER=${USER:-$(id -un)}

W=$(mktemp -d /tmp/vseg-cohort-XXXXXX)
D=$W/slurm
PIDS_FILES=()
cleanup() {
  local f
  for f in "${PIDS_FILES[@]}"; do
    if [ -s "$f" ]; then kill "$(cat "$f")" 2>/dev/null || true; fi
  done
  for f in "${PIDS_FILES[@]}"; do  # each gets 10 s to stop, then SIGKILL
    for _ in $(seq 20); do
      if [ -s "$f" ] && kill -0 "$(cat "$f")" 2>/dev/null; then sleep 0.5; else break; fi
    done
    if [ -s "$f" ] && kill -0 "$(cat "$f")" 2>/dev/null; then kill -9 "$(cat "$f")" 2>/dev/null || true; fi
  done
  if [ "${KEEP:-0}" = 1 ]; then echo "test_cohort: kept $W"; else rm -rf "$W"; fi
}
trap cleanup EXIT

fails=0
check() {  # check "what" command...: prints ok/FAIL
  local what=$1
  shift
  if "$@"; then echo "  ok    $what"; else echo "  FAIL  $what"; fails=$((fails + 1)); fi
}
csv_count() { awk -F, -v s="$2" 'NR > 1 && $2 == s' "$1" | wc -l; }
mtimes() { stat -c '%n %Y' "$1"/cases/*/status.json; }

echo "test_cohort: work folder $W, vseg $VSEG"
mkdir -p "$W/in"
sizes=(48 52 56 60 64)
noises=(10 15 20 25 30)
for k in 0 1 2 3 4; do
  nice -n 19 "$VSEG" phantom head -o "$W/in/head$((k + 1)).nii.gz" --seed $((k + 11)) --noise "${noises[$k]}" \
    --size "${sizes[$k]}" -q
done
head -c 3000 "$W/in/head1.nii.gz" >"$W/in/corrupt.nii.gz"  # a truncated gzip stream
ls "$W/in"

# ---- local executor ------------------------------------------------------------------------
echo "test_cohort: local run (--cores 2, one thread per case)"
L=$W/local
t0=$(date +%s)
nice -n 19 "$VSEG" cohort "$W/in" -o "$L" --threads 1 --run --cores 2 >"$W/local_run.txt" 2>&1 ||
  { tail -30 "$W/local_run.txt"; exit 1; }
echo "  local run: $(($(date +%s) - t0)) s wall (load: $(cut -d' ' -f1-3 /proc/loadavg))"
cat "$L/summary.csv" | cut -c1-160
check "five cases done" [ "$(csv_count "$L/summary.csv" done)" = 5 ]
check "one case failed" [ "$(csv_count "$L/summary.csv" failed)" = 1 ]
check "the failure's error line names the file" grep -q '^corrupt,failed,.*corrupt.nii.gz' "$L/summary.csv"
check "F-measures of soft tissue and bone for every phantom" \
  [ "$(awk -F, 'NR > 1 && $2 == "done" && $8 != "" && $9 != ""' "$L/summary.csv" | wc -l)" = 5 ]
check "summary.html and its plot" [ -s "$L/summary.html" ] && grep -q summary_timings.svg "$L/summary.html"

before=$(mtimes "$L")
nice -n 19 "$VSEG" cohort "$W/in" -o "$L" --threads 1 --run --cores 2 >"$W/rerun.txt" 2>&1
check "the rerun does nothing" grep -q "Nothing to be done" "$W/rerun.txt"
check "the rerun leaves every status.json as it was" [ "$before" = "$(mtimes "$L")" ]

rm -rf "$L/cases/head3"
(cd "$L" && snakemake -n --cores 2 >"$W/dry_one.txt" 2>&1)
check "deleting one case: the dry run plans that case and the summary" \
  [ "$(grep -c '^rule case:' "$W/dry_one.txt")" = 1 ] && grep -q 'cases/head3/status.json' "$W/dry_one.txt"
nice -n 19 "$VSEG" cohort "$W/in" -o "$L" --threads 1 --run --cores 2 >"$W/rerun_one.txt" 2>&1
after=$(mtimes "$L")
check "deleting one case reruns that case only" \
  [ "$(diff <(echo "$before") <(echo "$after") | grep -c '^>')" = 1 ] && grep -q 'head3' <(diff <(echo "$before") <(echo "$after"))
check "and it is done again" [ "$(csv_count "$L/summary.csv" done)" = 5 ]

sed -i 's/^run_options: \[\]/run_options: ["--lambda", "1.5"]/' "$L/config.yaml"
(cd "$L" && snakemake -n --cores 2 >"$W/dry_all.txt" 2>&1)
check "changing run_options in config.yaml would rerun every case" [ "$(grep -c '^rule case:' "$W/dry_all.txt")" = 6 ]

# ---- Slurm executor --------------------------------------------------------------------------
for p in slurmctld slurmd munged sbatch sacct; do
  command -v $p >/dev/null || { echo "test_cohort: $p is missing (apt-get install slurm-wlm munge)" >&2; exit 2; }
done
echo "test_cohort: a single-node Slurm cluster in $D"
mkdir -p "$D/state" "$D/spool"
chmod 700 "$D"
dd if=/dev/urandom of="$D/munge.key" bs=1024 count=1 status=none
chmod 400 "$D/munge.key"
PIDS_FILES+=("$D/munged.pid")
nice -n 19 munged --force --key-file="$D/munge.key" --socket="$D/munge.socket" --pid-file="$D/munged.pid" \
  --log-file="$D/munged.log" --seed-file="$D/munged.seed"
HOST=$(hostname -s)
node=$(slurmd -C | head -1 | sed "s/^NodeName=[^ ]*/NodeName=$HOST NodeAddr=127.0.0.1/")
cat >"$D/slurm.conf" <<CONF
ClusterName=vsegtest
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=6917
SlurmdPort=6918
AuthType=auth/munge
AuthInfo=socket=$D/munge.socket
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$D/jobcomp.txt
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
ReturnToService=2
MinJobAge=600
$node State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$D/slurm.conf
PIDS_FILES+=("$D/slurmctld.pid" "$D/slurmd.pid")
nice -n 19 slurmctld -f "$SLURM_CONF"
nice -n 19 slurmd -f "$SLURM_CONF" -N "$HOST"
for _ in $(seq 60); do
  if sinfo -h -o '%t' 2>/dev/null | grep -q idle; then break; fi
  sleep 1
done
sinfo
check "the node is idle" bash -c "sinfo -h -o '%t' | grep -q idle"

S=$W/on_slurm
t0=$(date +%s)
nice -n 19 "$VSEG" cohort "$W/in" -o "$S" --threads 1 --run --slurm --cores 1 --jobs 6 --runtime 30 \
  >"$W/slurm_run.txt" 2>&1 || { tail -40 "$W/slurm_run.txt"; tail -20 "$D/slurmctld.log"; exit 1; }
echo "  Slurm run: $(($(date +%s) - t0)) s wall (load: $(cut -d' ' -f1-3 /proc/loadavg))"
grep -o 'submitted with SLURM jobid [0-9]*' "$W/slurm_run.txt" | sed 's/^/  /'
cut -c1-160 "$S/summary.csv"
check "Slurm: six jobs submitted" [ "$(grep -c 'submitted with SLURM jobid' "$W/slurm_run.txt")" = 6 ]
check "Slurm: five cases done" [ "$(csv_count "$S/summary.csv" done)" = 5 ]
check "Slurm: one case failed with its error line" grep -q '^corrupt,failed,.*corrupt.nii.gz' "$S/summary.csv"
check "Slurm: the same tissue volumes as the local run" \
  [ "$(cut -d, -f1-5 "$L/summary.csv")" = "$(cut -d, -f1-5 "$S/summary.csv")" ]
echo "  sacct -c (job completions):"
sacct -c --format=jobid,jobname%40,partition,nodelist,state,start,end 2>&1 | sed 's/^/    /'
check "sacct lists the six jobs completed" [ "$(sacct -c -n -P --format=state | grep -c COMPLETED)" -ge 6 ]

if [ "$fails" = 0 ]; then echo "test_cohort: all checks passed"; else echo "test_cohort: $fails check(s) failed"; fi
[ "$fails" = 0 ]
