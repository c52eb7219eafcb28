#!/bin/sh
# The beam's phase diagram (book section 6.3; issue [control] items 4 and 6): `gelcad sweep
# --grid` of beam-turnover over both step durations, scored by `turned_over > 0.5`: preparation
# × transition 10 … 100 s in 10 s steps (100 cells), or with --fine 5 … 105 s in 5 s steps
# (21 × 21 = 441 cells). Prints the wall time and cells per minute of the full run on every
# core, of a rerun that finds every cell on disk, and of one that finds 10 cells missing (a
# study killed part-way), whether the three wrote the same sweep.csv and heatmap.png, and the
# per-cell cost on one thread and on every core over one row of the grid (the speed-up from the
# second core). Numbers go to docs/PERFORMANCE.md, "Phase diagrams".
# Usage: sh benches/phase_diagram.sh [--set KEY=VALUE ...] [--fine] [--keep DIR]
#   (GELCAD=path/to/gelcad to pick a binary; --keep leaves the diagram in DIR/diagram)
set -eu
. "$(dirname "$0")/common.sh"
range=10:100:10
cells=100
keep=""
while [ $# -gt 0 ]; do
    case "$1" in
        --fine) range=5:105:5 cells=441 ;;
        --keep) keep=$2; shift ;;
    esac
    shift
done
out=${keep:-$(mktemp -d)}
[ -n "$keep" ] || trap 'rm -rf "$out"' EXIT
rm -rf "$out/diagram" "$out/row-1" "$out/row-all"
# sweep LABEL CELLS DIR GRID... : one timed sweep of beam-turnover, a table row.
sweep() {
    label=$1 n=$2 dir=$3
    shift 3
    start=$(date +%s.%N)
    # shellcheck disable=SC2086
    "$GELCAD" sweep designs/beam-turnover.toml "$@" --score 'turned_over > 0.5' \
        --out "$dir" --quiet $sets
    end=$(date +%s.%N)
    awk -v what="$label" -v n="$n" -v s="$start" -v e="$end" 'BEGIN {
        w = e - s
        if (n > 0) printf "| %s | %d | %.1f | %.1f | %.2f |\n", what, n, w, 60 * n / w, w / n
        else printf "| %s | 0 | %.1f | — | — |\n", what, w
    }'
}
grid="--grid program.step[0].duration=$range --grid program.step[1].duration=$range"
echo "| run | cells run | wall s | cells per minute | wall s per cell |"
echo "|---|---|---|---|---|"
# shellcheck disable=SC2086
sweep "full grid, $(nproc) threads" "$cells" "$out/diagram" $grid
cp "$out/diagram/sweep.csv" "$out/first.csv"
cp "$out/diagram/heatmap.png" "$out/first.png"
# shellcheck disable=SC2086
sweep "rerun, every cell on disk" 0 "$out/diagram" $grid
for k in 3 17 25 38 41 56 62 79 84 99; do
    rm "$out/diagram/cells/$(printf '%06d' "$k").json"
done
# shellcheck disable=SC2086
sweep "rerun, 10 cells missing" 10 "$out/diagram" $grid
if cmp -s "$out/first.csv" "$out/diagram/sweep.csv" && cmp -s "$out/first.png" "$out/diagram/heatmap.png"; then
    echo "same sweep.csv and heatmap.png on every run"
else
    echo "FILES DIFFER between runs"
    exit 1
fi
row=$(echo "$range" | awk -F: '{ print int(($2 - $1) / $3) + 1 }')
sweep "one row ($row cells, preparation 70 s), 1 thread" "$row" "$out/row-1" \
    --grid 'program.step[0].duration=70' --grid "program.step[1].duration=$range" --jobs 1
sweep "the same row, $(nproc) threads" "$row" "$out/row-all" \
    --grid 'program.step[0].duration=70' --grid "program.step[1].duration=$range"
awk -F, 'NR > 1 && $4 == "true" { n++ } END { printf "%d of %d cells turn over\n", n, NR - 1 }' \
    "$out/diagram/sweep.csv"
