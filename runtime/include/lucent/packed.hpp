// lucent runtime: the packed upper-triangle index of the thickness table.
//
// The LUT is symmetric (thickness(i, j) == thickness(j, i)), so only the upper
// triangle i <= j is stored, row after row of j:
//
//     k = j * (j + 1) / 2 + i        for 0 <= i <= j < M
//
// With M up to 65535 the table holds M(M+1)/2 = 2,147,450,880 entries, past
// 2^31, so all index math is 64-bit. The functions accept (i, j) in either
// order and never overflow for i, j < 2^32.
#pragma once

#include <cstdint>

namespace lucent {

// The cell ID that means "no cell": what cell_of() returns for a point away
// from every cell, and the per-vertex ID of surfaces no light reaches.
constexpr uint32_t no_cell = 0xFFFFFFFFu;

// Number of stored entries for M cells: M(M+1)/2.
constexpr uint64_t packed_count(uint64_t cell_count) {
    // One factor of M, M+1 is even; divide it first so the product of two
    // values below 2^32 stays below 2^63.
    return (cell_count % 2 == 0) ? (cell_count / 2) * (cell_count + 1)
                                 : cell_count * ((cell_count + 1) / 2);
}

// Index of the pair (i, j) in the packed table; symmetric in its arguments.
constexpr uint64_t packed_index(uint32_t i, uint32_t j) {
    const uint64_t lo = i < j ? i : j;
    const uint64_t hi = i < j ? j : i;
    return packed_count(hi) + lo;
}

// How the reference shaders (runtime/shaders/common.glsl) read the packed
// table from a 2D array texture: layers of width x width texels, entry k at
// texel (k % width, (k / width) % width) of layer k / (width * width) within
// its group, four channels per texel (RGBA8UI or RGBA16UI), channels
// 4g .. 4g+3 in group g, whose layers follow group g-1's. width is the
// smallest square side holding the table, at most max_width (2048: what
// OpenGL ES 3.0 and WebGL 2 guarantee for a texture side).
//
// At M = 65535 one group is 2048 x 2048 x 512 texels. OpenGL 4.5 guarantees
// 2048 array layers (four groups, sixteen channels); ES 3.0 only 256, so
// large tables need a desktop GL or a device that offers more.
struct PackedTextureLayout {
    uint32_t width = 1;             // texels per side
    uint32_t layers_per_group = 1;  // layers holding one group of four channels
    uint32_t groups = 1;            // ceil(channels / 4)
    uint64_t layers() const { return uint64_t(layers_per_group) * groups; }
};

constexpr PackedTextureLayout packed_texture_layout(uint32_t cell_count, uint32_t channel_count, uint32_t max_width = 2048) {
    const uint64_t count = packed_count(cell_count);
    uint64_t side = 1;  // ceil(sqrt(count)) in integers, at most max_width
    while (side < max_width && side * side < count) ++side;
    PackedTextureLayout layout;
    layout.width = uint32_t(side);
    const uint64_t per_layer = side * side;
    layout.layers_per_group = uint32_t(count == 0 ? 1 : (count + per_layer - 1) / per_layer);
    layout.groups = (channel_count + 3) / 4;
    return layout;
}


}  // namespace lucent
