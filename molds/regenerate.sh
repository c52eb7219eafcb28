#!/bin/sh
# Regenerates molds/<design>/ for every design in designs/ (tests/mold.rs checks they match).
# Run from the repository root:  sh molds/regenerate.sh
set -eu
cargo build --release --quiet
for d in designs/*.toml; do
    name=$(basename "$d" .toml)
    rm -rf "molds/$name"
    ./target/release/gelcad mold "$d" --out "molds/$name" --quiet
done
