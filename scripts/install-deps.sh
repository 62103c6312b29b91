#!/bin/sh
# Installs what lucent's build, tests and benchmarks need on Debian 12 (bookworm).
# Idempotent: packages already present are left alone, and `apt-get update` runs
# only when something is missing. Run as root, or as a user with sudo.
set -eu

# Build and library dependencies (OpenEXR for `lucent export`), then
# test and benchmark tools: python3 runs the .tlut conformance runner and
# python3-jsonschema a JSON Schema check; libcgal-demo holds the CGAL mesh
# corpus (data.tar.gz) the corpus tests read; zstd and libdeflate are the codec
# benchmark's baselines, Embree the chords benchmark's; EGL, libglvnd's
# OpenGL and Mesa's drivers (llvmpipe) run `lucent render --backend gl`
# without a GPU, and glslang-tools compiles the shaders in the tests.
PACKAGES="
  cmake make g++ pkg-config ca-certificates
  libcgal-dev libcgal-demo libgmp-dev libmpfr-dev libboost-dev libeigen3-dev
  libopenmesh-dev libdraco-dev libtinygltf-dev nlohmann-json3-dev libstb-dev
  libopenvdb-dev libboost-iostreams-dev libtbb-dev libopenexr-dev
  catch2 python3 python3-jsonschema
  libzstd-dev libdeflate-dev libembree-dev
  libegl-dev libopengl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri glslang-tools
"
# With --fuzz, clang and its libFuzzer runtime too, for real fuzzing
# campaigns (-DLUCENT_BUILD_FUZZ=ON; the tests replay the fuzz targets'
# inputs with any compiler and do not need them).
if [ "${1:-}" = "--fuzz" ]; then PACKAGES="$PACKAGES clang libclang-rt-14-dev"; fi
# Node.js runs the pinned tools in tools/node; any install that provides node and npm will do.
command -v node >/dev/null 2>&1 || PACKAGES="$PACKAGES nodejs"
command -v npm >/dev/null 2>&1 || PACKAGES="$PACKAGES npm"

missing=""
for p in $PACKAGES; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    [ -z "$missing" ] || { echo "install-deps: need root to install:$missing" >&2; exit 2; }
  fi
fi

if [ -n "$missing" ]; then
  echo "install-deps: installing:$missing"
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  # shellcheck disable=SC2086
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $missing
else
  echo "install-deps: Debian packages present"
fi

# Node tools (glTF-Validator, glTF-Transform CLI, draco3d), pinned in
# tools/node/package-lock.json.
root=$(cd "$(dirname "$0")/.." && pwd)
tool="$root/tools/node"
stamp="$tool/node_modules/.lucent-stamp"
if [ ! -f "$stamp" ] || ! cmp -s "$tool/package-lock.json" "$stamp"; then
  echo "install-deps: installing Node tools in tools/node (npm ci)"
  (cd "$tool" && npm ci --no-audit --no-fund --loglevel=error)
  cp "$tool/package-lock.json" "$stamp"
else
  echo "install-deps: Node tools present"
fi
