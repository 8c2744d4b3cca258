#!/bin/sh
# Regenerates reference/liggghts-3.8.0/bulk and reference/yade-2023.02a/bulk: the bulk
# metrics per seed of both engines on the CI-scale configurations (fixtures/bulk/ci/).
# Everything is run in a temporary directory; the two bulk/ folders are replaced only
# when every configuration succeeded on every engine it is recorded for.
#   SEEDS=3 SCALE=0.25 scripts/regenerate-bulk-reference.sh
# ONLY="stem …" re-records only those configurations; the other records and their
# manifest lines are kept as they are.
#   ONLY="repose_cylinder_eepa repose_cylinder_hertz" scripts/regenerate-bulk-reference.sh
set -eu
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
SEEDS="${SEEDS:-3}"
SCALE="${SCALE:-0.25}"
ONLY="${ONLY:-}"
cargo build -j1 --release --bin xcheck
X="$CARGO_TARGET_DIR/release/xcheck"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
if [ -n "$ONLY" ]; then
    for label in liggghts-3.8.0 yade-2023.02a; do
        mkdir -p "$TMP/reference/$label"
        [ -d "reference/$label/bulk" ] && cp -r "reference/$label/bulk" "$TMP/reference/$label/bulk"
    done
fi
# configuration : producers (the native run is included for the report only)
# (settle has no apparatus to scale: it always runs at scale 1)
for spec in \
    "fixtures/bulk/ci/compression_hertz.toml:rust,liggghts,yade" \
    "fixtures/bulk/ci/compression_eepa.toml:rust,liggghts" \
    "fixtures/bulk/ci/compression_luding.toml:rust,yade" \
    "fixtures/bulk/ci/compression_hertz_dimer.toml:rust,yade" \
    "fixtures/bulk/ci/settle.toml:rust,liggghts,yade" \
    "fixtures/bulk/ci/repose_cylinder_eepa.toml:rust,liggghts" \
    "fixtures/bulk/ci/repose_cylinder_hertz.toml:rust,liggghts,yade" \
    "fixtures/bulk/ci/repose_funnel_hertz.toml:rust,liggghts,yade" \
    "fixtures/bulk/ci/repose_funnel_eepa.toml:rust,liggghts"; do
    cfg="${spec%%:*}"
    engines="${spec#*:}"
    stem="$(basename "$cfg" .toml)"
    if [ -n "$ONLY" ]; then
        case " $ONLY " in *" $stem "*) ;; *) continue ;; esac
    fi
    scale="$SCALE"
    [ "$stem" = settle ] && scale=1
    # The funnel's outlet is widened to 4 d_max below scale ≈ 0.8; 0.3 keeps a funnel.
    case "$stem" in repose_funnel_*) scale=0.3 ;; esac
    # Exit 1 (a metric differs) is a finding, not a failed regeneration; exit 2 is.
    rc=0
    "$X" compare-bulk "$cfg" --engines "$engines" --seeds "$SEEDS" --scale "$scale" \
        --out "$TMP/runs/$stem" --record "$TMP/reference" || rc=$?
    if [ "$rc" -ge 2 ]; then
        echo "regenerate-bulk-reference: $cfg failed (exit $rc); reference/ left unchanged" >&2
        exit "$rc"
    fi
done
for label in liggghts-3.8.0 yade-2023.02a; do
    rm -rf "reference/$label/bulk"
    mkdir -p "reference/$label"
    mv "$TMP/reference/$label/bulk" "reference/$label/bulk"
done
git status --short reference || true
