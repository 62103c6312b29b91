#!/bin/sh
# Compiles every reference shader stage (runtime/shaders) as GLSL 4.50 core
# and as GLSL ES 3.00 (WebGL2) with glslangValidator: the preamble, then
# common.glsl, then the stage, as baker/src/render_gl.cpp assembles them.
#
# usage: compile.sh SHADER_DIR WORK_DIR
set -eu
src=$1 work=$2
mkdir -p "$work"
command -v glslangValidator >/dev/null 2>&1 || { echo "glslangValidator not found; run scripts/install-deps.sh" >&2; exit 2; }
status=0
for version in 450 300es; do
  for stage in light.vert light.frag shade.vert shade.frag; do
    out="$work/$version-$stage"
    if [ "$version" = 450 ]; then
      printf '#version 450 core\n' > "$out"
    else
      printf '#version 300 es\nprecision highp float;\nprecision highp int;\nprecision highp usampler2D;\nprecision highp usampler2DArray;\nprecision highp usampler3D;\nprecision highp sampler2D;\n' > "$out"
    fi
    cat "$src/common.glsl" "$src/$stage" >> "$out"
    # glslangValidator picks the stage from the file's extension.
    if glslangValidator "$out" > "$out.log" 2>&1; then
      echo "ok   $version $stage"
    else
      echo "FAIL $version $stage"; cat "$out.log"; status=1
    fi
  done
done
exit $status
