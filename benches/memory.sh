#!/bin/sh
# Peak memory (and wall time) of whole lattice runs: the target is starfish-turnover <= 50 MB
# peak (issue [speed]); free-a-minus has none and is reported alongside.
# Builds the release binary and runs `gelcad simulate` under GNU time (`/usr/bin/time -v`,
# "Maximum resident set size"); the field's set-up and every result file are included.
# Run from anywhere: sh benches/memory.sh  (prints one line per design; numbers go in
# docs/PERFORMANCE.md, "Lattice model").
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
if [ ! -x /usr/bin/time ]; then
    echo "benches/memory.sh needs GNU time at /usr/bin/time (Debian package 'time')" >&2
    exit 2
fi
cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for name in free-a-minus starfish-turnover; do
    /usr/bin/time -v "${CARGO_TARGET_DIR:-target}/release/gelcad" simulate "designs/$name.toml" --out "$out/$name" \
        >/dev/null 2>"$out/$name.time"
    rss=$(sed -n 's/^[[:space:]]*Maximum resident set size (kbytes): //p' "$out/$name.time")
    wall=$(sed -n 's/^[[:space:]]*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$out/$name.time")
    user=$(sed -n 's/^[[:space:]]*User time (seconds): //p' "$out/$name.time")
    echo "$name: peak RSS $((rss / 1024)) MB ($rss kB), wall $wall, user ${user} s"
done
