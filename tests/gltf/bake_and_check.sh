#!/bin/sh
# Bakes IN to glTF and checks the output with every independent tool:
# Khronos glTF-Validator, the extension's JSON Schemas (check_extension.py),
# glTF-Transform's inspect, lucent validate; then the --draco bake, decoded
# by npm's draco3d, against the plain one (compare_draco.py).
#
# usage: bake_and_check.sh LUCENT SOURCE_DIR WORK_DIR NAME IN [bake options...]
set -eu
lucent=$1 src=$2 work=$3 name=$4 in=$5
shift 5
mkdir -p "$work"
out="$work/$name.glb"
draco="$work/$name-draco.glb"
rm -f "$out" "$draco"

echo "== lucent bake $in -> $out $*"
"$lucent" bake "$in" -o "$out" "$@"
echo "== glTF-Validator"
node "$src/scripts/validate-gltf.js" "$out"
echo "== extension schemas"
python3 "$src/tests/gltf/check_extension.py" "$out"
echo "== lucent validate"
"$lucent" validate "$out"
echo "== gltf-transform inspect"
sh "$src/scripts/gltf-transform-inspect.sh" "$out" > "$work/$name.inspect.txt"
grep -q "EXT_mesh_thickness_lut" "$work/$name.inspect.txt"

echo "== lucent bake --draco"
"$lucent" bake "$in" -o "$draco" --draco "$@"
node "$src/scripts/validate-gltf.js" "$draco"
python3 "$src/tests/gltf/check_extension.py" "$draco"
"$lucent" validate "$draco"
sh "$src/scripts/gltf-transform-inspect.sh" "$draco" > "$work/$name-draco.inspect.txt"
node "$src/scripts/gltf-draco-ids.js" "$draco" > "$work/$name-draco.ids.json"
python3 "$src/tests/gltf/compare_draco.py" "$out" "$work/$name-draco.ids.json"
echo "== all checks passed"
