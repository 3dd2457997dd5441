#!/usr/bin/env bash
# An `nse-check sweep` in N shards on the machines or cores GNU parallel is given, then merged:
#
#   examples/cluster/sweep-parallel.sh 8 game.toml out/ \
#          --grid algorithm.sigma=0.0001..0.8:log:8 --grid algorithm.beta=1,2,5,10
#
# Shard I runs `nse-check sweep GAME --shard I/N SWEEP-FLAGS` into OUT/shard-I-of-N.csv
# (.jsonl with --json); OUT/sweep.csv is their merge, byte for byte the output of one run.
# Extra options for parallel (e.g. `-S host1,host2` for remote machines, which need the
# binary and the game file at the same paths) go in $PARALLEL_OPTS; without GNU parallel the
# shards run with xargs -P on this machine. The binary is $NSE_CHECK (default: nse-check).
set -euo pipefail

nse="${NSE_CHECK:-nse-check}"
count="${1:?usage: $0 N GAME OUT SWEEP-FLAGS...}"
game="${2:?usage: $0 N GAME OUT SWEEP-FLAGS...}"
out="${3:?usage: $0 N GAME OUT SWEEP-FLAGS...}"
shift 3
ext=csv
for flag in "$@"; do
    [[ "$flag" == "--json" ]] && ext=jsonl
done
mkdir -p "$out"
export nse game out count ext
shard() {
    "$nse" sweep "$game" --shard "$1/$count" "${@:2}" > "$out/shard-$1-of-$count.$ext"
}
export -f shard
if command -v parallel > /dev/null && parallel --version 2> /dev/null | grep -q GNU; then
    # shellcheck disable=SC2086
    seq 1 "$count" | parallel ${PARALLEL_OPTS:-} --halt now,fail=1 -q shard {} "$@"
else
    seq 1 "$count" | xargs -P "$(nproc)" -I{} bash -c 'shard "$@"' _ {} "$@"
fi
shards=()
for i in $(seq 1 "$count"); do
    shards+=("$out/shard-$i-of-$count.$ext")
done
"$nse" merge "${shards[@]}" > "$out/sweep.$ext"
