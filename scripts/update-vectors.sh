#!/bin/sh
# Regenerates tests/conformance/vectors after a deliberate format change
# (bump the format version in the spec's revision table when readers must care).
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-"$root/build"}
cmake --build "$build" --target make_vectors
rm -rf "$root/tests/conformance/vectors"
mkdir -p "$root/tests/conformance/vectors"
gen="$build/bin/make_vectors"
[ -x "$gen" ] || gen="$build/tests/conformance/make_vectors"
"$gen" "$root/tests/conformance/vectors"
