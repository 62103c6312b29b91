// Triangle against axis-aligned box: separating axes, clipping, and a point
// of the overlap. See box_triangle.hpp for the contracts.
#include "lucent/baker/box_triangle.hpp"
#include "lucent/baker/vec3.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>

namespace lucent {
namespace {


bool finite(const Vec3& p) {
    return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

Vec3 clamp_to(const Vec3& p, const Vec3& lo, const Vec3& hi) {
    return {std::min(std::max(p[0], lo[0]), hi[0]), std::min(std::max(p[1], lo[1]), hi[1]),
            std::min(std::max(p[2], lo[2]), hi[2])};
}

// The problem in the box's frame: everything relative to a double near the
// box centre, so a small box far from the origin keeps its precision (the
// translated coordinates of nearby points are exact, by Sterbenz's lemma).
struct Local {
    Vec3 origin{};  // near the box centre
    Vec3 lo{}, hi{};  // box corners
    Vec3 v[3];      // triangle vertices
};

// False for input that overlaps nothing (non-finite, or an inverted box).
bool valid(const Vec3& a, const Vec3& b, const Vec3& c, const Box3& box) {
    if (!finite(a) || !finite(b) || !finite(c) || !finite(box.lo) || !finite(box.hi)) return false;
    return box.lo[0] <= box.hi[0] && box.lo[1] <= box.hi[1] && box.lo[2] <= box.hi[2];
}

Local to_local(const Vec3& a, const Vec3& b, const Vec3& c, const Box3& box) {
    Local l;
    // 0.5 * lo + 0.5 * hi cannot overflow, unlike lo + (hi - lo) / 2. Any
    // origin is correct; one near the centre keeps the coordinates small.
    for (int k = 0; k < 3; ++k) l.origin[k] = 0.5 * box.lo[k] + 0.5 * box.hi[k];
    l.lo = sub(box.lo, l.origin);
    l.hi = sub(box.hi, l.origin);
    l.v[0] = sub(a, l.origin);
    l.v[1] = sub(b, l.origin);
    l.v[2] = sub(c, l.origin);
    return l;
}

// Allowance for rounding in one projection, per unit of sum |n_k * x_k|.
// A projection n . x of a translated point carries the translation's
// rounding (u per coordinate, u = DBL_EPSILON / 2), the three-term dot
// product's (gamma_3, about 3u) and the widening's (u): about 5u. 16u leaves
// a factor of 3. The axis n itself needs no allowance: any direction is a
// valid separating axis, so a rounded cross product is as good as the exact.
constexpr double kSlack = 8 * DBL_EPSILON;

// True when the projections onto n are disjoint even after each is widened
// by its rounding bound, so the exact sets are disjoint too. A zero n (a
// degenerate triangle's normal or edge) never separates.
bool separated_on(const Vec3& n, const Local& l) {
    double tri_lo = std::numeric_limits<double>::infinity();
    double tri_hi = -tri_lo;
    for (const Vec3& v : l.v) {
        const double p = dot(n, v);
        const double e =
            kSlack * (std::fabs(n[0] * v[0]) + std::fabs(n[1] * v[1]) + std::fabs(n[2] * v[2]));
        tri_lo = std::min(tri_lo, p - e);
        tri_hi = std::max(tri_hi, p + e);
    }
    double box_lo = 0, box_hi = 0, size = 0;
    for (int k = 0; k < 3; ++k) {
        const double x = n[k] * l.lo[k];
        const double y = n[k] * l.hi[k];
        box_lo += std::min(x, y);
        box_hi += std::max(x, y);
        size += std::max(std::fabs(x), std::fabs(y));
    }
    const double e = kSlack * size;
    return tri_lo > box_hi + e || tri_hi < box_lo - e;
}

bool overlaps(const Local& l) {
    static const Vec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    // Box axes first: the cheapest, and they reject most cells a triangle's
    // bounds cover.
    for (const Vec3& axis : axes)
        if (separated_on(axis, l)) return false;
    const Vec3 edges[3] = {sub(l.v[1], l.v[0]), sub(l.v[2], l.v[1]), sub(l.v[0], l.v[2])};
    if (separated_on(cross(edges[0], edges[1]), l)) return false;
    // The edge axes separate a triangle whose plane cuts the box but which
    // lies beside it, off one of its edges; for a zero-area triangle they
    // (with the box axes) are the complete set.
    for (const Vec3& axis : axes)
        for (const Vec3& edge : edges)
            if (separated_on(cross(axis, edge), l)) return false;
    return true;
}

// Removes consecutive equal vertices, including last == first.
void drop_repeats(std::vector<Vec3>& poly) {
    poly.erase(std::unique(poly.begin(), poly.end()), poly.end());
    while (poly.size() > 1 && poly.back() == poly.front()) poly.pop_back();
}

// Keeps the part of poly with side * (x_k - bound) <= 0, closed: a vertex on
// the plane stays, and an edge gets a new vertex only where it crosses the
// plane strictly between its ends (so no vertex is emitted twice).
void clip_plane(const std::vector<Vec3>& in, std::vector<Vec3>& out, int k, double bound,
                double side) {
    out.clear();
    const size_t n = in.size();
    for (size_t i = 0; i < n; ++i) {
        const Vec3& p = in[i];
        const Vec3& q = in[(i + 1) % n];
        const double dp = side * (p[k] - bound);
        const double dq = side * (q[k] - bound);
        if (dp <= 0) out.push_back(p);
        if ((dp < 0 && dq > 0) || (dp > 0 && dq < 0)) {
            const double t = dp / (dp - dq);
            Vec3 x = add(p, mul(sub(q, p), t));
            x[k] = bound;  // exactly on the plane, whatever t's rounding
            out.push_back(x);
        }
    }
}

// The clipped polygon in local coordinates, clamped to the local box.
std::vector<Vec3> clip_local(const Local& l) {
    std::vector<Vec3> poly{l.v[0], l.v[1], l.v[2]};
    std::vector<Vec3> scratch;
    poly.reserve(12);
    scratch.reserve(12);
    for (int k = 0; k < 3 && !poly.empty(); ++k) {
        clip_plane(poly, scratch, k, l.hi[k], 1.0);
        clip_plane(scratch, poly, k, l.lo[k], -1.0);
    }
    // Interpolated coordinates may stray an ulp past planes clipped earlier.
    for (Vec3& p : poly) p = clamp_to(p, l.lo, l.hi);
    drop_repeats(poly);
    return poly;
}

// Area centroid of a convex polygon; the vertex average when its area is 0.
// Both are convex combinations of the vertices (fan weights are areas, never
// negative), so the result stays in the polygon up to rounding.
Vec3 centroid(const std::vector<Vec3>& poly) {
    const Vec3& o = poly[0];
    Vec3 sum{0, 0, 0};
    double area = 0;
    for (size_t i = 1; i + 1 < poly.size(); ++i) {
        const Vec3 d1 = sub(poly[i], o);
        const Vec3 d2 = sub(poly[i + 1], o);
        const Vec3 n = cross(d1, d2);
        const double w = std::sqrt(dot(n, n));
        sum = add(sum, mul(add(d1, d2), w));
        area += w;
    }
    if (area > 0) return add(o, mul(sum, 1.0 / (3.0 * area)));
    Vec3 avg{0, 0, 0};
    for (const Vec3& p : poly) avg = add(avg, sub(p, o));
    return add(o, mul(avg, 1.0 / static_cast<double>(poly.size())));
}

// The point of triangle v nearest p: the projection onto its plane when
// that falls inside, else the nearest point of an edge (which also covers
// zero-area triangles, whose plane is undefined).
Vec3 nearest_on_triangle(const Vec3& p, const Vec3 (&v)[3]) {
    Vec3 best = nearest_on_segment(p, v[0], v[1]);
    for (int i = 1; i < 3; ++i) {
        const Vec3 q = nearest_on_segment(p, v[i], v[(i + 1) % 3]);
        if (distance_squared(p, q) < distance_squared(p, best)) best = q;
    }
    const Vec3 n = cross(sub(v[1], v[0]), sub(v[2], v[0]));
    const double nn = dot(n, n);
    if (nn > 0) {
        const Vec3 q = sub(p, mul(n, dot(sub(p, v[0]), n) / nn));
        bool inside = true;
        for (int i = 0; i < 3; ++i)
            inside = inside && dot(cross(sub(v[(i + 1) % 3], v[i]), sub(q, v[i])), n) >= 0;
        if (inside && distance_squared(p, q) < distance_squared(p, best)) best = q;
    }
    return best;
}

// Where segment p0p1 comes nearest segment q0q1 with both closest points
// interior to their segments; false for parallel segments or when an end is
// nearest (those cases are vertex cases, covered elsewhere).
bool interior_nearest(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1, Vec3& out) {
    const Vec3 d1 = sub(p1, p0);
    const Vec3 d2 = sub(q1, q0);
    const Vec3 r = sub(p0, q0);
    const double a = dot(d1, d1), b = dot(d1, d2), e = dot(d2, d2);
    const double c = dot(d1, r), f = dot(d2, r);
    const double denom = a * e - b * b;
    if (!(denom > 0)) return false;
    const double s = (b * f - c * e) / denom;
    const double t = (a * f - b * c) / denom;
    if (s < 0 || s > 1 || t < 0 || t > 1) return false;
    out = add(p0, mul(d1, s));
    return true;
}

// The point of the triangle nearest the box, for a triangle that touches the
// box where clipping rounded the touching point away. The nearest pair of
// two convex polytopes involves a vertex of one or an edge of each, so the
// candidates are: each triangle vertex, the triangle point nearest each box
// corner, and each interior edge-edge nearest pair.
Vec3 nearest_to_box(const Local& l) {
    Vec3 best = l.v[0];
    double best_d = std::numeric_limits<double>::infinity();
    auto consider = [&](const Vec3& p) {
        const double d = distance_squared(p, clamp_to(p, l.lo, l.hi));
        if (d < best_d) {
            best_d = d;
            best = p;
        }
    };
    for (const Vec3& v : l.v) consider(v);
    Vec3 corners[8];
    for (int i = 0; i < 8; ++i)
        corners[i] = {(i & 1) ? l.hi[0] : l.lo[0], (i & 2) ? l.hi[1] : l.lo[1],
                      (i & 4) ? l.hi[2] : l.lo[2]};
    for (const Vec3& q : corners) consider(nearest_on_triangle(q, l.v));
    for (int i = 0; i < 8; ++i)
        for (int k = 0; k < 3; ++k) {
            const int j = i | (1 << k);  // box edges along axis k, each once
            if (j == i) continue;
            for (int e = 0; e < 3; ++e) {
                Vec3 p;
                if (interior_nearest(l.v[e], l.v[(e + 1) % 3], corners[i], corners[j], p))
                    consider(p);
            }
        }
    return best;
}

}  // namespace

bool triangle_overlaps_box(const Vec3& a, const Vec3& b, const Vec3& c, const Box3& box) {
    if (!valid(a, b, c, box)) return false;
    return overlaps(to_local(a, b, c, box));
}

std::vector<Vec3> clip_triangle_to_box(const Vec3& a, const Vec3& b, const Vec3& c, const Box3& box) {
    if (!valid(a, b, c, box)) return {};
    const Local l = to_local(a, b, c, box);
    if (!overlaps(l)) return {};
    std::vector<Vec3> poly = clip_local(l);
    for (Vec3& p : poly) p = clamp_to(add(p, l.origin), box.lo, box.hi);
    drop_repeats(poly);
    return poly;
}

bool point_of_triangle_in_box(const Vec3& a, const Vec3& b, const Vec3& c, const Box3& box,
                              Vec3& out) {
    if (!valid(a, b, c, box)) return false;
    const Local l = to_local(a, b, c, box);
    if (!overlaps(l)) return false;
    const std::vector<Vec3> poly = clip_local(l);
    const Vec3 p = poly.empty() ? nearest_to_box(l) : centroid(poly);
    out = clamp_to(add(p, l.origin), box.lo, box.hi);
    return true;
}

}  // namespace lucent
