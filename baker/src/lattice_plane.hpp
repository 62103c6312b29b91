// An oriented plane of the chord engine's integer lattice, exactly: what
// the flat faces (chords_exact.cpp) and the hull faces (hull_faces.cpp)
// compare planes by. Internal.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <numeric>
#include <tuple>

namespace lucent {

// The normal divided by the gcd of its parts, and the offset n . a of a
// point on the plane. Equal values are the same oriented plane; the order
// is lexicographic (normal, then offset).
struct LatticePlane {
    int64_t n[3];
    __int128 offset;
    bool operator<(const LatticePlane& o) const {
        return std::tie(n[0], n[1], n[2], offset) < std::tie(o.n[0], o.n[1], o.n[2], o.offset);
    }
    bool operator==(const LatticePlane& o) const {
        return n[0] == o.n[0] && n[1] == o.n[1] && n[2] == o.n[2] && offset == o.offset;
    }
};

// The plane through lattice point a with normal n (not zero; |n| parts
// below 2^62, |a| below 2^31), its normal turned by sign (+1 or -1).
inline LatticePlane lattice_plane(const int64_t n[3], const int64_t a[3], int sign = 1) {
    const int64_t g = std::gcd(std::gcd(std::llabs(n[0]), std::llabs(n[1])), std::llabs(n[2]));
    LatticePlane p{};
    for (size_t i = 0; i < 3; ++i) p.n[i] = sign * (n[i] / g);
    p.offset = __int128(p.n[0]) * a[0] + __int128(p.n[1]) * a[1] + __int128(p.n[2]) * a[2];
    return p;
}

}  // namespace lucent
