#!/bin/sh
# `make demo`: runs the pipeline stages that exist on a bundled sample.
# Today: load and check, then the grid and its cells (the bake of the
# thickness table lands with issue #5).
set -eu
build=${1:-build}
lucent="$build/bin/lucent"
out="$build/demo"
mkdir -p "$out"
"$lucent" sample bottle -o "$out/bottle.glb"
"$lucent" check samples/bottle.glb
"$lucent" check samples/bottle.glb --json > "$out/bottle-check.json"
"$lucent" cells samples/bottle.glb --resolution 56 --vdb "$out/bottle-cells.vdb"
"$lucent" cells samples/bottle.glb --resolution 56 --json > "$out/bottle-cells.json"
echo
echo "demo: output in $out/:"
echo "  bottle.glb         the bottle sample, regenerated"
echo "  bottle-check.json  what a bake sees in it (lucent check --json)"
echo "  bottle-cells.json  its grid and exterior-visible cells at N = 56 (lucent cells --json)"
echo "  bottle-cells.vdb   inside grids per medium and the cell-ID grid, for any OpenVDB viewer"
