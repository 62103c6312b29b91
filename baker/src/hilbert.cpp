// The 3D Hilbert curve, after Skilling's transpose method (AIP 2004).
//
// Skilling works on the "transpose" of the index: three words t[0..2] whose
// bit b, read t[0] t[1] t[2], is the index's triple of bits for level b. The
// index is those words interleaved, most significant level first. Axes and
// transpose convert into each other in place with a Gray code plus, per level,
// a reflection or an axis swap of the lower bits; both loops below are the
// exact inverse of each other, level by level.
#include "lucent/baker/hilbert.hpp"

#include <cassert>

namespace lucent {
namespace {

constexpr int dims = 3;

// For one level (bit q) of axis i: if the axis has the bit, reflect axis 0's
// lower bits, otherwise swap the lower bits of axes 0 and i. With i = 0 the
// swap is a no-op, which is what the curve needs.
inline void reflect_or_swap(uint32_t t[dims], int i, uint32_t q) {
    const uint32_t low = q - 1;
    if (t[i] & q) {
        t[0] ^= low;
    } else {
        const uint32_t d = (t[0] ^ t[i]) & low;
        t[0] ^= d;
        t[i] ^= d;
    }
}

void axes_to_transpose(uint32_t t[dims], int bits) {
    const uint32_t top = uint32_t(1) << (bits - 1);
    for (uint32_t q = top; q > 1; q >>= 1)
        for (int i = 0; i < dims; ++i) reflect_or_swap(t, i, q);
    // Gray encode.
    for (int i = 1; i < dims; ++i) t[i] ^= t[i - 1];
    uint32_t flip = 0;
    for (uint32_t q = top; q > 1; q >>= 1)
        if (t[dims - 1] & q) flip ^= q - 1;
    for (int i = 0; i < dims; ++i) t[i] ^= flip;
}

void transpose_to_axes(uint32_t t[dims], int bits) {
    // Gray decode.
    const uint32_t flip = t[dims - 1] >> 1;
    for (int i = dims - 1; i > 0; --i) t[i] ^= t[i - 1];
    t[0] ^= flip;
    // Undo the per-level work from the lowest level up, axes in reverse.
    const uint32_t end = uint32_t(1) << bits;  // bits <= 21: no overflow
    for (uint32_t q = 2; q != end; q <<= 1)
        for (int i = dims - 1; i >= 0; --i) reflect_or_swap(t, i, q);
}

}  // namespace

uint64_t hilbert_index(uint32_t x, uint32_t y, uint32_t z, int bits) {
    assert(bits >= 1 && bits <= hilbert_max_bits);
    assert((x >> bits) == 0 && (y >> bits) == 0 && (z >> bits) == 0);
    // Out-of-range input in release builds: keep the shifts defined.
    if (bits < 1 || bits > hilbert_max_bits) return 0;
    const uint32_t mask = (uint32_t(1) << bits) - 1;
    uint32_t t[dims] = {x & mask, y & mask, z & mask};
    axes_to_transpose(t, bits);
    uint64_t index = 0;
    for (int b = bits - 1; b >= 0; --b)
        for (int i = 0; i < dims; ++i) index = (index << 1) | ((t[i] >> b) & 1u);
    return index;
}

std::array<uint32_t, 3> hilbert_point(uint64_t index, int bits) {
    assert(bits >= 1 && bits <= hilbert_max_bits);
    assert((index >> (dims * bits)) == 0);
    if (bits < 1 || bits > hilbert_max_bits) return {0, 0, 0};
    uint32_t t[dims] = {0, 0, 0};
    // Bit 3b + (2 - i) of the index is bit b of t[i].
    for (int b = 0; b < bits; ++b)
        for (int i = 0; i < dims; ++i)
            t[i] |= uint32_t((index >> (dims * b + (dims - 1 - i))) & 1u) << b;
    transpose_to_axes(t, bits);
    return {t[0], t[1], t[2]};
}

int hilbert_bits_for(uint32_t n) {
    int bits = 1;
    // 64-bit so that 2^32 (for n > 2^31) does not overflow.
    while ((uint64_t(1) << bits) < n) ++bits;
    return bits;
}

}  // namespace lucent
