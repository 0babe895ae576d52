#!/usr/bin/env bash
# Submits a sharded experiment to Slurm: a job array whose task i of N runs `--shard i/N`
# (cluster/shard.sbatch), then a merge job that starts only when every task succeeded
# (--dependency=afterok) and writes the report (cluster/merge.sbatch).
#
#   cluster/submit.sh [OPTIONS] EXPERIMENT OUT [-- FLAGS...]
#
#   EXPERIMENT          mc_transfer or keepaway_transfer
#   OUT                 output directory on a file system every node sees: the shards'
#                       record files, logs/ and the merged report
#   FLAGS               the experiment's flags (see its --help), the same for every
#                       shard; not --out, --shard, --threads or --merge, which are set here
#   --shards N          split into N shards (default 4)
#   --cpus-per-task C   CPUs, and so threads, of each shard (default 1)
#   --only I[,J...]     submit only these shards of the N-shard split (to rerun failed
#                       ones once the rest have ended: their record files are
#                       replaced) and a new merge job
#   --no-build          do not run `cargo build --release --example EXPERIMENT`
#
# Prints `array=JOBID merge=JOBID`. The merge job is cancelled by Slurm if a shard fails
# (--kill-on-invalid-dep=yes); rerun the failed shard with --only and the same other
# arguments. Partition, account, time limit and other sbatch options come from sbatch's
# own environment variables (SBATCH_PARTITION, SBATCH_ACCOUNT, SBATCH_TIMELIMIT, ...).
set -euo pipefail

die() { printf 'submit.sh: %s\n' "$*" >&2; exit 2; }
usage="usage: cluster/submit.sh [--shards N] [--cpus-per-task C] [--only I[,J...]] [--no-build] EXPERIMENT OUT [-- FLAGS...]"
here=$(cd "$(dirname "$0")" && pwd)
repo=$(dirname "$here")

shards=4 cpus=1 only="" build=1
while [ $# -gt 0 ]; do
  case "$1" in
    --shards) shards=${2:?$usage}; shift 2 ;;
    --cpus-per-task) cpus=${2:?$usage}; shift 2 ;;
    --only) only=${2:?$usage}; shift 2 ;;
    --no-build) build=0; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    --) die "$usage" ;;
    -*) die "unknown option $1; $usage" ;;
    *) break ;;
  esac
done
[ $# -ge 2 ] || die "$usage"
exp=$1 out=$2
shift 2
if [ $# -gt 0 ]; then
  [ "$1" = "--" ] || die "experiment flags go after --; $usage"
  shift
fi
case "$exp" in
  mc_transfer|keepaway_transfer) ;;
  *) die "EXPERIMENT is mc_transfer or keepaway_transfer, not '$exp'" ;;
esac
whole='^[0-9]+$'
[[ $shards =~ $whole ]] && [ "$shards" -ge 1 ] || die "--shards needs a whole number >= 1, not '$shards'"
[[ $cpus =~ $whole ]] && [ "$cpus" -ge 1 ] || die "--cpus-per-task needs a whole number >= 1, not '$cpus'"
for flag in "$@"; do
  case "$flag" in
    --out|--out=*|--shard|--shard=*|--threads|--threads=*|--merge|--merge=*)
      die "$flag is set by the job scripts; leave it out of FLAGS" ;;
  esac
done
if [ -n "$only" ]; then
  IFS=, read -r -a picked <<<"$only"
  for i in "${picked[@]}"; do
    [[ $i =~ $whole ]] && [ "$i" -lt "$shards" ] || die "--only: '$i' is not a shard of 0..$((shards - 1))"
  done
  array=$only
else
  array="0-$((shards - 1))"
fi

if [ "$build" = 1 ]; then
  (cd "$repo" && cargo build --release --example "$exp")
fi
bin="${CARGO_TARGET_DIR:-$repo/target}/release/examples/$exp"
[ -x "$bin" ] || die "$bin is missing: build it with cargo build --release --example $exp"
bin=$(cd "$(dirname "$bin")" && pwd)/$exp
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)

jobid() { local line; line=$(cat); printf '%s' "${line%%;*}"; }
array_job=$(sbatch --parsable --job-name="$exp-shards" --array="$array" \
  --cpus-per-task="$cpus" --output="$out/logs/shard-%a.%A.out" \
  --export="ALL,TD_SHARDS=$shards,TD_SHARD_BASE=0" \
  "$here/shard.sbatch" "$bin" --out "$out" "$@" | jobid)
merge_job=$(sbatch --parsable --job-name="$exp-merge" \
  --dependency="afterok:$array_job" --kill-on-invalid-dep=yes \
  --output="$out/logs/merge.%j.out" \
  "$here/merge.sbatch" "$bin" "$out" "$shards" | jobid)
echo "array=$array_job merge=$merge_job"
