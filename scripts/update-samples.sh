#!/bin/sh
# Regenerates the committed samples/*.glb from `lucent sample` (deterministic).
set -eu
lucent=${1:-build/bin/lucent}
for name in cube-cavity torus bottle; do
  "$lucent" sample "$name" -o "samples/$name.glb"
done
