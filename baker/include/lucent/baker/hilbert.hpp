// lucent baker: the 3D Hilbert curve that numbers voxels.
//
// Voxels numbered along a Hilbert curve keep neighbours in space close in
// memory: consecutive numbers are always face-adjacent voxels, and every run of
// 8^m numbers starting at a multiple of 8^m fills one aligned cube of side 2^m.
// A lexicographic (x-major) order jumps a whole row or slab at every row end.
//
//     const int bits = hilbert_bits_for(std::max({nx, ny, nz}));
//     uint64_t h = hilbert_index(x, y, z, bits);      // x, y, z < 2^bits
//     std::array<uint32_t, 3> p = hilbert_point(h, bits);  // == {x, y, z}
//
// The curve is John Skilling's ("Programming the Hilbert curve", AIP Conf.
// Proc. 707, 2004): it starts at (0, 0, 0) and ends at (2^bits - 1, 0, 0);
// within each triple of index bits x is the most significant, z the least.
// It is pure integer math, so the numbering is the same on every platform and
// compiler. Wherever it orders baked data, changing the axis order or the
// curve changes the output bytes (tests/test_hilbert.cpp pins it).
//
// Grids whose sides are not one power of two use the cube of the smallest
// power of two that holds them; their indices are then sparse in [0, 8^bits).
//
// Nothing here throws or allocates. Preconditions are the caller's to keep;
// debug builds assert them, release builds give an unspecified (but
// memory-safe) result when they are broken.
#pragma once

#include <array>
#include <cstdint>

namespace lucent {

// The largest supported bits: 3 * 21 = 63 index bits fit in a uint64_t.
constexpr int hilbert_max_bits = 21;

// Hilbert index of (x, y, z) on the cube of side 2^bits, in [0, 8^bits).
// Requires 1 <= bits <= hilbert_max_bits and x, y, z < 2^bits.
uint64_t hilbert_index(uint32_t x, uint32_t y, uint32_t z, int bits);

// The inverse of hilbert_index: the point {x, y, z} with that index.
// Requires 1 <= bits <= hilbert_max_bits and index < 8^bits.
std::array<uint32_t, 3> hilbert_point(uint64_t index, int bits);

// The bits for a grid of side n: the smallest bits >= 1 with 2^bits >= n, so
// the result can be passed straight to hilbert_index (n = 1 and n = 2 both
// give 1; a single voxel still needs a cube of side 2). n = 0 also gives 1.
// The result goes up to 32 for n > 2^31; anything above hilbert_max_bits
// (n > 2^21) is not a valid bits for hilbert_index, and callers with grids
// that large must check it.
int hilbert_bits_for(uint32_t n);

}  // namespace lucent
