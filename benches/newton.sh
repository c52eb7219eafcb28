#!/bin/sh
# Newton between factorisations (issue [speed] item 2): each design run with the kept factor's
# own direction, refactored when Newton contracts slowly (simulate.krylov_iterations = 0), and
# with the default, the kept factor preconditioning conjugate gradients on the current Hessian;
# one after the other on one core. Prints wall seconds (result.json), factorisations, Newton
# iterations and products of each, and the largest difference between their final
# observables (result.json "final", less the solver's own counts) relative to the
# observable's scale (its largest magnitude, 1 mm at least). Numbers go to
# docs/PERFORMANCE.md, "Linear solver".
# Usage: sh benches/newton.sh [--set KEY=VALUE ...] [DESIGN ...]
#   (GELCAD=path/to/gelcad to pick a binary; default: the lattice scenes of the card)
set -eu
. "$(dirname "$0")/common.sh"
[ $# -gt 0 ] || set -- free-a-minus free-a-plus free-b-minus square-plate beam-turnover \
    starfish-turnover width-10
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "| design | modified Newton s | default s | speed-up | factorisations | Newton iterations | products | largest final difference |"
echo "|---|---|---|---|---|---|---|---|"
for name in "$@"; do
    simulate_variant "$name" 0 8 simulate.krylov_iterations=0 || continue
    simulate_variant "$name" default 8 || continue
    diff=$(python3 benches/final_difference.py "$out/$name-0/result.json" \
        "$out/$name-default/result.json")
    python3 - "$out/$name-0/result.json" "$out/$name-default/result.json" "$name" "$diff" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
fa, fb = a["final"], b["final"]
ta, tb = a["wall_seconds"], b["wall_seconds"]
print(f"| {sys.argv[3]} | {ta:.2f} | {tb:.2f} | {ta / tb:.2f}x | {fa['factorizations']:,} → {fb['factorizations']:,}"
      f" | {fa['newton_iterations']:,} → {fb['newton_iterations']:,} | {fb.get('krylov_iterations', 0):,}"
      f" | {sys.argv[4]} |")
PY
done
