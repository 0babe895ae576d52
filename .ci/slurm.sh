#!/usr/bin/env bash
# Slurm CI (issue 14): runs the cluster/ job scripts on a real one-node Slurm on
# localhost and checks that a sharded run merged by a dependent job is the unsharded run
# byte for byte.
#
# Installs Debian's slurm-wlm and munge when missing, starts munged, slurmctld and slurmd
# (2 CPUs, private state, sockets and logs in a temporary directory), then:
#  1. mc_transfer through cluster/submit.sh: a 3-task array and its merge job; report.txt
#     and results.json must equal the unsharded run's;
#  2. the same with shard 1 made to fail: its task must fail, the merge job be cancelled,
#     a merge by hand refuse the set naming shard 1/3, and `submit.sh --only 1` (shard 1
#     alone and a new merge) give the unsharded report again;
#  3. one small keepaway table (Table 6) through cluster/shard.sbatch and
#     cluster/merge.sbatch submitted by hand, with array ids from 1, compared the same way.
# Every wait is bounded (SLURM_CI_TIMEOUT seconds per wait, default 600); the daemons are
# stopped by their PIDs. Needs root (slurmd runs the jobs as the submitting user, here
# root). Exit status: 0 passed, 2 skipped (packages cannot be installed, or not root),
# anything else failed.
set -uo pipefail
cd "$(dirname "$0")/.."
started=$(date +%s)
step() { printf '\n=== slurm [%3d s]: %s\n' "$(($(date +%s) - started))" "$*"; }
skip() { printf '\n!!!!!!!! SKIPPED: %s !!!!!!!!\n' "$*" >&2; }
die() {
  printf '\n######## FAILED: %s ########\n' "$*" >&2
  for log in "$work"/*.log; do
    [ -f "$log" ] && { echo "--- tail of $log" >&2; tail -20 "$log" >&2; }
  done
  exit 1
}

timeout_s="${SLURM_CI_TIMEOUT:-600}"
tools=(sbatch squeue scontrol sinfo slurmctld slurmd munged munge)
have_tools() {
  local t
  for t in "${tools[@]}"; do command -v "$t" >/dev/null || return 1; done
}

if [ "$(id -u)" != 0 ]; then
  skip "not root: a private slurmd cannot be started, the Slurm run was NOT done"
  exit 2
fi
work=$(mktemp -d)
pids=() names=()
# started_daemon NAME: records the PID of the daemon just started in the background.
started_daemon() {
  pids+=($!) names+=("$1")
  echo "  $1 pid $!"
}
stop_daemons() {
  local k pid i
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null; done
  for k in "${!pids[@]}"; do
    pid=${pids[$k]}
    for ((i = 0; i < 50; i++)); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
    if kill -0 "$pid" 2>/dev/null; then
      kill -KILL "$pid" 2>/dev/null
      echo "  ${names[$k]} (pid $pid) killed after 10 s"
    else
      echo "  ${names[$k]} (pid $pid) stopped"
    fi
  done
  pids=() names=()
}
trap 'stop_daemons; rm -rf "$work"' EXIT

if ! have_tools; then
  step "installing slurm-wlm and munge"
  if command -v apt-get >/dev/null; then
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
        apt-get install -y -qq --no-install-recommends slurm-wlm munge; } >"$work/apt.out" 2>&1 ||
      tail -5 "$work/apt.out"
  fi
fi
if ! have_tools; then
  skip "slurm-wlm and munge are not installed and could not be installed: the Slurm run was NOT done"
  exit 2
fi
slurmctld -V

step "build the examples"
cargo build -q --release --example mc_transfer --example keepaway_transfer ||
  die "cargo build --release --example mc_transfer --example keepaway_transfer"
bins="${CARGO_TARGET_DIR:-$PWD/target}/release/examples"
mc="$bins/mc_transfer"
ka="$bins/keepaway_transfer"

step "munged (private key and socket)"
mkdir -m 700 "$work/munge"
head -c 1024 /dev/urandom >"$work/munge/munge.key"
chmod 600 "$work/munge/munge.key"
sock="$work/munge/munge.socket"
munged --force --foreground --key-file="$work/munge/munge.key" --socket="$sock" \
  --pid-file="$work/munge/munged.pid" --seed-file="$work/munge/munged.seed" \
  --log-file="$work/munged.log" >"$work/munged.out" 2>&1 &
started_daemon munged
for ((i = 0; i < 50; i++)); do
  munge -n -S "$sock" 2>/dev/null | unmunge -S "$sock" >/dev/null 2>&1 && break
  sleep 0.2
done
munge -n -S "$sock" | unmunge -S "$sock" >/dev/null || die "munged does not answer on $sock"

step "slurmctld and slurmd: one node, 2 CPUs"
node=$(hostname -s)
mkdir -p "$work/state" "$work/spool"
export SLURM_CONF="$work/slurm.conf"
cat >"$SLURM_CONF" <<EOF
ClusterName=td-ci
SlurmctldHost=$node
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
MpiDefault=none
ReturnToService=2
MinJobAge=3600
SlurmctldPort=16817
SlurmdPort=16818
NodeName=$node NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=ci Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -i -f "$SLURM_CONF" >"$work/slurmctld.out" 2>&1 &
started_daemon slurmctld
slurmd -D -f "$SLURM_CONF" -N "$node" >"$work/slurmd.out" 2>&1 &
started_daemon slurmd
deadline=$(($(date +%s) + 60))
until [ "$(sinfo -h -n "$node" -o %T 2>/dev/null)" = idle ]; do
  [ "$(date +%s)" -lt "$deadline" ] || die "the node is not idle after 60 s: $(sinfo 2>&1)"
  sleep 1
done
sinfo

# wait_jobs ID...: waits (bounded) until no job of ID... is pending or running.
wait_jobs() {
  local ids deadline
  ids=$(IFS=,; echo "$*")
  deadline=$(($(date +%s) + timeout_s))
  while [ -n "$(squeue -h -j "$ids" -o %i 2>/dev/null)" ]; do
    [ "$(date +%s)" -lt "$deadline" ] || {
      squeue -j "$ids"
      die "jobs $ids still queued or running after $timeout_s s"
    }
    sleep 1
  done
}

# states ID: prints "JOB STATE EXIT" for the job, or for each task of an array as
# "ARRAYJOB_TASK STATE EXIT", in task order.
states() {
  scontrol show job -o "$1" | tr ' ' '\n' |
    awk -F= '/^JobId=/{id=$2} /^ArrayJobId=/{id=$2} /^ArrayTaskId=/{id=id"_"$2}
             /^JobState=/{st=$2} /^ExitCode=/{print id, st, $2}' | sort -t_ -k2n
}

# expect ID STATE: fails unless every task of job ID ended in STATE.
expect() {
  local got
  got=$(states "$1")
  echo "$got" | sed 's/^/  job /'
  echo "$got" | awk -v want="$2" '$2 != want {bad=1} END {exit bad || NR == 0}' ||
    die "job $1: not every task is $2"
}

# same DIR_A DIR_B: the reports of two runs are byte for byte the same.
same() {
  local f
  for f in report.txt results.json; do
    cmp "$1/$f" "$2/$f" || die "$2/$f differs from the unsharded $1/$f"
    echo "  cmp $f: identical ($(wc -c <"$1/$f") bytes)"
  done
}

mc_flags=(--trials 5 --episodes 20 --source-episodes 30)

step "mc_transfer: unsharded reference run"
"$mc" "${mc_flags[@]}" --threads 2 --out "$work/mc-ref" >/dev/null 2>"$work/mc-ref.err" ||
  die "the unsharded mc_transfer run: $(cat "$work/mc-ref.err")"

step "mc_transfer: a 3-task array and its merge job (cluster/submit.sh)"
ids=$(cluster/submit.sh --no-build --shards 3 mc_transfer "$work/mc" -- "${mc_flags[@]}") ||
  die "cluster/submit.sh"
echo "  $ids"
array=${ids#array=} array=${array%% *} merge=${ids##*merge=}
wait_jobs "$array" "$merge"
expect "$array" COMPLETED
expect "$merge" COMPLETED
same "$work/mc-ref" "$work/mc"

step "mc_transfer: shard 1 fails, the merge is cancelled, shard 1 is resubmitted alone"
mkdir -p "$work/mc-retry/records-1-of-3.jsonl"  # a directory: shard 1 cannot write its file
ids=$(cluster/submit.sh --no-build --shards 3 mc_transfer "$work/mc-retry" -- "${mc_flags[@]}") ||
  die "cluster/submit.sh"
echo "  $ids"
array=${ids#array=} array=${array%% *} merge=${ids##*merge=}
wait_jobs "$array" "$merge"
got=$(states "$array")
echo "$got" | sed 's/^/  job /'
[ "$(echo "$got" | awk '$2 == "FAILED"' | wc -l)" = 1 ] &&
  echo "$got" | grep -q "^${array}_1 FAILED" || die "shard 1 did not fail alone"
echo "  shard 1's log ends: $(tail -1 "$work/mc-retry/logs/shard-1.$array.out")"
expect "$merge" CANCELLED
rmdir "$work/mc-retry/records-1-of-3.jsonl"
"$mc" --merge "$work"/mc-retry/records-*-of-3.jsonl --out "$work/mc-partial" \
  >/dev/null 2>"$work/partial.err"
rc=$?
echo "  merge of shards 0 and 2 by hand: exit status $rc: $(cat "$work/partial.err")"
[ "$rc" = 1 ] && grep -q "missing 1/3" "$work/partial.err" ||
  die "the merge of an incomplete set did not refuse it naming shard 1/3"
ids=$(cluster/submit.sh --no-build --shards 3 --only 1 mc_transfer "$work/mc-retry" -- \
  "${mc_flags[@]}") || die "cluster/submit.sh --only 1"
echo "  resubmitted: $ids"
array=${ids#array=} array=${array%% *} merge=${ids##*merge=}
wait_jobs "$array" "$merge"
expect "$array" COMPLETED
expect "$merge" COMPLETED
same "$work/mc-ref" "$work/mc-retry"

ka_flags=(--table 6 --trials 3 --max-hours 0.05)

step "keepaway_transfer: unsharded reference run (Table 6, 3 trials, 0.05 h)"
"$ka" "${ka_flags[@]}" --threads 2 --out "$work/ka-ref" >/dev/null 2>"$work/ka-ref.err" ||
  die "the unsharded keepaway_transfer run: $(cat "$work/ka-ref.err")"

step "keepaway_transfer: sbatch --array=1-3 cluster/shard.sbatch, then cluster/merge.sbatch"
mkdir -p "$work/ka/logs"
array=$(sbatch --parsable --array=1-3 --output="$work/ka/logs/shard-%a.out" \
  cluster/shard.sbatch "$ka" --out "$work/ka" "${ka_flags[@]}") || die "sbatch (keepaway array)"
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --output="$work/ka/logs/merge.out" cluster/merge.sbatch "$ka" "$work/ka" 3) ||
  die "sbatch (keepaway merge)"
merge=${merge%%;*}
echo "  array=$array merge=$merge"
wait_jobs "$array" "$merge"
expect "$array" COMPLETED
expect "$merge" COMPLETED
head -1 "$work/ka/logs/shard-1.out"
same "$work/ka-ref" "$work/ka"

step "stop the daemons"
stop_daemons
printf '\nslurm: passed in %d s\n' "$(($(date +%s) - started))"
