#!/bin/sh
# Regenerates reference/liggghts-3.8.0 and reference/yade-2023.02a from every
# fixture case with a counterpart. Runs in a staging directory and moves the
# folders into place only when every case on both engines succeeded
# (dem_xcheck::engine::reference::regenerate; independent of the xcheck CLI).
set -eu
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
cargo run -j1 --release -- reference regenerate --cases fixtures/cases --out reference
git status --short reference || true
