#!/bin/sh
# The beam's phase diagram (book section 6.3; issue [control] item 4): `gelcad sweep --grid` of
# beam-turnover over both step durations, preparation 10 … 100 s and transition 10 … 100 s in
# 10 s steps (100 cells), scored by `turned_over > 0.5`. Prints the wall time and cells per
# minute of the full run, of a rerun that finds every cell on disk, and of one that finds 10
# cells missing (a study killed part-way), and whether the three wrote the same sweep.csv and
# heatmap.png. Numbers go to docs/PERFORMANCE.md, "Phase diagrams".
# Usage: sh benches/phase_diagram.sh [--set KEY=VALUE ...] [--keep DIR]
#   (GELCAD=path/to/gelcad to pick a binary; --keep leaves the diagram in DIR)
set -eu
. "$(dirname "$0")/common.sh"
keep=""
if [ "${1:-}" = "--keep" ]; then
    keep=$2
fi
out=${keep:-$(mktemp -d)}
[ -n "$keep" ] || trap 'rm -rf "$out"' EXIT
rm -rf "$out/diagram"
sweep() {
    start=$(date +%s.%N)
    # shellcheck disable=SC2086
    "$GELCAD" sweep designs/beam-turnover.toml --grid 'program.step[0].duration=10:100:10' \
        --grid 'program.step[1].duration=10:100:10' --score 'turned_over > 0.5' \
        --out "$out/diagram" --quiet $sets
    end=$(date +%s.%N)
    awk -v what="$1" -v n="$2" -v s="$start" -v e="$end" \
        'BEGIN { w = e - s; printf "| %s | %d | %.1f | %.1f |\n", what, n, w, 60 * n / w }'
}
echo "| run | cells run | wall s | cells per minute |"
echo "|---|---|---|---|"
sweep "full, $(nproc) threads" 100
cp "$out/diagram/sweep.csv" "$out/first.csv"
cp "$out/diagram/heatmap.png" "$out/first.png"
sweep "rerun, every cell on disk" 0
for k in 03 17 25 38 41 56 62 79 84 99; do
    rm "$out/diagram/cells/0000$k.json"
done
sweep "rerun, 10 cells missing" 10
if cmp -s "$out/first.csv" "$out/diagram/sweep.csv" && cmp -s "$out/first.png" "$out/diagram/heatmap.png"; then
    echo "same sweep.csv and heatmap.png on every run"
else
    echo "FILES DIFFER between runs"
    exit 1
fi
awk -F, 'NR > 1 && $4 == "true" { n++ } END { printf "%d of %d cells turn over\n", n, NR - 1 }' \
    "$out/diagram/sweep.csv"
