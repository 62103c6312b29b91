#!/bin/sh
# `make demo`: runs the pipeline stages that exist on a bundled sample.
# Today that is loading and checking (the bake lands with issue #5).
set -eu
build=${1:-build}
lucent="$build/bin/lucent"
out="$build/demo"
mkdir -p "$out"
"$lucent" sample bottle -o "$out/bottle.glb"
"$lucent" check samples/bottle.glb
"$lucent" check samples/bottle.glb --json > "$out/bottle-check.json"
echo
echo "demo: the bottle sample was regenerated to $out/bottle.glb and checked;"
echo "demo: its check report (JSON) is $out/bottle-check.json"
