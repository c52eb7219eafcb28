#!/bin/sh
# The book's gel-weight observations over the uncalibrated pair (net weight, conductivity):
# which (ρ, σ) reproduce which of them (docs/VALIDATION.md, "A calibrated default?").
# E follows ρ along the cantilever table's line E = 35 kPa × ρ/2.2 (docs/physics.md §3.4: the book measured
# E/ρ in air). For each pair it runs width-4/-6/-8/-10, beam-turnover switched at 40 s and at
# 70 s, starfish-turnover to 41 s, free-a-plus and free-a-minus, and prints one Markdown row:
# closest ends of each width (folded below ~4 mm), the beam's lowest orientation to 70 s after
# a 40 s switch and its orientation at 80 s after a 70 s switch (1 as laid, < 0 toppled), the
# starfish's centre height at 40 s, free-a-plus's tip_z and free-a-minus's centre at 70 s.
# Needs python3 for the table. About a minute per pair on one core.
# Run: sh benches/calibration_map.sh "1.1 1.2 1.3 1.5" "0.34 0.5 0.6"
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
rhos=${1:-"1.1 1.2 1.3 1.5"}
sigmas=${2:-"0.34 0.5 0.6"}
cargo build --release --quiet
g=${CARGO_TARGET_DIR:-target}/release/gelcad
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "| ρ (E kPa) | σ | width 4/6/8/10: closest ends [mm] (book: fold, fold, no, no) | beam, 40 s switch: min orientation to 70 s (book: no turn) | beam, 70 s switch: orientation at 80 s (book: turned by 75 s) | starfish centre at 40 s (book 6 mm) | free-a-plus tip_z / free-a-minus centre at 70 s [mm] |"
echo "|---|---|---|---|---|---|---|"
for rho in $rhos; do
    e=$(awk -v r="$rho" 'BEGIN { printf "%.1f", 35000 * r / 2.2 }')
    for s in $sigmas; do
        d="$out/r$rho-s$s"
        mkdir -p "$d"
        set -- --quiet --set material.density="$rho" --set material.youngs_modulus="$e" \
            --set solution.conductivity="$s"
        sim() {
            n=$1
            shift
            $g simulate "designs/$n.toml" "$@" >/dev/null 2>"$d/err" || { cat "$d/err" >&2; exit 1; }
        }
        for w in 4 6 8 10; do sim width-$w "$@" --out "$d/w$w"; done
        sim beam-turnover "$@" --set 'program.step[0].duration=40' --out "$d/b40"
        sim beam-turnover "$@" --set 'program.step[0].duration=70' --out "$d/b70"
        sim starfish-turnover "$@" --set 'program.step[1].duration=1' --out "$d/sf"
        sim free-a-plus "$@" --out "$d/fap"
        sim free-a-minus "$@" --out "$d/fam"
        python3 - "$d" "$rho" "$s" <<'PY'
import csv, sys
d, rho, s = sys.argv[1:]
ser = lambda p: [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(f"{d}/{p}/series.csv"))]
at = lambda rows, k, t: min(rows, key=lambda r: abs(r["t"] - t))[k]
w = [min(r["end_to_end"] for r in ser(f"w{x}")) for x in (4, 6, 8, 10)]
b40 = min(r["orientation"] for r in ser("b40") if 40 <= r["t"] <= 70)
b70 = at(ser("b70"), "orientation", 80)
sf = at(ser("sf"), "center_height", 40)
fap, fam = ser("fap")[-1]["tip_z"], ser("fam")[-1]["center_height"]
e = 35 * float(rho) / 2.2
print(f"| {rho} ({e:.1f}) | {s} | {' / '.join('%.1f' % x for x in w)} | {b40:.2f} | {b70:.2f} | {sf:.2f} | {fap:.2f} / {fam:.2f} |")
PY
    done
done
