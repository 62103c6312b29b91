#!/bin/sh
# `make demo`: runs the pipeline stages that exist on a bundled sample:
# load and check, the grid and its cells, then the bake to a .glb with the
# exact thickness table embedded (EXT_mesh_thickness_lut) and its bake
# report, validated and inspected with the runtime's reader, and a small
# table as a .tlut exported as an OpenEXR image.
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
"$lucent" bake samples/bottle.glb -o "$out/bottle-baked.glb" --resolution 56 -r "$out/bottle-report.json"
"$lucent" validate "$out/bottle-baked.glb"
"$lucent" inspect "$out/bottle-baked.glb"
"$lucent" bake samples/bottle.glb -o "$out/bottle-24.tlut" --resolution 24
"$lucent" export "$out/bottle-24.tlut" --lut-exr "$out/bottle-24.exr"
echo
echo "demo: output in $out/:"
echo "  bottle.glb         the bottle sample, regenerated"
echo "  bottle-check.json  what a bake sees in it (lucent check --json)"
echo "  bottle-cells.json  its grid and exterior-visible cells at N = 56 (lucent cells --json)"
echo "  bottle-cells.vdb   inside grids per medium and the cell-ID grid, for any OpenVDB viewer"
echo "  bottle-baked.glb   THE BAKED ASSET: the bottle with its exact thickness table at N = 56 (glass and"
echo "                     liquid channels) and per-vertex cell IDs (schemas/EXT_mesh_thickness_lut)"
echo "  bottle-report.json the bake's report: grid, cells, stage times and peak RSS, bytes, accuracy"
echo "  bottle-24.tlut     the table at N = 24 alone (format/SPEC.md)"
echo "  bottle-24.exr      the table at N = 24 as an M x M float32 image in mesh units (lucent export)"
