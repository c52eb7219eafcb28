#!/bin/sh
# Results unchanged by the speed work (issue [speed] item 5): every shipped design run with the
# solver path before it (the envelope Cholesky and the modified Newton: simulate.linear_solver
# = "envelope", simulate.krylov_iterations = 0) and with the defaults, one after the other on
# one core. The mirrored 2-D field and the shared FieldCache are not switchable: their own tests
# hold them to 1e-10 and to the bit. Prints the wall seconds of each, the largest difference
# between the final observables (benches/final_difference.py: relative to the observable's
# scale, 1 mm at least), the same with tip_y left out (the lateral tip of a body symmetric about
# y = 0, whose side is a round-off choice), and the first time any continuous series differs by
# more than 1e-3 of its scale, so a difference can be told apart from a path that parted at a
# fold or a snap-through.
# Numbers go to docs/PERFORMANCE.md, "Results unchanged".
# Usage: sh benches/speed_unchanged.sh [--set KEY=VALUE ...] [DESIGN ...]
#   (GELCAD=path/to/gelcad to pick a binary; default: every shipped design)
set -eu
. "$(dirname "$0")/common.sh"
[ $# -gt 0 ] || set -- $(ls designs/*.toml | sed 's|designs/||; s|\.toml$||')
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "| design | model | before s | default s | largest final difference | tip_y aside | series part at |"
echo "|---|---|---|---|---|---|---|"
for name in "$@"; do
    simulate_variant "$name" before 7 simulate.linear_solver=envelope \
        simulate.krylov_iterations=0 || continue
    simulate_variant "$name" default 7 || continue
    diff=$(python3 benches/final_difference.py "$out/$name-before/result.json" \
        "$out/$name-default/result.json")
    rest=$(python3 benches/final_difference.py "$out/$name-before/result.json" \
        "$out/$name-default/result.json" --except tip_y)
    python3 - "$out/$name-before/result.json" "$out/$name-default/result.json" "$name" "$diff" \
        "$rest" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
# The first sample at which any continuous observable parts by more than 1e-3 of its scale
# (counts such as floor_contacts step by one as a node touches down and are left out).
parted = None
for key, xs in a["series"].items():
    ys = b["series"].get(key)
    if ys is None or all(float(v).is_integer() for v in xs + ys if isinstance(v, (int, float))):
        continue
    scale = max([1.0] + [abs(v) for v in xs + ys if isinstance(v, (int, float))])
    for i, (x, y) in enumerate(zip(xs, ys)):
        if isinstance(x, (int, float)) and isinstance(y, (int, float)) and abs(x - y) > 1e-3 * scale:
            if parted is None or i < parted[0]:
                parted = (i, key)
            break
# A run that an `until` ended at another time has parted where the shorter one stops.
if len(a["times"]) != len(b["times"]):
    n = min(len(a["times"]), len(b["times"]))
    if parted is None or n - 1 < parted[0]:
        parted = (n - 1, "length")
at = "never" if parted is None else f"{a['times'][parted[0]]:.1f} s ({parted[1]})"
print(f"| {sys.argv[3]} | {a['model']} | {a['wall_seconds']:.2f} | {b['wall_seconds']:.2f} | {sys.argv[4]}"
      f" | {sys.argv[5]} | {at} |")
PY
done
