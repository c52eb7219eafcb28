#!/bin/sh
# Study throughput (issue [speed] item 3): one `gelcad sweep` of beam-turnover over the switch
# time (the first step's duration, 40 … 75 s: a row of the book's phase diagram, section 6.3),
# run on one thread and on every core; its runs go over the cores and share one field. Prints
# the wall time of each, the runs per minute, and whether the two wrote the same files
# (result.json's wall_seconds aside). Numbers go to docs/PERFORMANCE.md, "Studies".
# Usage: sh benches/studies.sh [--set KEY=VALUE ...] [DESIGN [PARAM [VALUES]]]
#   (GELCAD=path/to/gelcad to pick a binary)
set -eu
. "$(dirname "$0")/common.sh"
design=${1:-beam-turnover}
param=${2:-program.step[0].duration}
values=${3:-40,45,50,55,60,65,70,75}
runs=$(echo "$values" | tr ',' '\n' | wc -l)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cores=$(nproc)
echo "| threads | runs | wall s | runs per minute |"
echo "|---|---|---|---|"
for threads in 1 "$cores"; do
    start=$(date +%s.%N)
    # shellcheck disable=SC2086
    RAYON_NUM_THREADS=$threads "$GELCAD" sweep "designs/$design.toml" --param "$param" \
        --values "$values" --out "$out/$threads" --quiet $sets
    end=$(date +%s.%N)
    awk -v t="$threads" -v n="$runs" -v s="$start" -v e="$end" \
        'BEGIN { w = e - s; printf "| %s | %d | %.1f | %.1f |\n", t, n, w, 60 * n / w }'
    find "$out/$threads" -name result.json -exec sed -i '/"wall_seconds"/d' {} +
done
if diff -r "$out/1" "$out/$cores" >/dev/null; then
    echo "same files on 1 and $cores threads"
else
    echo "FILES DIFFER between 1 and $cores threads"
    exit 1
fi
