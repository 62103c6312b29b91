// Which triangles lie in a face of the convex hull of a set of lattice
// points: the chord engine's hull triangles (chords_exact.cpp). Internal.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace lucent {

// For each triangle (its corners on the integer lattice, |coordinates| below
// 2^30, and its normal (b - a) x (c - a), not zero), whether its plane is a
// face plane of the convex hull of every triangle's corners: sign +1 when
// the normal points out of the hull, -1 when into it, 0 when the plane is
// not one of the hull's (or the corners span no volume), and then which
// of the hull's planes it is (plane, numbered from 0, in no stated order;
// planes: how many the marked triangles lie in). Every corner lies on the
// closed side of a marked triangle's plane that its outward normal (the
// normal times the sign) points away from. Exact: the hull from CGAL's
// exact predicates on the integer points, each face plane compared as the
// normal divided by the gcd of its parts and its offset.
struct HullFaces {
    std::vector<int8_t> sign;
    std::vector<uint32_t> plane;
    uint32_t planes = 0;
};
HullFaces hull_face_triangles(const std::vector<std::array<std::array<int32_t, 3>, 3>>& corners,
                              const std::vector<std::array<int64_t, 3>>& normals);

}  // namespace lucent
