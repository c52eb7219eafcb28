#!/bin/sh
# The lattice's two linear solvers on the same scenes (issue [speed] item 1): each design run
# with the envelope (hand-written skyline Cholesky, reverse Cuthill–McKee) and with faer's
# sparse Cholesky (approximate minimum degree, supernodal), one after the other on one core;
# prints wall seconds of each and the largest difference between their final observables
# (result.json "final", less the solver's own counts), relative to the observable's scale (its largest magnitude, 1 mm at
# least). Numbers go to docs/PERFORMANCE.md, "Linear solver".
# A third run with simulate.linear_solver = "auto" (the default) shows which one it picks.
# Usage: sh benches/solvers.sh [--set KEY=VALUE ...] [DESIGN ...]
#   (GELCAD=path/to/gelcad to pick a binary; default: the whole lattice set of the card)
set -eu
. "$(dirname "$0")/common.sh"
[ $# -gt 0 ] || set -- free-a-minus free-a-plus free-b-minus cross-plate square-plate \
    wave-plate-b beam-turnover starfish-turnover curl-m2 width-4 width-10
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "| design | settings | envelope s | sparse s | speed-up | auto picks | largest final difference |"
echo "|---|---|---|---|---|---|---|"
for name in "$@"; do
    simulate_variant "$name" envelope 7 simulate.linear_solver=envelope || continue
    simulate_variant "$name" sparse 7 simulate.linear_solver=sparse || continue
    simulate_variant "$name" auto 7 simulate.linear_solver=auto || continue
    diff=$(python3 benches/final_difference.py "$out/$name-envelope/result.json" \
        "$out/$name-sparse/result.json")
    python3 - "$out/$name-envelope/result.json" "$out/$name-sparse/result.json" \
        "$out/$name-auto/result.json" "$name" "${sets:-defaults}" "$diff" <<'PY'
import json, sys
a, b, auto = (json.load(open(p)) for p in sys.argv[1:4])
# Same solver, same bytes: auto's series equal one run's exactly.
picks = "envelope" if auto["series"] == a["series"] else "sparse" if auto["series"] == b["series"] else "both (re-decided as self-contact changes the pattern)"
ta, tb = a["wall_seconds"], b["wall_seconds"]
print(f"| {sys.argv[4]} | {sys.argv[5].strip()} | {ta:.2f} | {tb:.2f} | {ta / tb:.2f}x | {picks} | {sys.argv[6]} |")
PY
done
