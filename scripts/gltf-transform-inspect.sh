#!/bin/sh
# Runs the pinned glTF-Transform CLI (tools/node) as `gltf-transform inspect FILE`;
# the exit status is gltf-transform's.
#
# usage: scripts/gltf-transform-inspect.sh FILE
set -eu

if [ "$#" -ne 1 ]; then
  echo "usage: gltf-transform-inspect.sh FILE" >&2
  exit 2
fi

root=$(cd "$(dirname "$0")/.." && pwd)
bin="$root/tools/node/node_modules/.bin/gltf-transform"
if [ ! -x "$bin" ]; then
  echo "gltf-transform-inspect: gltf-transform is not installed ($bin); run scripts/install-deps.sh" >&2
  exit 2
fi

exec "$bin" inspect "$1"
