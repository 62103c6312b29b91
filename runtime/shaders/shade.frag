// Shading: the interpolated per-vertex colour, or for lut-fragment the
// table between the light's entry cell at this fragment's light-view texel
// and the cells around this fragment's mesh-space point, blended
// (blendedTransmittance() in common.glsl).
const int METHOD_LUT_FRAGMENT = 2;

uniform int uMethod;
uniform int uLightSize;
uniform highp usampler2D uLightCells;
uniform mat4 uModel;
in vec3 vColor;
in vec3 vMeshPosition;
in vec2 vLightClip;
layout(location = 0) out vec4 oColor;

void main() {
    vec3 color = vColor;
    if (uMethod == METHOD_LUT_FRAGMENT) {
        uint e = texelFetch(uLightCells, lightTexel(vLightClip, uLightSize), 0).r;
        uint c = cellOf(vMeshPosition);
        uint cell = c == 0u ? NO_CELL : c - 1u;
        // An uncovered texel: on the light view's silhouette (see shade.vert).
        uint entry = e == 0u ? cell : e - 1u;
        color = cell == NO_CELL ? vec3(0.0) : blendedTransmittance(entry, vMeshPosition, cell, mat3(uModel));
    }
    oColor = vec4(color, 1.0);
}
