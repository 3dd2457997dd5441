#!/usr/bin/env bash
# One shard of an `nse-check sweep` per task of a Slurm job array, then one merge.
#
#   sbatch --array=1-8 examples/cluster/sweep-array.sh game.toml out/ \
#          --grid algorithm.sigma=0.0001..0.8:log:8 --grid algorithm.beta=1,2,5,10
#   examples/cluster/sweep-array.sh --merge out/        # after the array (or as a dependent
#                                                       # job: sbatch --dependency=afterok:JOB)
#
# Task k of an array of N tasks runs `nse-check sweep GAME --shard I/N SWEEP-FLAGS` with
# I = k - SLURM_ARRAY_TASK_MIN + 1 and writes OUT/shard-I-of-N.csv (.jsonl with --json). A
# point's seed depends on the point, never on the shard, so `--merge` (`nse-check merge`)
# writes OUT/sweep.csv byte for byte equal to the output of one unsharded run. The binary is
# $NSE_CHECK (default: nse-check on the PATH).
#
#SBATCH --job-name=nse-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
set -euo pipefail

nse="${NSE_CHECK:-nse-check}"

if [[ "${1:-}" == "--merge" ]]; then
    out="${2:?usage: $0 --merge OUT}"
    shopt -s nullglob
    shards=("$out"/shard-*-of-*.*)
    if (( ${#shards[@]} == 0 )); then
        echo "$0: no shard-I-of-N files in $out" >&2
        exit 2
    fi
    name="${shards[0]##*/}"
    count="${name#shard-*-of-}"
    count="${count%%.*}"
    ext="${name##*.}"
    if (( ${#shards[@]} != count )); then
        echo "$0: $out holds ${#shards[@]} shards of $count" >&2
        exit 2
    fi
    "$nse" merge "${shards[@]}" > "$out/sweep.$ext.tmp"
    mv "$out/sweep.$ext.tmp" "$out/sweep.$ext"
    exit 0
fi

game="${1:?usage: $0 GAME OUT SWEEP-FLAGS... (inside a Slurm job array), or $0 --merge OUT}"
out="${2:?usage: $0 GAME OUT SWEEP-FLAGS...}"
shift 2
: "${SLURM_ARRAY_TASK_ID:?not inside a Slurm job array (submit with sbatch --array=1-N)}"
: "${SLURM_ARRAY_TASK_COUNT:?not inside a Slurm job array}"
first="${SLURM_ARRAY_TASK_MIN:-1}"
index=$(( SLURM_ARRAY_TASK_ID - first + 1 ))
count="$SLURM_ARRAY_TASK_COUNT"
ext=csv
for flag in "$@"; do
    [[ "$flag" == "--json" ]] && ext=jsonl
done
mkdir -p "$out"
target="$out/shard-$index-of-$count.$ext"
# written under a temporary name first, so a failed task leaves no shard for --merge
"$nse" sweep "$game" --shard "$index/$count" "$@" > "$target.tmp"
mv "$target.tmp" "$target"
