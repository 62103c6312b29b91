// Shading. Per vertex (the paper's variant): the light's entry cell from
// the light pass at the vertex's light-view texel, the vertex's own cell
// from its _FEATURE_ID attribute, and the table between them; the colour
// is interpolated. lut-fragment passes the mesh-space and light-view
// positions on to shade.frag, which does the same per fragment.
const int METHOD_LUT = 0;
const int METHOD_TSM = 1;
const int METHOD_LUT_FRAGMENT = 2;
const int METHOD_LAMBERT = 3;

uniform mat4 uCamera;
uniform mat4 uModel;
uniform mat4 uLightMatrix;
uniform vec3 uLightDir;                 // towards the light, unit length
uniform int uMethod;
uniform int uLightSize;
uniform highp usampler2D uLightCells;   // the light pass's cell + 1
uniform highp sampler2D uLightDepth;    // the light pass's depth, world units
uniform float uLightDepthScale;
in vec3 aPosition;
in vec3 aNormal;
in highp uint aCell;                    // NO_CELL for vertices without a cell
out vec3 vColor;
out vec3 vMeshPosition;
out vec2 vLightClip;

void main() {
    vec4 world = uModel * vec4(aPosition, 1.0);
    gl_Position = uCamera * world;
    vec4 lc = uLightMatrix * world;
    vMeshPosition = aPosition;
    vLightClip = lc.xy;
    vColor = vec3(0.0);
    if (uMethod == METHOD_LAMBERT) {
        vec3 n = mat3(uModel) * aNormal;
        float len = length(n);
        vColor = vec3(max(len > 0.0 ? dot(n, uLightDir) / len : 0.0, 0.0));
    } else if (uMethod == METHOD_TSM) {
        // Every medium as one, with channel 0's sigma: cavities count.
        float d = max((lc.z + 1.0) * uLightDepthScale - texelFetch(uLightDepth, lightTexel(lc.xy, uLightSize), 0).r, 0.0);
        vColor = d > 0.0 ? attenuate(uSigma[0] * d) : vec3(1.0);
    } else if (uMethod == METHOD_LUT) {
        // An uncovered texel: the vertex is on the light view's silhouette,
        // lit at grazing incidence, so the light enters at the vertex itself.
        uint e = texelFetch(uLightCells, lightTexel(lc.xy, uLightSize), 0).r;
        vColor = lutTransmittance(e == 0u ? aCell : e - 1u, aCell, mat3(uModel));
    }
}
