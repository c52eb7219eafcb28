#!/bin/sh
# Every shipped design through the main job: does `gelcad run` complete every stage, and at
# what cost. Catches a book scene that stops part-way (numerical trouble, an unsupported
# electrode) which the tests, running shortened programs, would not see.
# Builds the release binary and runs `gelcad run designs/NAME.toml` for each design, one after
# the other on one core; prints a Markdown table (design, exit code, wall s, peak RSS MB, the
# first FAILED stage's message) and exits 1 if any run failed.
# Run from anywhere: sh benches/designs.sh [NAME ...]  (numbers go in docs/PERFORMANCE.md,
# "Every shipped design", and failures in docs/VALIDATION.md).
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
if [ ! -x /usr/bin/time ]; then
    echo "benches/designs.sh needs GNU time at /usr/bin/time (Debian package 'time')" >&2
    exit 2
fi
cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
if [ $# -eq 0 ]; then
    set -- $(ls designs/*.toml | sed 's|designs/||; s|\.toml$||')
fi
failed=0
echo "| design | exit | wall s | peak RSS MB | failure |"
echo "|---|---|---|---|---|"
for name in "$@"; do
    code=0
    /usr/bin/time -v "${CARGO_TARGET_DIR:-target}/release/gelcad" run --quiet "designs/$name.toml" --out "$out/$name" \
        >/dev/null 2>"$out/$name.err" || code=$?
    rss=$(sed -n 's/^[[:space:]]*Maximum resident set size (kbytes): //p' "$out/$name.err")
    wall=$(sed -n 's/^[[:space:]]*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$out/$name.err")
    # m:ss.cc -> seconds
    secs=$(echo "$wall" | awk -F: '{ if (NF == 3) print $1 * 3600 + $2 * 60 + $3; else print $1 * 60 + $2 }')
    why=""
    if [ "$code" -ne 0 ]; then
        failed=1
        # The first failed stage's detail from run.json (quiet runs print only the summary).
        why=$(grep -A1 '"status": "failed"' "$out/$name/run.json" 2>/dev/null |
            sed -n 's/^[[:space:]]*"detail": "\(.*\)",*$/\1/p' | head -n1 | cut -c1-160)
        [ -n "$why" ] || why=$(grep -m1 "^error" "$out/$name.err" | cut -c1-160)
        why=$(echo "$why" | sed 's/|/\\|/g')
    fi
    echo "| $name | $code | $secs | $((rss / 1024)) | $why |"
done
exit $failed
