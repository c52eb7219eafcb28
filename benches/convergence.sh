#!/bin/sh
# Resolution convergence of the scorecard's free-gel scenes (issue [fidelity] item 6): each
# scene at simulate.resolution 1, 0.5 and 1/3 mm, the layers following (1 + h/resolution:
# 2, 3, 4 for a 1 mm gel), and its decided observable's error at the default 1 mm against the
# Richardson extrapolation of the three (first order in the cell size).
# Usage: sh benches/convergence.sh [SCENE:SERIES ...]   (GELCAD=path/to/gelcad to pick a binary)
set -eu
GELCAD=${GELCAD:-target/release/gelcad}
[ -x "$GELCAD" ] || cargo build --release --quiet
OUT=${TMPDIR:-/tmp}/gelcad-convergence
mkdir -p "$OUT"
SCENES=${*:-"free-a-minus:center_height free-a-plus:tip_z cross-plate:center_height square-plate:center_height free-d-minus:tip_z"}
echo "| scene | observable | 1 mm | 0.5 mm | 1/3 mm | extrapolated | error at 1 mm |"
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
# First order in h: v(h) = v* + c h; from h = 1/2 and 1/3: v* = 3 v(1/3) - 2 v(1/2).
ext = 3 * v[2] - 2 * v[1]
err = 100 * (v[0] / ext - 1) if ext else float("nan")
print(f"| {scene} | {series} | {v[0]:.3f} | {v[1]:.3f} | {v[2]:.3f} | {ext:.3f} | {err:+.1f} % |")
PY
done
