#!/bin/sh
# Reproduces the paper's Figs. 10 to 12 from the samples (docs/figures.md):
# each scene baked at the paper's resolution (cube-cavity 25, torus 60,
# bottle 56; lucent's defaults otherwise), lit from behind, rendered with
# lambert (the model, lit from the front), lut (per vertex, the paper), lut-fragment, tsm
# (translucent shadow maps) and exact (ground truth), each with its RMSE
# against exact. Writes docs/figures/*.png and the RMSE table between the
# markers of docs/figures.md.
#
# usage: scripts/make-figures.sh [BUILD_DIR]
set -eu
build=${1:-build}
lucent="$build/bin/lucent"
out=docs/figures
work="$build/figures"
mkdir -p "$out" "$work"
table="$work/rmse.md"
printf '| scene | N | lut (per vertex) | lut-fragment | tsm |\n|---|---|---|---|---|\n' > "$table"
for spec in cube-cavity:25 torus:60 bottle:56; do
  name=${spec%%:*} n=${spec##*:}
  "$lucent" bake "samples/$name.glb" -o "$work/$name.glb" --resolution "$n" > /dev/null
  row="| $name | $n |"
  for method in lambert exact lut lut-fragment tsm; do
    backend=gl light=""
    [ "$method" = exact ] && backend=cpu
    # The model is shown lit from the front; every other image from behind.
    [ "$method" = lambert ] && light="--light-dir 0.3,0.6,1"
    # shellcheck disable=SC2086
    line=$("$lucent" render "$work/$name.glb" -o "$out/$name-$method.png" --method "$method" --backend "$backend" \
           --size 320x320 --compare-exact $light)
    echo "$line"
    case $method in lut|lut-fragment|tsm) row="$row $(echo "$line" | sed 's/.*RMSE against exact //') |" ;; esac
  done
  echo "$row" >> "$table"
done
cat "$table"
awk -v table="$table" '
  /<!-- rmse begin -->/ { print; while ((getline line < table) > 0) print line; skip = 1; next }
  /<!-- rmse end -->/ { skip = 0 }
  !skip { print }' docs/figures.md > "$work/figures.md"
mv "$work/figures.md" docs/figures.md
