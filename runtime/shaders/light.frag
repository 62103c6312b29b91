// Light pass: the entry cell of each texel (cell ID + 1, 0 for none, by
// cellOf() in common.glsl) and the texel's depth along the light in world
// units (the TSM depth map).
uniform float uLightDepthScale;      // world units per unit of clip z
in vec3 vMeshPosition;
layout(location = 0) out highp uint oCell;
layout(location = 1) out float oDepth;

void main() {
    oCell = cellOf(vMeshPosition);
    oDepth = (gl_FragCoord.z * 2.0) * uLightDepthScale;
}
