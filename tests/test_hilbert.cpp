// The 3D Hilbert curve: bijection, inverse, adjacency and locality checked over
// whole small cubes; the largest cube on its extreme coordinates.
#include <catch2/catch.hpp>

#include "lucent/baker/hilbert.hpp"

#include <vector>

using namespace lucent;

namespace {

uint32_t manhattan(const std::array<uint32_t, 3>& a, const std::array<uint32_t, 3>& b) {
    uint32_t d = 0;
    for (size_t i = 0; i < 3; ++i) d += a[i] > b[i] ? a[i] - b[i] : b[i] - a[i];
    return d;
}

}  // namespace

TEST_CASE("hilbert_index is a bijection onto 0 .. 8^bits - 1 and hilbert_point inverts it", "[hilbert]") {
    for (int bits = 1; bits <= 5; ++bits) {
        CAPTURE(bits);
        const uint32_t side = 1u << bits;
        const uint64_t count = uint64_t(1) << (3 * bits);
        std::vector<bool> seen(count, false);
        uint64_t hits = 0;
        for (uint32_t x = 0; x < side; ++x)
            for (uint32_t y = 0; y < side; ++y)
                for (uint32_t z = 0; z < side; ++z) {
                    const uint64_t h = hilbert_index(x, y, z, bits);
                    REQUIRE(h < count);
                    REQUIRE_FALSE(seen[h]);
                    seen[h] = true;
                    ++hits;
                    const std::array<uint32_t, 3> p = hilbert_point(h, bits);
                    REQUIRE(p == std::array<uint32_t, 3>{x, y, z});
                }
        REQUIRE(hits == count);
        // And the other way round: index -> point -> index.
        for (uint64_t h = 0; h < count; ++h) {
            const std::array<uint32_t, 3> p = hilbert_point(h, bits);
            REQUIRE(hilbert_index(p[0], p[1], p[2], bits) == h);
        }
    }
}

TEST_CASE("hilbert curve starts at the origin and steps to a face neighbour", "[hilbert]") {
    for (int bits = 1; bits <= 5; ++bits) {
        CAPTURE(bits);
        REQUIRE(hilbert_point(0, bits) == std::array<uint32_t, 3>{0, 0, 0});
        REQUIRE(hilbert_index(0, 0, 0, bits) == 0);
        const uint64_t count = uint64_t(1) << (3 * bits);
        std::array<uint32_t, 3> prev = hilbert_point(0, bits);
        for (uint64_t h = 1; h < count; ++h) {
            const std::array<uint32_t, 3> p = hilbert_point(h, bits);
            CAPTURE(h);
            REQUIRE(manhattan(prev, p) == 1);
            prev = p;
        }
    }
}

TEST_CASE("hilbert runs of 8^m aligned indices fill aligned cubes of side 2^m", "[hilbert]") {
    // The property that makes the curve cache-friendly beyond single steps.
    const int bits = 5;
    const uint64_t count = uint64_t(1) << (3 * bits);
    for (int m = 1; m < bits; ++m) {
        CAPTURE(m);
        const uint64_t run = uint64_t(1) << (3 * m);
        for (uint64_t start = 0; start < count; start += run) {
            const std::array<uint32_t, 3> first = hilbert_point(start, bits);
            for (uint64_t h = start; h < start + run; ++h) {
                const std::array<uint32_t, 3> p = hilbert_point(h, bits);
                for (size_t i = 0; i < 3; ++i) REQUIRE((p[i] >> m) == (first[i] >> m));
            }
        }
    }
}

TEST_CASE("hilbert order is more local than lexicographic order", "[hilbert]") {
    for (int bits = 1; bits <= 5; ++bits) {
        CAPTURE(bits);
        const uint32_t side = 1u << bits;
        const uint64_t count = uint64_t(1) << (3 * bits);
        uint64_t hilbert_total = 0;
        std::array<uint32_t, 3> prev = hilbert_point(0, bits);
        for (uint64_t h = 1; h < count; ++h) {
            const std::array<uint32_t, 3> p = hilbert_point(h, bits);
            hilbert_total += manhattan(prev, p);
            prev = p;
        }
        // x-major: z fastest, then y, then x.
        uint64_t lex_total = 0;
        prev = {0, 0, 0};
        for (uint64_t i = 1; i < count; ++i) {
            const std::array<uint32_t, 3> p = {uint32_t(i / (side * side)), uint32_t(i / side % side),
                                               uint32_t(i % side)};
            lex_total += manhattan(prev, p);
            prev = p;
        }
        // Average step exactly 1 means every step is 1 (steps are >= 1).
        REQUIRE(hilbert_total == count - 1);
        REQUIRE(lex_total > hilbert_total);
    }
}

TEST_CASE("hilbert numbering is pinned", "[hilbert]") {
    // The numbering is part of the baked output: a change to the axis order or
    // the curve must show up here, not silently in files.
    const std::array<std::array<uint32_t, 3>, 8> corners = {{
        {0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1}, {1, 0, 0},
    }};
    for (uint64_t h = 0; h < 8; ++h) {
        CAPTURE(h);
        REQUIRE(hilbert_point(h, 1) == corners[h]);
    }
    for (int bits = 1; bits <= 5; ++bits) {
        CAPTURE(bits);
        const uint64_t last = (uint64_t(1) << (3 * bits)) - 1;
        REQUIRE(hilbert_point(last, bits) == std::array<uint32_t, 3>{(1u << bits) - 1, 0, 0});
    }
    REQUIRE(hilbert_index(1, 2, 3, 2) == 22);
    REQUIRE(hilbert_index(5, 17, 30, 5) == 8844);
}

TEST_CASE("hilbert bits 21 round-trips extreme coordinates", "[hilbert]") {
    const int bits = hilbert_max_bits;
    const uint32_t top = (1u << bits) - 1;
    const uint64_t last = (uint64_t(1) << (3 * bits)) - 1;
    for (uint32_t x : {0u, 1u, top - 1, top})
        for (uint32_t y : {0u, 1u, top - 1, top})
            for (uint32_t z : {0u, 1u, top - 1, top}) {
                CAPTURE(x, y, z);
                const uint64_t h = hilbert_index(x, y, z, bits);
                REQUIRE(h <= last);
                REQUIRE(hilbert_point(h, bits) == std::array<uint32_t, 3>{x, y, z});
            }
    for (uint64_t h : {uint64_t(0), uint64_t(1), last - 1, last, last / 2, last / 2 + 1}) {
        CAPTURE(h);
        const std::array<uint32_t, 3> p = hilbert_point(h, bits);
        for (uint32_t c : p) REQUIRE(c <= top);
        REQUIRE(hilbert_index(p[0], p[1], p[2], bits) == h);
    }
    REQUIRE(manhattan(hilbert_point(last - 1, bits), hilbert_point(last, bits)) == 1);
    // Deterministic pseudo-random points all over the cube (a fixed LCG, not rand()).
    uint64_t s = 0x9e3779b97f4a7c15ull;
    for (int k = 0; k < 10000; ++k) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        const uint32_t x = uint32_t(s >> 43), y = uint32_t(s >> 22) & top, z = uint32_t(s) & top;
        const uint64_t h = hilbert_index(x, y, z, bits);
        REQUIRE(hilbert_point(h, bits) == std::array<uint32_t, 3>{x, y, z});
    }
}

TEST_CASE("hilbert_bits_for gives the smallest usable cube", "[hilbert]") {
    REQUIRE(hilbert_bits_for(0) == 1);
    REQUIRE(hilbert_bits_for(1) == 1);
    REQUIRE(hilbert_bits_for(2) == 1);
    REQUIRE(hilbert_bits_for(3) == 2);
    REQUIRE(hilbert_bits_for(4) == 2);
    REQUIRE(hilbert_bits_for(5) == 3);
    REQUIRE(hilbert_bits_for(255) == 8);
    REQUIRE(hilbert_bits_for(256) == 8);
    REQUIRE(hilbert_bits_for(257) == 9);
    REQUIRE(hilbert_bits_for(1u << 21) == 21);
    REQUIRE(hilbert_bits_for((1u << 21) + 1) == 22);
    REQUIRE(hilbert_bits_for(0xffffffffu) == 32);
}
