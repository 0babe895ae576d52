#!/usr/bin/env bash
# One shard of an experiment (mc_transfer or keepaway_transfer) as a task of a Slurm job
# array: task i of n runs `--shard i/n` and writes OUT/records-i-of-n.jsonl.
#
#   sbatch --array=0-3 cluster/shard.sbatch BINARY --out OUT [FLAGS...]
#
# BINARY is the built example (target/release/examples/mc_transfer or
# keepaway_transfer); FLAGS are the experiment's own flags, the same for every shard and
# for the merge (this script adds --shard and --threads, so FLAGS must not hold them).
# cluster/submit.sh builds the binary, submits this array and the merge job after it.
#
# The shard comes from the array: i = (SLURM_ARRAY_TASK_ID - first id) / step and
# n = SLURM_ARRAY_TASK_COUNT, so `--array=0-3` and `--array=1-4` both give shards 0/4 …
# 3/4. To rerun some shards alone, name their ids and pin the split instead:
# TD_SHARDS=n (the split) and TD_SHARD_BASE=b (the id of shard 0), as
# `sbatch --array=2 --export=ALL,TD_SHARDS=4,TD_SHARD_BASE=0 cluster/shard.sbatch ...`
# (what `cluster/submit.sh --only 2 ...` does). The thread count is the task's CPUs.
#SBATCH --job-name=td-shard
#SBATCH --cpus-per-task=1
set -euo pipefail

die() { printf 'shard.sbatch: %s\n' "$*" >&2; exit 1; }

[ $# -ge 1 ] || die "usage: sbatch --array=0-N cluster/shard.sbatch BINARY --out OUT [FLAGS...]"
bin=$1
shift
[ -x "$bin" ] || die "$bin is not an executable (build it with cargo build --release --example NAME)"
id=${SLURM_ARRAY_TASK_ID:?not a job array task: submit with sbatch --array=...}

if [ -n "${TD_SHARDS:-}" ]; then
  count=$TD_SHARDS
  offset=$((id - ${TD_SHARD_BASE:-0}))
  index=$offset
else
  count=${SLURM_ARRAY_TASK_COUNT:?}
  step=${SLURM_ARRAY_TASK_STEP:-1}
  offset=$((id - ${SLURM_ARRAY_TASK_MIN:?}))
  [ $((offset % step)) -eq 0 ] || die "array id $id is off the array's step $step"
  index=$((offset / step))
fi
[ "$offset" -ge 0 ] && [ "$index" -lt "$count" ] ||
  die "array id $id gives shard $index, outside 0..$((count - 1)) of $count"

threads=${SLURM_CPUS_PER_TASK:-1}
echo "shard $index/$count (array job ${SLURM_ARRAY_JOB_ID:-?} task $id) on $(hostname) with $threads threads"
"$bin" "$@" --shard "$index/$count" --threads "$threads"
