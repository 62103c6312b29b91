#!/bin/sh
# Reproduces docs/study.md: `lucent study` on the three samples and two CGAL
# corpus meshes (libcgal-demo's data.tar.gz), 16 light directions, the charts
# copied to docs/study/ and the tables printed for the document.
# Slow: over an hour on 2 cores, mostly the N = 96 bakes (the bottle alone
# took 24 minutes).
#
# usage: scripts/make-study.sh [BUILD_DIR]
set -eu
build=${1:-build}
lucent="$build/bin/lucent"
work="$build/study"
mkdir -p "$work" docs/study
tar xzf /usr/share/doc/libcgal-dev/data.tar.gz -C "$work" data/meshes/cactus.off data/meshes/anchor.off
run() {  # NAME INPUT RESOLUTIONS
  "$lucent" study "$2" --out "$work/$1" --resolutions "$3" --lights 16
  cp "$work/$1/error-vs-bytes.png" "docs/study/$1-error-vs-bytes.png"
  cp "$work/$1/error-vs-time.png" "docs/study/$1-error-vs-time.png"
}
run bottle samples/bottle.glb 16,24,32,48,56,64,96
run torus samples/torus.glb 16,24,32,48,60,96
run cube-cavity samples/cube-cavity.glb 16,25,32,48,64
run cactus "$work/data/meshes/cactus.off" 16,24,32,48,64,96,128
run anchor "$work/data/meshes/anchor.off" 16,24,32,48,64,96
python3 scripts/study-table.py cube-cavity="$work/cube-cavity/study.json@25" torus="$work/torus/study.json@60" \
  bottle="$work/bottle/study.json@56" cactus="$work/cactus/study.json@48" anchor="$work/anchor/study.json@48"
python3 scripts/study-table.py --sweep cube-cavity="$work/cube-cavity/study.json" torus="$work/torus/study.json" \
  bottle="$work/bottle/study.json" cactus="$work/cactus/study.json" anchor="$work/anchor/study.json"
