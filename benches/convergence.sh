#!/bin/sh
# Resolution convergence of the scorecard's free-gel scenes (issue [fidelity] item 6): each
# scene at simulate.resolution 1, 0.5 and 1/3 mm, the layers following (1 + h/resolution:
# 2, 3, 4 for a 1 mm gel), and the decided observable's difference at 1 mm and 0.5 mm from the
# 1/3 mm run. Not an extrapolation: the differences fall slower than first order in the cell
# size (free-a-minus) or change sign (free-a-plus), so no convergence order can be read off
# three resolutions; the 1/3 mm run is the finest affordable reference (~30 s a scene).
# Usage: sh benches/convergence.sh [SCENE:SERIES ...]   (GELCAD=path/to/gelcad to pick a binary)
set -eu
# The binary of this checkout, built first (a stale one would measure old code).
if [ -z "${GELCAD:-}" ]; then
    cargo build --release --quiet
    GELCAD=${CARGO_TARGET_DIR:-target}/release/gelcad
fi
OUT=${TMPDIR:-/tmp}/gelcad-convergence
mkdir -p "$OUT"
SCENES=${*:-"free-a-minus:center_height free-a-plus:tip_z cross-plate:center_height square-plate:center_height free-d-minus:tip_z"}
echo "| scene | observable | 1 mm | 0.5 mm | 1/3 mm | 1 mm vs 1/3 | 0.5 mm vs 1/3 |"
echo "|---|---|---|---|---|---|---|"
for pair in $SCENES; do
  scene=${pair%%:*}; series=${pair#*:}
  for r in 1 0.5 0.3333333333; do
    "$GELCAD" simulate "designs/$scene.toml" --out "$OUT/$scene-$r" -q --set simulate.resolution=$r &
  done
  wait
  python3 - "$OUT" "$scene" "$series" <<'PY'
import json, sys
out, scene, series = sys.argv[1:]
v = [json.load(open(f"{out}/{scene}-{r}/result.json"))["series"][series][-1] for r in ("1", "0.5", "0.3333333333")]
rel = lambda x: 100 * (x / v[2] - 1) if v[2] else float("nan")
print(f"| {scene} | {series} | {v[0]:.3f} | {v[1]:.3f} | {v[2]:.3f} | {rel(v[0]):+.1f} % | {rel(v[1]):+.1f} % |")
PY
done
