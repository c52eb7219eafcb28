#!/bin/sh
# Where the speed targets stand (issue [speed] item 4) and what stands in the way: each target
# scene at the defaults and with each variant that removes part of the work — fewer time steps
# (simulate.dt 0.5 and 1 s against the default 0.1 s) and no floor friction — one after the
# other on one core. Prints wall seconds (result.json), Newton iterations and factorisations of
# each, and the centre height at the end as a check of what the variant changes.
# Numbers go to docs/PERFORMANCE.md, "Targets". The targets' own benchmark is
# `cargo bench --bench lattice`.
# Usage: sh benches/targets.sh [--set KEY=VALUE ...] [DESIGN ...]
#   (GELCAD=path/to/gelcad to pick a binary; the --set apply to every run)
set -eu
. "$(dirname "$0")/common.sh"
[ $# -gt 0 ] || set -- free-a-minus starfish-turnover beam-turnover width-10
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "| design | setting | wall s | Newton iterations | factorisations | centre height mm |"
echo "|---|---|---|---|---|---|"
for name in "$@"; do
    for variant in defaults simulate.dt=0.5 simulate.dt=1.0 environment.friction=0; do
        if [ "$variant" = defaults ]; then
            simulate_variant "$name" run 6 || continue
        else
            simulate_variant "$name" run 6 "$variant" || continue
        fi
        python3 - "$out/$name-run/result.json" "$name" "$variant" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
f = r["final"]
print(f"| {sys.argv[2]} | {sys.argv[3]} | {r['wall_seconds']:.2f} | {f['newton_iterations']:,}"
      f" | {f['factorizations']:,} | {f['center_height']:.3f} |")
PY
        rm -rf "$out/$name-run"
    done
done
