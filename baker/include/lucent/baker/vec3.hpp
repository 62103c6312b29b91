// lucent baker: the small vector arithmetic every stage uses on Vec3.
#pragma once

#include "lucent/baker/scene.hpp"

#include <algorithm>
#include <cmath>

namespace lucent {

inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 mul(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double length(const Vec3& a) { return std::sqrt(dot(a, a)); }
inline double distance_squared(const Vec3& a, const Vec3& b) { return dot(sub(a, b), sub(a, b)); }
// The point of segment ab nearest p (a when the segment has no length).
inline Vec3 nearest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 ab = sub(b, a);
    const double len2 = dot(ab, ab);
    if (!(len2 > 0)) return a;
    const double t = std::min(std::max(dot(sub(p, a), ab) / len2, 0.0), 1.0);
    return add(a, mul(ab, t));
}
// Twice the area of triangle (a, b, c).
inline double double_area(const Vec3& a, const Vec3& b, const Vec3& c) { return length(cross(sub(b, a), sub(c, a))); }

}  // namespace lucent
