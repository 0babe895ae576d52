#!/usr/bin/env bash
# The merge of a sharded experiment as a Slurm job: analyses OUT/records-*-of-N.jsonl
# together and writes the report (report.txt, results.json, ...) to OUT.
#
#   sbatch --dependency=afterok:ARRAY_JOB cluster/merge.sbatch BINARY OUT N
#
# BINARY is the example the shards ran, N their split. The merge itself refuses a set
# with a shard missing, repeated or from another run, naming the shard (exit status 1).
#SBATCH --job-name=td-merge
#SBATCH --cpus-per-task=1
set -euo pipefail

die() { printf 'merge.sbatch: %s\n' "$*" >&2; exit 1; }

[ $# -eq 3 ] || die "usage: sbatch --dependency=afterok:ARRAY cluster/merge.sbatch BINARY OUT N"
bin=$1 out=$2 count=$3
[ -x "$bin" ] || die "$bin is not an executable"
shopt -s nullglob
files=("$out"/records-*-of-"$count".jsonl)
[ ${#files[@]} -gt 0 ] || die "no $out/records-*-of-$count.jsonl to merge"
echo "merging ${#files[@]} record files of $count shards in $out"
"$bin" --merge "${files[@]}" --out "$out"
