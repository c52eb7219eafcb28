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

# simulate_variant NAME LABEL CELLS [SETTING ...]: runs designs/NAME.toml into $out/NAME-LABEL
# with `--set SETTING` for each SETTING and the command line's leading --set ($sets); on a
# failure prints a table row of CELLS cells that names it and returns 1.
simulate_variant() {
    name=$1 label=$2 cells=$3
    shift 3
    extra=""
    for setting in "$@"; do
        extra="$extra --set $setting"
    done
    # shellcheck disable=SC2086
    "$GELCAD" simulate "designs/$name.toml" --out "$out/$name-$label" --quiet $extra $sets \
        >/dev/null 2>"$out/$name-$label.err" && return 0
    row="| $name | failed ($label): $(head -c 200 "$out/$name-$label.err" | tr '\n|' '  ') |"
    i=2
    while [ "$i" -lt "$cells" ]; do
        row="$row |"
        i=$((i + 1))
    done
    echo "$row"
    return 1
}
