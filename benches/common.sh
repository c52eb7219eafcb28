# Sourced by the bench scripts (`. "$(dirname "$0")/common.sh"`): moves to the checkout's root,
# sets GELCAD to the binary (GELCAD given, or this checkout's, built first: a stale one would
# measure old code), and takes the leading `--set KEY=VALUE` arguments off "$@" into $sets.
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
if [ -z "${GELCAD:-}" ]; then
    cargo build --release --quiet
    GELCAD=${CARGO_TARGET_DIR:-target}/release/gelcad
fi
sets=""
while [ $# -gt 0 ] && [ "$1" = "--set" ]; do
    sets="$sets --set $2"
    shift 2
done
