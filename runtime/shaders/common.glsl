// Shared by every stage: the packed upper triangle, the LUT fetch, the
// cells' representative points and the transmittance rules of
// schemas/EXT_mesh_thickness_lut ("Attenuation").

const uint NO_CELL = 0xFFFFFFFFu;
const int MAX_CHANNELS = 16;

// The packed codes, four channels per texel: channels 4g..4g+3 of entry k
// in the RGBA components of texel (k % W, (k / W) % W) of layer
// g * uLayersPerGroup + k / (W * W); RGBA8UI or RGBA16UI. One fetch reads
// four media.
uniform highp usampler2DArray uLut;
uniform int uLutWidth;
uniform int uLayersPerGroup;
uniform int uChannels;
uniform int uCellCount;               // M: cell IDs are 0..M-1
uniform float uScale[MAX_CHANNELS];   // thickness per code step, mesh units
uniform vec3 uSigma[MAX_CHANNELS];    // per colour, per world unit (may be +inf)
// Cell i's representative point (mesh units) at (i % W, i / W); RGBA32F.
uniform highp sampler2D uCellPoints;
uniform int uPointsWidth;

// k = j (j + 1) / 2 + i for i <= j; fits 32 bits for M <= 65535.
uint packedIndex(uint i, uint j) {
    uint lo = min(i, j), hi = max(i, j);
    return hi * (hi + 1u) / 2u + lo;
}

// The codes of chord (i, j) for channels 4g..4g+3.
uvec4 lutCodes(uint i, uint j, int g) {
    uint k = packedIndex(i, j);
    uint w = uint(uLutWidth);
    return texelFetch(uLut, ivec3(int(k % w), int((k / w) % w), g * uLayersPerGroup + int(k / (w * w))), 0);
}

vec3 cellPoint(uint i) {
    uint w = uint(uPointsWidth);
    return texelFetch(uCellPoints, ivec2(int(i % w), int(i / w)), 0).xyz;
}

// exp(-tau) with tau past 104 giving 0 (float exp underflows there).
vec3 attenuate(vec3 tau) {
    return vec3(tau.x > 104.0 ? 0.0 : exp(-tau.x), tau.y > 104.0 ? 0.0 : exp(-tau.y), tau.z > 104.0 ? 0.0 : exp(-tau.z));
}

// World thickness of chord (entry, cell) per channel, added into d[]
// with weight w: four channels per texture fetch.
void addThickness(uint entry, uint cell, float w, mat3 worldLinear, inout float d[MAX_CHANNELS]) {
    vec3 v = cellPoint(cell) - cellPoint(entry);
    float len = length(v);
    float s = len > 0.0 ? length(worldLinear * v) / len : 1.0;
    for (int g = 0; g * 4 < uChannels; ++g) {
        vec4 codes = vec4(lutCodes(entry, cell, g));
        for (int m = 0; m < 4 && g * 4 + m < uChannels; ++m) d[g * 4 + m] += w * codes[m] * uScale[g * 4 + m] * s;
    }
}

// exp(-sum_k sigma_{k,c} d_k) over the channels, terms with d = 0 adding
// nothing whatever sigma is.
vec3 transmittanceOf(float d[MAX_CHANNELS]) {
    vec3 tau = vec3(0.0);
    for (int k = 0; k < uChannels; ++k)
        if (d[k] > 0.0) tau += uSigma[k] * d[k];
    return attenuate(tau);
}

// T_c = exp(-sum_k sigma_{k,c} d_k), d_k in world units: the chord from
// the entry cell to the shaded cell, scaled by the node's linear part.
vec3 lutTransmittance(uint entry, uint cell, mat3 worldLinear) {
    if (entry >= uint(uCellCount) || cell >= uint(uCellCount)) return vec3(0.0);  // NO_CELL among them
    float d[MAX_CHANNELS];
    for (int k = 0; k < MAX_CHANNELS; ++k) d[k] = 0.0;
    addThickness(entry, cell, 1.0, worldLinear, d);
    return transmittanceOf(d);
}

// The cell of a mesh-space surface point + 1 (0: none), following the
// runtime's cell_of(p) in float: the cell of p's voxel, else the cell whose representative
// point is nearest p among the 26 neighbours (ties: the lowest ID), since a
// surface point can lie in a voxel between cells. A point on a voxel face
// belongs to the voxel above it (the bake's half-open voxels); 2^-12 voxel
// of slack (the runtime's 2^-24 in double) keeps float rounding, about
// 1e-5 voxel, from moving it below.
uniform highp usampler3D uCellGrid;  // R32UI, cell ID + 1 per voxel, 0 where none
uniform vec3 uGridOrigin;
uniform float uVoxelSize;
uniform ivec3 uGridDims;

uint cellAt(ivec3 v) {
    bool inside = all(greaterThanEqual(v, ivec3(0))) && all(lessThan(v, uGridDims));
    return inside ? texelFetch(uCellGrid, v, 0).r : 0u;
}

uint cellOf(vec3 p) {
    ivec3 v = ivec3(floor((p - uGridOrigin) / uVoxelSize + 1.0 / 4096.0));
    uint best = cellAt(v);
    if (best != 0u) return best;
    float bestDistance = 0.0;
    for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                uint c = cellAt(v + ivec3(dx, dy, dz));
                if (c == 0u) continue;
                vec3 d = cellPoint(c - 1u) - p;
                float distance = dot(d, d);
                if (best == 0u || distance < bestDistance || (distance == bestDistance && c < best)) {
                    best = c;
                    bestDistance = distance;
                }
            }
    return best;
}

// The light pass's texel of a light clip position.
ivec2 lightTexel(vec2 clip, int size) {
    return clamp(ivec2(floor((clip * 0.5 + 0.5) * float(size))), ivec2(0), ivec2(size - 1));
}

// lut-fragment's thickness, blended across cells to hide their steps: the
// chord from the entry cell to each of the up to 8 cells among the voxels
// around p (the 2x2x2 block whose centres enclose p), weighted trilinearly
// by p's place between those centres; voxels without a cell drop out and
// the weights of the rest are renormalized. Falls back to fallbackCell
// when no voxel of the block is a cell.
vec3 blendedTransmittance(uint entry, vec3 p, uint fallbackCell, mat3 worldLinear) {
    if (entry >= uint(uCellCount)) return vec3(0.0);
    vec3 u = (p - uGridOrigin) / uVoxelSize - 0.5;
    ivec3 base = ivec3(floor(u));
    vec3 f = u - vec3(base);
    float d[MAX_CHANNELS];
    for (int k = 0; k < MAX_CHANNELS; ++k) d[k] = 0.0;
    float total = 0.0;
    for (int corner = 0; corner < 8; ++corner) {
        ivec3 o = ivec3(corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
        uint c = cellAt(base + o);
        if (c == 0u) continue;
        vec3 w3 = mix(vec3(1.0) - f, f, vec3(o));
        float w = w3.x * w3.y * w3.z;
        if (!(w > 0.0)) continue;
        addThickness(entry, c - 1u, w, worldLinear, d);
        total += w;
    }
    if (!(total > 0.0)) return lutTransmittance(entry, fallbackCell, worldLinear);
    for (int k = 0; k < uChannels; ++k) d[k] /= total;
    return transmittanceOf(d);
}
