// Triangle against box: known cases (touching counts, a 2^-30 gap does not),
// agreement with an independent brute-force reference on random cases, scale
// and position invariance, and the clipped polygon's and the chosen point's
// contracts.
#include <catch2/catch.hpp>

#include "lucent/baker/box_triangle.hpp"
#include "lucent/baker/vec3.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace lucent;

namespace {

double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

const Box3 kUnit{{0, 0, 0}, {1, 1, 1}};
const double kHair = std::ldexp(1.0, -30);  // a gap far above rounding, far below any cell

struct Case {
    const char* name;
    Vec3 a, b, c;
    bool overlap;
    bool clear;  // missing or overlapping by a wide margin (not a touch or a hair)
    Box3 box = kUnit;
};

// Against the unit box unless a case says otherwise.
std::vector<Case> known_cases() {
    const double h = kHair;
    return {
        {"fully inside", {0.25, 0.25, 0.25}, {0.75, 0.25, 0.375}, {0.5, 0.75, 0.625}, true, true},
        {"box inside a large triangle", {-8, -8, 0.5}, {8, -8, 0.5}, {0, 8, 0.5}, true, true},
        {"crossing, no vertex inside", {-1, 0.5, 0.5}, {2, 0.375, 0.5}, {0.5, 0.5, 3}, true, true},
        // The plane z = 0.5 cuts the box and the bounds overlap on every
        // axis; only the edge axis z x (b - a) = (1, 1, 0) direction separates.
        {"plane cuts the box, triangle beside an edge", {1.75, 0.375, 0.5}, {0.375, 1.75, 0.5},
         {2, 2, 0.5}, false, true},
        {"tilted plane cuts the box, triangle beside an edge", {1.75, 0.375, 0.25},
         {0.375, 1.75, 0.75}, {2, 2, 0.5}, false, true},
        {"in a face plane, overlapping the face", {1, 0.25, 0.25}, {1, 0.75, 0.25}, {1, 0.5, 0.875},
         true, false},
        {"in a face plane, beside the face", {1, 1.25, 0.25}, {1, 1.75, 0.25}, {1, 1.5, 0.875}, false,
         true},
        {"one vertex on a face", {1, 0.5, 0.5}, {2, 0, 0}, {2, 1, 1}, true, false},
        {"one vertex a hair off a face", {1 + h, 0.5, 0.5}, {2, 0, 0}, {2, 1, 1}, false, false},
        {"edge along a box edge", {1, 1, 0.25}, {1, 1, 0.75}, {2, 2, 0.5}, true, false},
        {"edge crossing a box edge", {0.5, 1.5, 0.5}, {1.5, 0.5, 0.5}, {2, 2, 0.5}, true, false},
        {"edge a hair past a box edge", {0.5, 1.5 + h, 0.5}, {1.5 + h, 0.5, 0.5}, {2, 2, 0.5}, false,
         false},
        {"vertex on a corner", {1, 1, 1}, {2, 1.5, 1.25}, {1.5, 2, 1.375}, true, false},
        // x + y + z = 3 through the corner (1, 1, 1), which is the centroid.
        {"corner touching the interior", {1.5, 1.5, 0}, {0, 1.5, 1.5}, {1.5, 0, 1.5}, true, false},
        {"corner a hair short of the interior", {1.5 + h, 1.5, 0}, {h, 1.5, 1.5}, {1.5 + h, 0, 1.5}, false,
         false},
        {"segment crossing the box", {-1, 0.5, 0.5}, {2, 0.5, 0.5}, {-1, 0.5, 0.5}, true, true},
        {"collinear triangle crossing the box", {-1, 0.25, 0.5}, {0.5, 0.5, 0.5}, {2, 0.75, 0.5}, true,
         true},
        {"segment beside the box", {-1, 1.5, 0.5}, {2, 1.5, 0.5}, {2, 1.5, 0.5}, false, true},
        {"segment beside a box edge", {1.75, 0.375, 0.5}, {0.375, 1.75, 0.5}, {1.75, 0.375, 0.5},
         false, true},
        {"segment touching a box edge", {0.5, 1.5, 0.5}, {1.5, 0.5, 0.5}, {1.5, 0.5, 0.5}, true, false},
        // Skew to every axis, through the corner (1, 1, 1) and outside elsewhere.
        {"skew segment through a corner", {1.5, 0.5, 1.25}, {0.5, 1.5, 0.75}, {0.5, 1.5, 0.75}, true,
         false},
        {"skew segment a hair past a corner", {1.5 + h, 0.5, 1.25}, {0.5 + h, 1.5, 0.75},
         {0.5 + h, 1.5, 0.75}, false, false},
        {"point inside", {0.5, 0.5, 0.5}, {0.5, 0.5, 0.5}, {0.5, 0.5, 0.5}, true, true},
        {"point on a corner", {1, 1, 1}, {1, 1, 1}, {1, 1, 1}, true, false},
        {"point a hair off a corner", {1, 1, 1 + h}, {1, 1, 1 + h}, {1, 1, 1 + h}, false, false},
        {"far away", {1e6, 1e6, 1e6}, {1e6 + 1, 1e6, 1e6}, {1e6, 1e6 + 1, 1e6}, false, true},
        {"huge, beside the box", {-1e6, -1e6, 2}, {1e6, -1e6, 2}, {0, 1e6, 2}, false, true},
        {"huge, through the box", {-1e6, -1e6, 0.5}, {1e6, -1e6, 0.5}, {0, 1e6, 0.5}, true, true},
        {"flat box, crossing it", {-1, 0.5, 0}, {2, 0.5, 0}, {0.5, 0.5, 1}, true, false,
         Box3{{0, 0, 0.5}, {1, 1, 0.5}}},
        {"flat box, beside it", {-1, 0.5, 0.75}, {2, 0.5, 0.75}, {0.5, 0.5, 1}, false, true,
         Box3{{0, 0, 0.5}, {1, 1, 0.5}}},
    };
}

bool degenerate(const Vec3& a, const Vec3& b, const Vec3& c) {
    return norm(cross(sub(b, a), sub(c, a))) == 0;
}

// Whether p is within tol of the closed triangle. Measured in long double,
// and with the measure's own error added: the normal of a sliver comes out
// tilted by about eps |e1| |e2| / |n|, which would put a point of the
// triangle 1e-13 off it at double precision. Points near an edge are
// measured against the edge, which has no such error.
using LVec3 = std::array<long double, 3>;

LVec3 lsub(const Vec3& a, const Vec3& b) {
    return {static_cast<long double>(a[0]) - b[0], static_cast<long double>(a[1]) - b[1],
            static_cast<long double>(a[2]) - b[2]};
}
LVec3 lcross(const LVec3& a, const LVec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
long double ldot(const LVec3& a, const LVec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
long double llength(const LVec3& a) { return std::sqrt(ldot(a, a)); }

long double distance_to_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
    const LVec3 ab = lsub(b, a), ap = lsub(p, a);
    const long double len2 = ldot(ab, ab);
    const long double t = len2 > 0 ? std::min(std::max(ldot(ap, ab) / len2, 0.0L), 1.0L) : 0.0L;
    return llength({ap[0] - t * ab[0], ap[1] - t * ab[1], ap[2] - t * ab[2]});
}

// Barycentrics from cross products with the triangle normal (better
// conditioned for slivers than the Gram matrix). False for zero area.
bool barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3& bary) {
    const LVec3 n = lcross(lsub(b, a), lsub(c, a));
    const long double nn = ldot(n, n);
    if (!(nn > 0)) return false;
    bary = {static_cast<double>(ldot(lcross(lsub(c, b), lsub(p, b)), n) / nn),
            static_cast<double>(ldot(lcross(lsub(a, c), lsub(p, c)), n) / nn),
            static_cast<double>(ldot(lcross(lsub(b, a), lsub(p, a)), n) / nn)};
    return true;
}

bool on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, double tol) {
    const long double edge = std::min({distance_to_segment(p, a, b), distance_to_segment(p, b, c),
                                       distance_to_segment(p, c, a)});
    if (edge <= tol) return true;
    Vec3 bary;
    if (!barycentric(p, a, b, c, bary) || bary[0] < 0 || bary[1] < 0 || bary[2] < 0) return false;
    const LVec3 e1 = lsub(b, a), e2 = lsub(c, a), n = lcross(e1, e2);
    const long double tilt = 8 * LDBL_EPSILON * llength(e1) * llength(e2) / llength(n);
    const long double off = std::fabs(ldot(lsub(p, a), n)) / llength(n);
    return off <= tol + tilt * llength(lsub(p, a));
}

bool in_box(const Vec3& p, const Box3& box) {
    for (int k = 0; k < 3; ++k)
        if (!(box.lo[k] <= p[k] && p[k] <= box.hi[k])) return false;
    return true;
}

double polygon_area(const std::vector<Vec3>& poly) {
    double area = 0;
    for (size_t i = 1; i + 1 < poly.size(); ++i)
        area += 0.5 * norm(cross(sub(poly[i], poly[0]), sub(poly[i + 1], poly[0])));
    return area;
}

// Independent reference. The triangle is {a + u (b - a) + v (c - a)} over
// u, v >= 0, u + v <= 1, so it meets the box when some (u, v) satisfies 9
// linear constraints. A non-empty feasible set is a bounded convex polygon
// of the (u, v) plane, so it has a vertex where two independent constraint
// lines cross: trying every crossing decides. Constraints that do not depend
// on (u, v) (a zero-area triangle, or one in a box face plane) are constants,
// true everywhere or nowhere.
bool reference_overlap(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& lo,
                       const Vec3& hi) {
    struct Line {
        double gu, gv, g0;  // gu u + gv v + g0 >= 0
    };
    const Vec3 e1 = sub(b, a), e2 = sub(c, a);
    std::vector<Line> g = {{1, 0, 0}, {0, 1, 0}, {-1, -1, 1}};
    for (int k = 0; k < 3; ++k) {
        g.push_back({e1[k], e2[k], a[k] - lo[k]});
        g.push_back({-e1[k], -e2[k], hi[k] - a[k]});
    }
    auto feasible = [&](double u, double v) {
        for (const Line& l : g)
            if (l.gu * u + l.gv * v + l.g0 < -1e-10) return false;
        return true;
    };
    for (size_t i = 0; i < g.size(); ++i)
        for (size_t j = i + 1; j < g.size(); ++j) {
            const double det = g[i].gu * g[j].gv - g[i].gv * g[j].gu;
            const double scale = std::hypot(g[i].gu, g[i].gv) * std::hypot(g[j].gu, g[j].gv);
            if (!(std::fabs(det) > 1e-12 * scale)) continue;
            const double u = (-g[i].g0 * g[j].gv + g[j].g0 * g[i].gv) / det;
            const double v = (-g[i].gu * g[j].g0 + g[j].gu * g[i].g0) / det;
            if (feasible(u, v)) return true;
        }
    return false;
}

// The reference's answer when it is the same for the box grown and shrunk
// by delta on the axes in mask: 1 overlap, 0 miss, -1 too close to call.
int clear_reference(const Vec3& a, const Vec3& b, const Vec3& c, const Box3& box, double delta,
                    unsigned mask = 7) {
    Vec3 glo = box.lo, ghi = box.hi, slo = box.lo, shi = box.hi;
    for (int k = 0; k < 3; ++k)
        if (mask & (1u << k)) {
            glo[k] -= delta;
            ghi[k] += delta;
            slo[k] += delta;
            shi[k] -= delta;
        }
    const bool grown = reference_overlap(a, b, c, glo, ghi);
    const bool shrunk = reference_overlap(a, b, c, slo, shi);
    if (grown != shrunk) return -1;
    return grown ? 1 : 0;
}

struct Random {
    Vec3 a, b, c;
    Box3 box;
    unsigned mask = 7;          // axes the reference may perturb
    bool must_overlap = false;  // a vertex on a box corner: touching at least
};

// Boxes around the origin, triangles of many shapes near and across them:
// general, small, large, collinear, repeated vertices, points, slivers, in a
// face plane, and with a vertex on a corner.
std::vector<Random> random_cases(size_t count) {
    std::mt19937_64 rng(0x6c7563656e74ull);  // "lucent"
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    auto point = [&](const Vec3& centre, double r) {
        return Vec3{centre[0] + r * unit(rng), centre[1] + r * unit(rng), centre[2] + r * unit(rng)};
    };
    std::vector<Random> out;
    for (size_t i = 0; i < count; ++i) {
        Random r;
        const Vec3 centre = point({0, 0, 0}, 1.0);
        Vec3 half;
        for (double& x : half) x = 0.05 + 0.55 * (0.5 + 0.5 * unit(rng));
        r.box = {sub(centre, half), add(centre, half)};
        const double size = std::max({half[0], half[1], half[2]});
        switch (i % 9) {
        case 0:
            r.a = point(centre, 2.5 * size);
            r.b = point(centre, 2.5 * size);
            r.c = point(centre, 2.5 * size);
            break;
        case 1: {
            const Vec3 near = point(centre, 1.2 * size);
            r.a = point(near, 0.2 * size);
            r.b = point(near, 0.2 * size);
            r.c = point(near, 0.2 * size);
            break;
        }
        case 2:
            r.a = point(centre, 10.0);
            r.b = point(centre, 10.0);
            r.c = point(centre, 10.0);
            break;
        case 3:
            r.a = point(centre, 2.0 * size);
            r.b = point(centre, 2.0 * size);
            r.c = add(r.a, mul(sub(r.b, r.a), 0.5 + 0.5 * unit(rng)));
            break;
        case 4:
            r.a = point(centre, 2.0 * size);
            r.b = r.a;
            r.c = (i % 2) ? point(centre, 2.0 * size) : r.a;
            break;
        case 5:
            r.a = point(centre, 2.0 * size);
            r.b = point(centre, 2.0 * size);
            r.c = add(add(r.a, mul(sub(r.b, r.a), 0.5 + 0.5 * unit(rng))), point({0, 0, 0}, 1e-6));
            break;
        case 6: {
            // In the plane of a face: exact coordinate equality, so touching.
            const int k = static_cast<int>(rng() % 3);
            const double plane = (rng() % 2) ? r.box.hi[k] : r.box.lo[k];
            r.a = point(centre, 2.0 * size);
            r.b = point(centre, 2.0 * size);
            r.c = point(centre, 2.0 * size);
            r.a[k] = r.b[k] = r.c[k] = plane;
            r.mask = 7u & ~(1u << k);
            break;
        }
        case 7: {
            const unsigned corner = static_cast<unsigned>(rng() % 8);
            for (int k = 0; k < 3; ++k) r.a[k] = (corner & (1u << k)) ? r.box.hi[k] : r.box.lo[k];
            r.b = point(centre, 3.0 * size);
            r.c = point(centre, 3.0 * size);
            r.must_overlap = true;
            break;
        }
        default: {
            // Long and thin across the neighbourhood of a box edge.
            r.a = point(centre, 3.0 * size);
            r.b = sub(mul(centre, 2.0), r.a);
            r.c = add(r.a, point({0, 0, 0}, 0.3 * size));
            break;
        }
        }
        out.push_back(r);
    }
    return out;
}

std::string describe(const Vec3& a, const Vec3& b, const Vec3& c, const Box3& box) {
    std::ostringstream s;
    s.precision(17);
    auto v = [&](const Vec3& p) { s << "{" << p[0] << ", " << p[1] << ", " << p[2] << "}"; };
    s << "a=";
    v(a);
    s << " b=";
    v(b);
    s << " c=";
    v(c);
    s << " lo=";
    v(box.lo);
    s << " hi=";
    v(box.hi);
    return s.str();
}

// Collects failures of a loop over many cases into one assertion.
struct Tally {
    size_t failures = 0;
    std::string first;
    void fail(const std::string& what) {
        if (failures++ == 0) first = what;
    }
};

// x -> x * s + t on every coordinate of a case.
Vec3 moved(const Vec3& p, double s, double t) { return {p[0] * s + t, p[1] * s + t, p[2] * s + t}; }
Box3 moved(const Box3& b, double s, double t) { return {moved(b.lo, s, t), moved(b.hi, s, t)}; }

// Whether x * s + t is exact for every coordinate (s a power of two; the
// error of the sum by Knuth's TwoSum).
bool moves_exactly(const Vec3& p, double s, double t) {
    for (double x : p) {
        const double q = x * s;
        const double y = q + t;
        const double bq = y - t;
        const double at = y - bq;
        if ((q - bq) + (t - at) != 0) return false;
    }
    return true;
}

// What every answer of point_of_triangle_in_box must satisfy: in the box
// exactly, and within tol of the triangle.
void check_point(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, const Box3& box,
                 double tol, Tally& tally) {
    if (!in_box(p, box)) tally.fail("point outside the box: " + describe(a, b, c, box));
    if (!on_triangle(p, a, b, c, tol))
        tally.fail("point off the triangle: " + describe(a, b, c, box));
}

void check_barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, const Box3& box,
                       Tally& tally) {
    // Barycentrics within [-1e-9, 1 + 1e-9]. A point an ulp off the
    // triangle has barycentrics off by ulp / height, so the bound means
    // something only for triangles more than 1e-5 of their length high.
    const double area2 = norm(cross(sub(b, a), sub(c, a)));
    const double longest = std::max({norm(sub(b, a)), norm(sub(c, b)), norm(sub(a, c))});
    if (!(area2 > 1e-5 * longest * longest)) return;
    Vec3 bary;
    if (!barycentric(p, a, b, c, bary)) return;
    for (double w : bary)
        if (w < -1e-9 || w > 1 + 1e-9) tally.fail("barycentric out of range: " + describe(a, b, c, box));
}

}  // namespace

TEST_CASE("known overlaps and misses, touching included", "[box_triangle]") {
    for (const Case& k : known_cases()) {
        INFO(k.name);
        CHECK(triangle_overlaps_box(k.a, k.b, k.c, k.box) == k.overlap);
        // Vertex order and orientation do not matter.
        CHECK(triangle_overlaps_box(k.c, k.a, k.b, k.box) == k.overlap);
        CHECK(triangle_overlaps_box(k.b, k.a, k.c, k.box) == k.overlap);
        Vec3 p{-7, -7, -7};
        CHECK(point_of_triangle_in_box(k.a, k.b, k.c, k.box, p) == k.overlap);
        if (k.overlap) {
            CHECK(in_box(p, k.box));
            // Rounding of the distance itself grows with the triangle's size.
            const double size = std::max({norm(sub(k.b, k.a)), norm(sub(k.c, k.a)), 1.0});
            CHECK(on_triangle(p, k.a, k.b, k.c, 1e-14 * size));
        } else {
            CHECK(p == Vec3{-7, -7, -7});
            CHECK(clip_triangle_to_box(k.a, k.b, k.c, k.box).empty());
        }
    }
}

TEST_CASE("the edge-axis cases have planes that cut the box", "[box_triangle]") {
    // Guards the known cases above: without the 9 edge axes these would be
    // reported as overlapping.
    for (const Case& k : known_cases()) {
        const std::string name = k.name;
        if (name.find("plane cuts the box") == std::string::npos) continue;
        INFO(name);
        const Vec3 n = cross(sub(k.b, k.a), sub(k.c, k.a));
        int below = 0, above = 0;
        for (int i = 0; i < 8; ++i) {
            const Vec3 corner{double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1)};
            const double s = dot(n, sub(corner, k.a));
            below += s < 0;
            above += s > 0;
        }
        CHECK(below > 0);
        CHECK(above > 0);
        for (int axis = 0; axis < 3; ++axis) {
            const double lo = std::min({k.a[axis], k.b[axis], k.c[axis]});
            const double hi = std::max({k.a[axis], k.b[axis], k.c[axis]});
            CHECK(lo <= 1);
            CHECK(hi >= 0);
        }
    }
}

TEST_CASE("known clipped polygons and points", "[box_triangle]") {
    SECTION("a triangle inside is its own clip, the point its centroid") {
        const Vec3 a{0.25, 0.25, 0.25}, b{0.75, 0.25, 0.375}, c{0.5, 0.75, 0.625};
        const std::vector<Vec3> poly = clip_triangle_to_box(a, b, c, kUnit);
        REQUIRE(poly.size() == 3);
        CHECK(poly[0] == a);
        CHECK(poly[1] == b);
        CHECK(poly[2] == c);
        Vec3 p;
        REQUIRE(point_of_triangle_in_box(a, b, c, kUnit, p));
        for (int k = 0; k < 3; ++k) CHECK(p[k] == Approx((a[k] + b[k] + c[k]) / 3).margin(1e-15));
    }
    SECTION("a large triangle through the box clips to the box's cross-section") {
        const std::vector<Vec3> poly =
            clip_triangle_to_box({-8, -8, 0.5}, {8, -8, 0.5}, {0, 8, 0.5}, kUnit);
        CHECK(poly.size() == 4);
        CHECK(polygon_area(poly) == Approx(1.0).epsilon(1e-14));
        Vec3 p;
        REQUIRE(point_of_triangle_in_box({-8, -8, 0.5}, {8, -8, 0.5}, {0, 8, 0.5}, kUnit, p));
        CHECK(p[0] == Approx(0.5).margin(1e-15));
        CHECK(p[1] == Approx(0.5).margin(1e-15));
        CHECK(p[2] == 0.5);
    }
    SECTION("a diagonal cut through a cube is a hexagon") {
        // x + y + z = 1.5 cuts the unit cube in a regular hexagon of side
        // sqrt(2) / 2: area 3 sqrt(3) / 4.
        const Vec3 a{4.5, -1.5, -1.5}, b{-1.5, 4.5, -1.5}, c{-1.5, -1.5, 4.5};
        const std::vector<Vec3> poly = clip_triangle_to_box(a, b, c, kUnit);
        CHECK(poly.size() == 6);
        CHECK(polygon_area(poly) == Approx(3 * std::sqrt(3.0) / 4).epsilon(1e-14));
        Vec3 p;
        REQUIRE(point_of_triangle_in_box(a, b, c, kUnit, p));
        for (double x : p) CHECK(x == Approx(0.5).margin(1e-15));
    }
    SECTION("touching at a point gives that point") {
        struct Touch {
            Vec3 a, b, c, at;
        };
        const Touch touches[] = {
            {{1, 1, 1}, {2, 1.5, 1.25}, {1.5, 2, 1.375}, {1, 1, 1}},
            {{1.5, 1.5, 0}, {0, 1.5, 1.5}, {1.5, 0, 1.5}, {1, 1, 1}},
            {{0.5, 1.5, 0.5}, {1.5, 0.5, 0.5}, {2, 2, 0.5}, {1, 1, 0.5}},
            {{1.5, 0.5, 1.25}, {0.5, 1.5, 0.75}, {0.5, 1.5, 0.75}, {1, 1, 1}},
            {{1, 0.5, 0.5}, {2, 0, 0}, {2, 1, 1}, {1, 0.5, 0.5}},
        };
        for (const Touch& t : touches) {
            const std::vector<Vec3> poly = clip_triangle_to_box(t.a, t.b, t.c, kUnit);
            CHECK(poly.size() <= 1);  // the point, or lost to rounding
            for (const Vec3& v : poly) CHECK(norm(sub(v, t.at)) <= 1e-15);
            Vec3 p;
            REQUIRE(point_of_triangle_in_box(t.a, t.b, t.c, kUnit, p));
            CHECK(norm(sub(p, t.at)) <= 1e-15);
        }
    }
    SECTION("touching along a segment gives its ends, the point its middle") {
        const std::vector<Vec3> poly = clip_triangle_to_box({1, 1, 0.25}, {1, 1, 0.75}, {2, 2, 0.5}, kUnit);
        REQUIRE(poly.size() == 2);
        CHECK(polygon_area(poly) == 0);
        Vec3 p;
        REQUIRE(point_of_triangle_in_box({1, 1, 0.25}, {1, 1, 0.75}, {2, 2, 0.5}, kUnit, p));
        CHECK(p == Vec3{1, 1, 0.5});
    }
    SECTION("a segment clips to its part in the box") {
        const std::vector<Vec3> poly =
            clip_triangle_to_box({-1, 0.5, 0.25}, {2, 0.5, 0.25}, {-1, 0.5, 0.25}, kUnit);
        REQUIRE_FALSE(poly.empty());
        double lo = 1e9, hi = -1e9;
        for (const Vec3& v : poly) {
            CHECK(v[1] == 0.5);
            CHECK(v[2] == 0.25);
            lo = std::min(lo, v[0]);
            hi = std::max(hi, v[0]);
        }
        CHECK(lo == 0);
        CHECK(hi == 1);
        Vec3 p;
        REQUIRE(point_of_triangle_in_box({-1, 0.5, 0.25}, {2, 0.5, 0.25}, {-1, 0.5, 0.25}, kUnit, p));
        CHECK(p == Vec3{0.5, 0.5, 0.25});
    }
}

TEST_CASE("exact touches with many-bit coordinates", "[box_triangle]") {
    // Coordinates with 26 bits after the point make every vertex below
    // exact, so each triangle touches the unit box exactly, while the
    // products in the separating-axis test round. Without the test's
    // rounding allowance some of these come out separated.
    std::mt19937_64 rng(2001);
    auto bits26 = [&](double lo, double hi) {
        const double x = lo + (hi - lo) * std::ldexp(static_cast<double>(rng() >> 11), -53);
        return std::ldexp(std::round(std::ldexp(x, 26)), -26);
    };
    Tally tally;
    for (int i = 0; i < 20000; ++i) {
        // In the plane n . x = n . (1, 1, 1), n > 0, with the corner as the
        // centroid: d1 and d2 are perpendicular to n exactly.
        const double n1 = bits26(0.1, 1), n2 = bits26(0.1, 1), n3 = bits26(0.1, 1);
        const Vec3 d1{n2, -n1, 0}, d2{0, n3, -n2};
        const Vec3 corner{1, 1, 1};
        const Vec3 a = add(corner, d1), b = add(corner, d2), c = sub(sub(corner, d1), d2);
        // An edge through (1, 1, z) skew to the box edge there, the third
        // vertex outside beyond both faces.
        const Vec3 q{1, 1, bits26(0.1, 0.9)};
        const Vec3 dir{bits26(0.1, 1), -bits26(0.1, 1), bits26(-0.05, 0.05)};
        const Vec3 e = add(q, dir), f = sub(q, dir), g{1 + bits26(0.1, 1), 1 + bits26(0.1, 1), bits26(0, 1)};
        Vec3 p{};
        if (!triangle_overlaps_box(a, b, c, kUnit) || !point_of_triangle_in_box(a, b, c, kUnit, p))
            tally.fail("corner touch missed: " + describe(a, b, c, kUnit));
        else if (norm(sub(p, corner)) > 1e-15)
            tally.fail("corner touch point: " + describe(a, b, c, kUnit));
        if (!triangle_overlaps_box(e, f, g, kUnit) || !point_of_triangle_in_box(e, f, g, kUnit, p))
            tally.fail("edge touch missed: " + describe(e, f, g, kUnit));
        else if (norm(sub(p, q)) > 1e-15)
            tally.fail("edge touch point: " + describe(e, f, g, kUnit));
    }
    INFO(tally.first);
    CHECK(tally.failures == 0);
}

TEST_CASE("a touch that clipping rounds away still gives a point", "[box_triangle]") {
    // Triangles whose edge passes a box edge skew, through (1, 1, z), with
    // the rest outside: the exact answer is a touch or a miss by an ulp, the
    // overlap test (conservative) says yes, and clipping's rounded
    // intersections often miss the single point. The point must still come
    // back, in the box and on the triangle.
    std::mt19937_64 rng(12345);
    std::uniform_real_distribution<double> z(0.05, 0.95), d(0.1, 1.0);
    Tally tally;
    size_t overlapping = 0, rounded_away = 0;
    for (int i = 0; i < 4000; ++i) {
        const Vec3 q{1, 1, z(rng)};
        const Vec3 dir{d(rng), -d(rng), d(rng) - 0.5};
        const Vec3 a = add(q, dir), b = sub(q, dir);
        const Vec3 c{1 + d(rng), 1 + d(rng), z(rng)};
        if (!triangle_overlaps_box(a, b, c, kUnit)) continue;
        ++overlapping;
        rounded_away += clip_triangle_to_box(a, b, c, kUnit).empty();
        Vec3 p{};
        if (!point_of_triangle_in_box(a, b, c, kUnit, p)) {
            tally.fail("no point: " + describe(a, b, c, kUnit));
            continue;
        }
        check_point(p, a, b, c, kUnit, 2e-15, tally);  // a few ulps of 1
        if (norm(sub(p, q)) > 1e-15) tally.fail("point not at the touch: " + describe(a, b, c, kUnit));
    }
    INFO(tally.first);
    CHECK(tally.failures == 0);
    CHECK(overlapping > 3000);
    CHECK(rounded_away > 100);  // the fallback is exercised
}

TEST_CASE("input that overlaps nothing", "[box_triangle]") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    const Vec3 a{0.25, 0.25, 0.25}, b{0.75, 0.25, 0.25}, c{0.5, 0.75, 0.25};
    Vec3 p{};
    CHECK_FALSE(triangle_overlaps_box({nan, 0.5, 0.5}, b, c, kUnit));
    CHECK_FALSE(triangle_overlaps_box(a, {0.5, inf, 0.5}, c, kUnit));
    CHECK_FALSE(triangle_overlaps_box(a, b, c, Box3{{0, 0, 0}, {1, nan, 1}}));
    CHECK_FALSE(triangle_overlaps_box(a, b, c, Box3{{0, 0, 0}, {1, -1, 1}}));  // inverted
    CHECK(clip_triangle_to_box(a, b, c, Box3{{0, 0, 0}, {1, -1, 1}}).empty());
    CHECK_FALSE(point_of_triangle_in_box(a, b, c, Box3{{0, 0, 0}, {-1, 1, 1}}, p));
    // A point box is a box: overlapped by a triangle through it.
    CHECK(triangle_overlaps_box({0, 0, 0}, {2, 0, 0}, {0, 2, 0}, Box3{{0.5, 0.5, 0}, {0.5, 0.5, 0}}));
    REQUIRE(point_of_triangle_in_box({0, 0, 0}, {2, 0, 0}, {0, 2, 0}, Box3{{0.5, 0.5, 0}, {0.5, 0.5, 0}}, p));
    CHECK(p == Vec3{0.5, 0.5, 0});
}

TEST_CASE("agrees with a brute-force reference on random cases", "[box_triangle]") {
    const std::vector<Random> cases = random_cases(18000);
    Tally overlap, clip, point, poly_contract;
    size_t decided = 0, hits = 0, unclear = 0;
    for (const Random& r : cases) {
        const bool got = triangle_overlaps_box(r.a, r.b, r.c, r.box);
        const std::vector<Vec3> poly = clip_triangle_to_box(r.a, r.b, r.c, r.box);
        Vec3 p{};
        const bool has_point = point_of_triangle_in_box(r.a, r.b, r.c, r.box, p);
        const std::string what = describe(r.a, r.b, r.c, r.box);

        if (has_point != got) point.fail("point_of disagrees with overlap: " + what);
        if (!got && !poly.empty()) clip.fail("clip not empty without overlap: " + what);
        if (r.must_overlap && !got) overlap.fail("vertex on a corner, no overlap: " + what);

        const int want = r.must_overlap ? 1 : clear_reference(r.a, r.b, r.c, r.box, 1e-7, r.mask);
        if (want < 0) {
            ++unclear;
        } else {
            ++decided;
            hits += want;
            if (got != (want == 1)) overlap.fail("overlap disagrees with the reference: " + what);
            // With a margin, clipping cannot lose the overlap to rounding.
            if (!r.must_overlap && poly.empty() == (want == 1))
                clip.fail("clip emptiness disagrees with the reference: " + what);
        }

        const double scale = std::max({norm(sub(r.a, r.box.lo)), norm(sub(r.b, r.box.lo)),
                                       norm(sub(r.c, r.box.lo)), norm(sub(r.box.hi, r.box.lo))});
        const double tol = 1e-13 * scale;
        if (poly.size() > 9) poly_contract.fail("more than 9 vertices: " + what);
        for (size_t i = 0; i < poly.size(); ++i) {
            if (!in_box(poly[i], r.box)) poly_contract.fail("clip vertex outside the box: " + what);
            if (!on_triangle(poly[i], r.a, r.b, r.c, tol))
                poly_contract.fail("clip vertex off the triangle: " + what);
            if (poly[i] == poly[(i + 1) % poly.size()] && poly.size() > 1)
                poly_contract.fail("repeated clip vertex: " + what);
        }
        if (has_point) {
            check_point(p, r.a, r.b, r.c, r.box, tol, point);
            check_barycentric(p, r.a, r.b, r.c, r.box, point);
        }
    }
    INFO("decided " << decided << " (" << hits << " overlapping), too close to call " << unclear);
    INFO(overlap.first << clip.first << point.first << poly_contract.first);
    CHECK(overlap.failures == 0);
    CHECK(clip.failures == 0);
    CHECK(point.failures == 0);
    CHECK(poly_contract.failures == 0);
    // The sample exercises both answers and leaves few cases undecided.
    CHECK(hits > decided / 5);
    CHECK(decided - hits > decided / 5);
    CHECK(unclear < cases.size() / 100);
}

TEST_CASE("clipped areas add up over the octants of a box", "[box_triangle]") {
    // Cross-check of the clipper against itself: the 8 octants partition the
    // box, so their clipped areas sum to the whole box's.
    const std::vector<Random> cases = random_cases(3000);
    Tally tally;
    size_t tested = 0;
    for (const Random& r : cases) {
        if (degenerate(r.a, r.b, r.c)) continue;
        const double whole = polygon_area(clip_triangle_to_box(r.a, r.b, r.c, r.box));
        const Vec3 mid = mul(add(r.box.lo, r.box.hi), 0.5);
        double parts = 0;
        for (int i = 0; i < 8; ++i) {
            Box3 octant;
            for (int k = 0; k < 3; ++k) {
                const bool upper = (i >> k) & 1;
                octant.lo[k] = upper ? mid[k] : r.box.lo[k];
                octant.hi[k] = upper ? r.box.hi[k] : mid[k];
            }
            parts += polygon_area(clip_triangle_to_box(r.a, r.b, r.c, octant));
        }
        const double size = norm(sub(r.box.hi, r.box.lo));
        if (std::fabs(whole - parts) > 1e-12 * size * size + 1e-12 * whole)
            tally.fail(describe(r.a, r.b, r.c, r.box));
        tested += whole > 0;
    }
    INFO(tally.first);
    CHECK(tally.failures == 0);
    CHECK(tested > 500);
}

TEST_CASE("answers do not depend on scale or position", "[box_triangle]") {
    SECTION("power-of-two scaling gives bit-identical answers") {
        // Scaling by 2^k is exact, and so is every step of the algorithms
        // under it: the answers, polygons and points scale exactly.
        std::vector<Random> cases = random_cases(4000);
        for (const Case& k : known_cases()) {
            Random r;
            r.a = k.a;
            r.b = k.b;
            r.c = k.c;
            r.box = k.box;
            cases.push_back(r);
        }
        Tally tally;
        for (const double s : {std::ldexp(1.0, -20), std::ldexp(1.0, 20)}) {
            for (const Random& r : cases) {
                const Box3 box = moved(r.box, s, 0);
                const Vec3 a = moved(r.a, s, 0), b = moved(r.b, s, 0), c = moved(r.c, s, 0);
                const std::string what = describe(r.a, r.b, r.c, r.box);
                if (triangle_overlaps_box(a, b, c, box) != triangle_overlaps_box(r.a, r.b, r.c, r.box))
                    tally.fail("overlap changed: " + what);
                const std::vector<Vec3> p0 = clip_triangle_to_box(r.a, r.b, r.c, r.box);
                const std::vector<Vec3> p1 = clip_triangle_to_box(a, b, c, box);
                bool same = p0.size() == p1.size();
                for (size_t i = 0; same && i < p0.size(); ++i) same = moved(p0[i], s, 0) == p1[i];
                if (!same) tally.fail("clip changed: " + what);
                Vec3 q0{}, q1{};
                const bool h0 = point_of_triangle_in_box(r.a, r.b, r.c, r.box, q0);
                const bool h1 = point_of_triangle_in_box(a, b, c, box, q1);
                if (h0 != h1 || (h0 && moved(q0, s, 0) != q1)) tally.fail("point changed: " + what);
            }
        }
        INFO(tally.first);
        CHECK(tally.failures == 0);
    }
    SECTION("touching and hair cases survive exact moves far from the origin") {
        // The 2^-30 gaps and exact touches stay as they are 2^20 and 2^30 away
        // from the origin, and at 2^-20 scale 2^20 away, whenever the moved
        // coordinates are exact: the arithmetic is relative to the box.
        struct Move {
            double s, t;
        };
        const Move moves[] = {{1, std::ldexp(1.0, 20)},
                              {1, -std::ldexp(1.0, 20)},
                              {std::ldexp(1.0, -20), std::ldexp(1.0, 20)},
                              {std::ldexp(1.0, -20), std::ldexp(1.0, -2)},
                              {std::ldexp(1.0, 10), std::ldexp(1.0, 30)}};
        size_t tested = 0;
        for (const Move& m : moves)
            for (const Case& k : known_cases()) {
                if (!moves_exactly(k.a, m.s, m.t) || !moves_exactly(k.b, m.s, m.t) ||
                    !moves_exactly(k.c, m.s, m.t) || !moves_exactly(k.box.lo, m.s, m.t) ||
                    !moves_exactly(k.box.hi, m.s, m.t))
                    continue;
                INFO(k.name << " moved by " << m.s << " x + " << m.t);
                const Vec3 a = moved(k.a, m.s, m.t), b = moved(k.b, m.s, m.t), c = moved(k.c, m.s, m.t);
                const Box3 box = moved(k.box, m.s, m.t);
                CHECK(triangle_overlaps_box(a, b, c, box) == k.overlap);
                Vec3 p{};
                CHECK(point_of_triangle_in_box(a, b, c, box, p) == k.overlap);
                if (k.overlap) CHECK(in_box(p, box));
                ++tested;
            }
        CHECK(tested > 100);
    }
    SECTION("decimal scales and offsets keep every clear answer") {
        // Scaling by 1e-6 or 1e6 and moving by 1e6 round the inputs, so only
        // answers with a margin above that rounding must survive; 1e-6 cells
        // 1e6 from the origin lose 1e-4 of their size to it.
        struct Move {
            double s, t, margin;  // margin in the original units
        };
        const Move moves[] = {{1e-6, 0, 1e-7},  {1e6, 0, 1e-7},   {1, 1e6, 1e-7},
                              {1e6, 1e6, 1e-7}, {1e-6, 1e6, 1e-3}, {1e-6, -1e6, 1e-3}};
        const std::vector<Random> cases = random_cases(3000);
        Tally tally;
        size_t tested = 0;
        for (const Move& m : moves) {
            for (const Random& r : cases) {
                const int want = r.must_overlap ? 1 : clear_reference(r.a, r.b, r.c, r.box, m.margin, r.mask);
                if (want < 0) continue;
                if (r.must_overlap && m.t != 0) continue;  // the corner vertex moves inexactly
                const Vec3 a = moved(r.a, m.s, m.t), b = moved(r.b, m.s, m.t), c = moved(r.c, m.s, m.t);
                const Box3 box = moved(r.box, m.s, m.t);
                if (r.mask != 7) {
                    // In a face plane: equal coordinates stay equal, but the
                    // reference is exact only with the moved face.
                    if (m.t != 0) continue;
                }
                std::ostringstream what;
                what << "moved by " << m.s << " x + " << m.t << ": " << describe(r.a, r.b, r.c, r.box);
                if (triangle_overlaps_box(a, b, c, box) != (want == 1)) tally.fail(what.str());
                Vec3 p{};
                if (point_of_triangle_in_box(a, b, c, box, p)) {
                    double mag = 0;
                    for (const Vec3* v : {&a, &b, &c, &box.lo, &box.hi})
                        for (double x : *v) mag = std::max(mag, std::fabs(x));
                    check_point(p, a, b, c, box, 1e-14 * mag, tally);
                }
                ++tested;
            }
        }
        INFO(tally.first);
        CHECK(tally.failures == 0);
        CHECK(tested > 10000);
    }
    SECTION("a 1e-6 cell 1e6 from the origin") {
        // The unit-box known cases with clear answers, shrunk to a 1e-6 cell
        // at 1e6. (The touching and hair cases are not: rounding the moved
        // inputs to ulps of 1e6, 1e-10, changes them by far more than 2^-30
        // of the cell.)
        for (const Case& k : known_cases()) {
            if (!k.clear) continue;
            INFO(k.name);
            const double s = 1e-6, t = 1e6;
            const Vec3 a = moved(k.a, s, t), b = moved(k.b, s, t), c = moved(k.c, s, t);
            const Box3 box = moved(k.box, s, t);
            CHECK(triangle_overlaps_box(a, b, c, box) == k.overlap);
            Vec3 p{};
            CHECK(point_of_triangle_in_box(a, b, c, box, p) == k.overlap);
            if (k.overlap) {
                CHECK(in_box(p, box));
                CHECK(on_triangle(p, a, b, c, 4e-10));  // a few ulps of 1e6
            }
        }
    }
}
