#!/bin/sh
# Behaviour unchanged: every shipped design through `gelcad run` with the binary of REV and with
# the working tree's, and every file both write compared byte for byte — result.json with its
# `wall_seconds` removed (the one field that differs between identical runs). For refactors
# that must not move a number.
# Run from anywhere: sh benches/unchanged.sh REV [NAME ...]
#   GELCAD_OLD_SED='s/…/…/' applies a sed script to REV's JSON files before comparing, for a
#   change that renames a citation in messages and nothing else (say what you mapped).
#   REV is built once into target/unchanged/REV (a git worktree, release profile); its outputs
#   are kept in target/unchanged/REV-out, so a second comparison against the same REV reruns
#   only the working tree. Set GELCAD_BASE_BIN=path to use a binary you have instead of building.
# Prints one line per design (same / DIFFERENT with the files that differ) and exits 1 if any
# design differs or fails on one side only.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
[ $# -ge 1 ] || { echo "usage: sh benches/unchanged.sh REV [NAME ...]" >&2; exit 2; }
rev=$(git rev-parse --short "$1")
shift
base="$root/target/unchanged/$rev"
# REV's binary, built on first use only (its outputs, once written, are kept).
base_bin() {
    if [ -n "${GELCAD_BASE_BIN:-}" ]; then
        echo "$GELCAD_BASE_BIN"
        return
    fi
    if [ ! -x "$base/bin/gelcad" ]; then
        rm -rf "$base/src"
        git worktree add --detach -f "$base/src" "$rev" >/dev/null
        (cd "$base/src" && cargo build --release --quiet --target-dir "$base/target")
        mkdir -p "$base/bin"
        cp "$base/target/release/gelcad" "$base/bin/gelcad"
        git worktree remove --force "$base/src"
    fi
    echo "$base/bin/gelcad"
}
cargo build --release --quiet
new_bin="$root/target/release/gelcad"
if [ $# -eq 0 ]; then
    set -- $(ls designs/*.toml | sed 's|designs/||; s|\.toml$||')
fi
old_out="$root/target/unchanged/$rev-out"
new_out=$(mktemp -d)
trap 'rm -rf "$new_out"' EXIT
mkdir -p "$old_out"
# result.json without wall_seconds; every other file as written.
normalise() {
    find "$1" -type f -name result.json | while read -r f; do
        grep -v '^  "wall_seconds": ' "$f" >"$f.tmp" && mv "$f.tmp" "$f"
    done
}
differ=0
for name in "$@"; do
    if [ ! -d "$old_out/$name" ]; then
        code=0
        "$(base_bin)" run --quiet "designs/$name.toml" --out "$old_out/$name" \
            >/dev/null 2>"$old_out/$name.err" || code=$?
        echo "$code" >"$old_out/$name.code"
        mkdir -p "$old_out/$name"
        normalise "$old_out/$name"
    fi
    code=0
    "$new_bin" run --quiet "designs/$name.toml" --out "$new_out/$name" \
        >/dev/null 2>"$new_out/$name.err" || code=$?
    mkdir -p "$new_out/$name"
    normalise "$new_out/$name"
    old_code=$(cat "$old_out/$name.code")
    if [ -n "${GELCAD_OLD_SED:-}" ]; then
        rm -rf "$new_out/$name.old"
        cp -r "$old_out/$name" "$new_out/$name.old"
        find "$new_out/$name.old" -type f -name '*.json' -exec sed -i "$GELCAD_OLD_SED" {} +
        old_dir="$new_out/$name.old"
    else
        old_dir="$old_out/$name"
    fi
    files=$(diff -rq "$old_dir" "$new_out/$name" 2>&1 | sed "s|$old_out/||; s|$new_out/||" | tr '\n' ';')
    if [ "$code" != "$old_code" ] || [ -n "$files" ]; then
        differ=1
        echo "$name: DIFFERENT (exit $old_code -> $code) $files"
    else
        echo "$name: same (exit $code)"
    fi
done
exit $differ
