// Chords: the exact engine against analytic thickness, against the CGAL
// reference engine, and its table's properties (bounds, symmetry, threads).
#include <catch2/catch.hpp>

#include "corpus.hpp"
#include "shapes.hpp"

#include "lucent/baker/chords.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/exr.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/pipeline.hpp"
#include "lucent/baker/samples.hpp"
#include "lucent/baker/vec3.hpp"
#include "lucent/packed.hpp"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <utility>

using namespace lucent;
using lucent::test::add_box;
using lucent::test::scene_of;

namespace {

// One medium per primitive.
Scene scene_of_media(std::vector<Primitive> prims) { return scene_of(std::move(prims), true); }

CellsResult cells_of(const Scene& scene, uint32_t n) {
    CellsJob job;
    job.resolution = n;
    return run_to_cells(scene, job);
}

// What bake() returns with the AVX2 paths (where the CPU has them) and with
// LUCENT_NO_AVX2 set, in that order.
template <class Bake>
std::pair<ChordTable, ChordTable> with_and_without_avx2(Bake&& bake) {
    ::unsetenv("LUCENT_NO_AVX2");
    ChordTable wide = bake();
    ::setenv("LUCENT_NO_AVX2", "1", 1);
    ChordTable baseline = bake();
    ::unsetenv("LUCENT_NO_AVX2");
    return {std::move(wide), std::move(baseline)};
}


// Length of [p, q] inside the closed box (open = false) or the open box.
double box_length(const Vec3& p, const Vec3& q, const Vec3& lo, const Vec3& hi, bool open) {
    const Vec3 d = sub(q, p);
    double t0 = 0.0, t1 = 1.0;
    for (size_t a = 0; a < 3; ++a) {
        if (d[a] == 0.0) {
            if (open ? (p[a] <= lo[a] || p[a] >= hi[a]) : (p[a] < lo[a] || p[a] > hi[a])) return 0.0;
            continue;
        }
        double u = (lo[a] - p[a]) / d[a], v = (hi[a] - p[a]) / d[a];
        if (u > v) std::swap(u, v);
        t0 = std::max(t0, u);
        t1 = std::min(t1, v);
    }
    return t1 > t0 ? (t1 - t0) * length(d) : 0.0;
}

// Length of [p, q] inside the ball of radius r about the origin.
double ball_length(const Vec3& p, const Vec3& q, double r) {
    const Vec3 d = sub(q, p);
    const double a = dot(d, d), b = 2 * dot(p, d), c = dot(p, p) - r * r;
    const double disc = b * b - 4 * a * c;
    if (!(disc > 0.0) || !(a > 0.0)) return 0.0;
    const double s = std::sqrt(disc);
    const double t0 = std::max(0.0, (-b - s) / (2 * a)), t1 = std::min(1.0, (-b + s) / (2 * a));
    return t1 > t0 ? (t1 - t0) * std::sqrt(a) : 0.0;
}

// Length of [p, q] inside the torus (axis z, radii R and r): the sign
// changes of its implicit function, sampled finely then bisected.
double torus_length(const Vec3& p, const Vec3& q, double R, double r) {
    auto f = [&](double t) {
        const double x = p[0] + t * (q[0] - p[0]), y = p[1] + t * (q[1] - p[1]), z = p[2] + t * (q[2] - p[2]);
        const double rho = std::sqrt(x * x + y * y) - R;
        return rho * rho + z * z - r * r;
    };
    const int steps = 4000;
    double inside = 0.0, prev_t = 0.0, prev_f = f(0.0);
    double enter = prev_f < 0 ? 0.0 : -1.0;
    for (int k = 1; k <= steps; ++k) {
        const double t = double(k) / steps, v = f(t);
        if ((v < 0) != (prev_f < 0)) {
            double a = prev_t, b = t;
            for (int it = 0; it < 60; ++it) {
                const double m = 0.5 * (a + b);
                if ((f(m) < 0) == (prev_f < 0)) a = m; else b = m;
            }
            const double x = 0.5 * (a + b);
            if (v < 0) enter = x; else { inside += x - enter; enter = -1.0; }
        }
        prev_t = t;
        prev_f = v;
    }
    if (enter >= 0.0) inside += 1.0 - enter;
    return inside * length(sub(q, p));
}

double diagonal(const CellsResult& r) {
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (const Solid& s : r.solids)
        for (const Vec3& v : s.points)
            for (size_t a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], v[a]);
                hi[a] = std::max(hi[a], v[a]);
            }
    return length(sub(hi, lo));
}

// Does [p, q] meet an edge of the solid's triangles (so a vertex too)?
// Exact for coordinates that are multiples of 1/2 (doubled to integers).
bool through_edge(const Vec3& p, const Vec3& q, const Solid& s) {
    using I3 = std::array<int64_t, 3>;
    auto twice = [](const Vec3& v) { return I3{std::llround(2 * v[0]), std::llround(2 * v[1]), std::llround(2 * v[2])}; };
    auto minus = [](const I3& a, const I3& b) { return I3{a[0] - b[0], a[1] - b[1], a[2] - b[2]}; };
    auto crs = [](const I3& a, const I3& b) {
        return I3{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    };
    auto dt = [](const I3& a, const I3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
    const I3 P = twice(p), D = minus(twice(q), P);
    for (const auto& t : s.triangles)
        for (size_t k = 0; k < 3; ++k) {
            const I3 A = twice(s.points[t[k]]), E = minus(twice(s.points[t[(k + 1) % 3]]), A);
            const I3 AP = minus(A, P), n = crs(D, E);
            if (dt(AP, n) != 0) continue;  // not coplanar
            const int64_t den = dt(n, n);
            if (den == 0) continue;  // parallel: along the edge, a chord in a face
            const int64_t tn = dt(crs(AP, E), n), sn = dt(crs(AP, D), n);
            if (tn >= 0 && tn <= den && sn >= 0 && sn <= den) return true;
        }
    return false;
}

}  // namespace

// A closed box whose faces are split into unit squares (two triangles
// each), as a voxel-aligned mesh is: many edges for chords to pass through.
void add_tiled_box(Primitive& p, int lo, int hi, bool inward) {
    const int n = hi - lo;
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) {
            const size_t u = size_t(axis + 1) % 3, v = size_t(axis + 2) % 3;
            const uint32_t base = uint32_t(p.positions.size());
            for (int j = 0; j <= n; ++j)
                for (int i = 0; i <= n; ++i) {
                    Vec3 x{};
                    x[size_t(axis)] = side ? hi : lo;
                    x[u] = lo + i;
                    x[v] = lo + j;
                    p.positions.push_back(x);
                }
            // Outward on the high side when (u, v) winds counter-clockwise.
            const bool flip = (side == 0) != inward;
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) {
                    const uint32_t a = base + uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
                    const uint32_t tris[2][3] = {{a, b, d}, {a, d, c}};
                    for (const auto& t : tris) {
                        p.indices.push_back(t[0]);
                        p.indices.push_back(flip ? t[2] : t[1]);
                        p.indices.push_back(flip ? t[1] : t[2]);
                    }
                }
        }
}

// The box in box of several tests: a 10^3 box with a 4^3 box cavity, both
// tiled in unit squares (voxel-aligned at 12).
Primitive tiled_box_in_box() {
    Primitive p;
    add_tiled_box(p, 0, 10, false);
    add_tiled_box(p, 3, 7, true);
    return p;
}

// The boundary of a union of unit cubes (cells [x, x+1] x [y, y+1] x [z, z+1]
// of `filled`), each unit square between a filled and an empty cell as two
// outward triangles: closed, oriented, its flat sides tiled in squares.
void add_unit_cubes(Primitive& p, const std::vector<std::array<int, 3>>& filled) {
    auto has = [&](int x, int y, int z) {
        return std::find(filled.begin(), filled.end(), std::array<int, 3>{x, y, z}) != filled.end();
    };
    for (const auto& c : filled)
        for (size_t axis = 0; axis < 3; ++axis)
            for (int side = 0; side < 2; ++side) {
                std::array<int, 3> n = c;
                n[axis] += side ? 1 : -1;
                if (has(n[0], n[1], n[2])) continue;
                const size_t u = (axis + 1) % 3, v = (axis + 2) % 3;
                const uint32_t base = uint32_t(p.positions.size());
                for (int k = 0; k < 4; ++k) {
                    Vec3 x{double(c[0]), double(c[1]), double(c[2])};
                    x[axis] += side;
                    x[u] += (k == 1 || k == 2) ? 1 : 0;
                    x[v] += k >= 2 ? 1 : 0;
                    p.positions.push_back(x);
                }
                // (u, v) counter-clockwise faces +axis.
                const uint32_t quad[2][3] = {{0, 1, 2}, {0, 2, 3}};
                for (const auto& t : quad) {
                    p.indices.push_back(base + t[0]);
                    p.indices.push_back(base + (side ? t[1] : t[2]));
                    p.indices.push_back(base + (side ? t[2] : t[1]));
                }
            }
}

// Length of [p, q] inside the union of the closed unit cubes of `filled`.
double unit_cubes_length(const Vec3& p, const Vec3& q, const std::vector<std::array<int, 3>>& filled) {
    const Vec3 d = sub(q, p);
    std::vector<std::pair<double, double>> pieces;
    for (const auto& c : filled) {
        double t0 = 0.0, t1 = 1.0;
        bool empty = false;
        for (size_t a = 0; a < 3 && !empty; ++a) {
            const double lo = c[a], hi = c[a] + 1.0;
            if (d[a] == 0.0) {
                empty = p[a] < lo || p[a] > hi;
                continue;
            }
            double x = (lo - p[a]) / d[a], y = (hi - p[a]) / d[a];
            if (x > y) std::swap(x, y);
            t0 = std::max(t0, x);
            t1 = std::min(t1, y);
        }
        if (!empty && t1 > t0) pieces.emplace_back(t0, t1);
    }
    std::sort(pieces.begin(), pieces.end());
    double total = 0.0, a = 0.0, b = -1.0;
    for (const auto& x : pieces) {
        if (x.first > b) {
            if (b > a) total += b - a;
            a = x.first;
            b = x.second;
        } else {
            b = std::max(b, x.second);
        }
    }
    if (b > a) total += b - a;
    return total * length(d);
}

TEST_CASE("exact chords: box in box with centre endpoints, through edges and vertices, equal the exact value", "[chords][extremes]") {
    const Primitive p = tiled_box_in_box();
    const CellsResult r = cells_of(scene_of_media({p}), 12);
    REQUIRE(r.voxels.grid.voxel_size == 1.0);
    const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
    const auto& cells = r.cells.cells;
    size_t chords = 0, through = 0, wrong = 0;
    double worst = 0.0;
    for (size_t j = 0; j < cells.size(); ++j)
        for (size_t i = 0; i < j; i += 3) {
            const Vec3& a = cells[i].centre;
            const Vec3& b = cells[j].centre;
            const double want = box_length(a, b, {0, 0, 0}, {10, 10, 10}, false) -
                                box_length(a, b, {3, 3, 3}, {7, 7, 7}, true);
            double got = 0.0;
            tracer.thickness(a, b, false, &got);
            ++chords;
            through += through_edge(a, b, *r.solid_ptrs[0]);
            const double err = std::fabs(got - want);
            worst = std::max(worst, err);
            wrong += err > 1e-9;
        }
    CAPTURE(chords, through, worst);
    CHECK(wrong == 0);
    // The case is only a test of the degenerate paths if many chords take them.
    CHECK(double(through) >= 0.1 * double(chords));
    WARN("box in box: " << through << " of " << chords << " chords through an edge or vertex; worst error " << worst);
}

TEST_CASE("exact chords: chords lying in a face count as inside (surface endpoints on a box)", "[chords][extremes]") {
    Primitive p;
    add_box(p, {0, 0, 0}, {10, 10, 10}, false);
    add_box(p, {3, 3, 3}, {7, 7, 7}, true);
    const CellsResult r = cells_of(scene_of_media({p}), 12);
    const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
    // Points at thirds are not exact in binary: the lattice's rounding of
    // them (2^-30 of the grid) is the error left.
    const double tol = 1e-7 * diagonal(r);
    const auto& cells = r.cells.cells;
    size_t in_face = 0, wrong = 0;
    for (size_t j = 0; j < cells.size(); ++j)
        for (size_t i = 0; i < j; i += 2) {
            const Vec3& a = cells[i].point;
            const Vec3& b = cells[j].point;
            const double want = box_length(a, b, {0, 0, 0}, {10, 10, 10}, false) -
                                box_length(a, b, {3, 3, 3}, {7, 7, 7}, true);
            double got = 0.0;
            tracer.thickness(a, b, false, &got);
            for (size_t ax = 0; ax < 3; ++ax) in_face += a[ax] == b[ax] && (a[ax] == 0 || a[ax] == 10);
            wrong += std::fabs(got - want) > tol;
        }
    CHECK(in_face > 1000);
    CHECK(wrong == 0);
}

TEST_CASE("chords lying in a flat face take their whole length without a traversal and only over the face", "[chords][extremes]") {
    // Box in box, every side tiled in unit squares: twelve flat faces. The
    // chords between its cells' surface points, with the faces and traced,
    // differ by rounding at most, and a fan equals its chords one by one.
    {
        const Primitive p = tiled_box_in_box();
        const CellsResult r = cells_of(scene_of_media({p}), 12);
        const ChordTracer faces(r.solid_ptrs, r.cells.grid);
        ::setenv("LUCENT_NO_FACE_REGIONS", "1", 1);
        const ChordTracer traced(r.solid_ptrs, r.cells.grid);
        ::unsetenv("LUCENT_NO_FACE_REGIONS");
        CHECK(faces.flat_faces() == 12);
        CHECK(traced.flat_faces() == 0);
        std::vector<Vec3> points;
        for (const Cell& c : r.cells.cells) points.push_back(c.point);
        const size_t m = points.size();
        std::vector<double> fan(m), fan_traced(m);
        size_t in_face = 0, answered = 0, answered_traced = 0, differ = 0, fan_differ = 0;
        double worst = 0.0;
        for (size_t j = 0; j < m; j += 7) {
            answered += faces.fan(points[j], points.data(), m, false, fan.data());
            answered_traced += traced.fan(points[j], points.data(), m, false, fan_traced.data());
            for (size_t i = 0; i < m; ++i) {
                const Vec3& a = points[j];
                const Vec3& b = points[i];
                for (size_t ax = 0; ax < 3; ++ax) in_face += a[ax] == b[ax] && (a[ax] == 0 || a[ax] == 10);
                const double err = std::fabs(fan[i] - fan_traced[i]);
                worst = std::max(worst, err);
                differ += err > 1e-12 * length(sub(b, a));
                if (i % 5 == 0) {
                    double one = 0.0;
                    faces.thickness(a, b, false, &one);
                    fan_differ += one != fan[i];
                }
            }
        }
        CAPTURE(worst, answered);
        CHECK(in_face > 1000);
        CHECK(answered > 1000);  // the faces answered them, not the traversal
        CHECK(answered_traced == 0);
        CHECK(differ == 0);
        CHECK(fan_differ == 0);
        // Endpoints a few lattice steps off the top face's plane (inside and
        // outside the tolerance of four) and a step or two past its edge, in
        // its plane (in the side's then, not the top's): the same again.
        const double step = faces.surface_tolerance() / 4.0;
        std::vector<Vec3> near;
        std::vector<std::array<double, 2>> spots;
        for (double x : {0.5, 3.3, 7.1, 9.9})
            for (double y : {0.5, 5.2, 9.7}) spots.push_back({x, y});
        for (double k : {-2.0, -1.0, 0.0, 1.0, 2.0})
            for (double y : {2.5, 6.5}) spots.push_back({10.0 + k * step, y});
        for (const auto& xy : spots)
            for (double k : {-5.0, -4.0, -3.0, -1.0, 0.0, 1.0, 2.0, 4.0, 5.0}) near.push_back({xy[0], xy[1], 10.0 + k * step});
        const size_t n = near.size();
        std::vector<double> a(n), b(n);
        size_t near_answered = 0, near_differ = 0;
        for (size_t j = 0; j < n; ++j) {
            near_answered += faces.fan(near[j], near.data(), n, false, a.data());
            traced.fan(near[j], near.data(), n, false, b.data());
            for (size_t i = 0; i < n; ++i) near_differ += std::fabs(a[i] - b[i]) > 1e-12 * length(sub(near[i], near[j]));
        }
        CAPTURE(near_answered);
        CHECK(near_answered > 1000);
        CHECK(near_differ == 0);
    }
    // Two media stacked (A below, B above, sharing the plane z = 2, its
    // sides coplanar in pairs): the tables of exact_chords (end clearances,
    // all threads), per medium and merged, with the faces and traced.
    {
        std::vector<std::array<int, 3>> below, above;
        for (int x = 0; x < 4; ++x)
            for (int y = 0; y < 4; ++y)
                for (int z = 0; z < 2; ++z) {
                    below.push_back({x, y, z});
                    above.push_back({x, y, z + 2});
                }
        Primitive pa, pb;
        add_unit_cubes(pa, below);
        add_unit_cubes(pb, above);
        const CellsResult r = cells_of(scene_of_media({pa, pb}), 10);
        REQUIRE(r.solids.size() == 2);
        for (bool merged : {false, true}) {
            ChordsJob job;
            job.merge_media = merged;
            const ChordTable faces = exact_chords(r.solid_ptrs, r.cells, job);
            ::setenv("LUCENT_NO_FACE_REGIONS", "1", 1);
            const ChordTable traced = exact_chords(r.solid_ptrs, r.cells, job);
            ::unsetenv("LUCENT_NO_FACE_REGIONS");
            REQUIRE(faces.thickness.size() == traced.thickness.size());
            size_t differ = 0;
            for (size_t c = 0; c < faces.thickness.size(); ++c)
                for (size_t k = 0; k < faces.thickness[c].size(); ++k)
                    differ += std::fabs(faces.thickness[c][k] - traced.thickness[c][k]) > 1e-6 * diagonal(r);
            CAPTURE(merged);
            CHECK(differ == 0);
        }
    }
    // An L-shaped block (its top and bottom faces not convex: no flat face)
    // and, beside it across a gap of one, a box whose top is in the same
    // plane (a face of its own): chords between points on the tops are in
    // that plane, over the faces or not, and equal the exact length inside
    // the cubes.
    std::vector<std::array<int, 3>> cubes;
    for (int x = 0; x < 4; ++x)
        for (int y = 0; y < 4; ++y)
            for (int z = 0; z < 3; ++z)
                if (x < 2 || y < 2) cubes.push_back({x, y, z});
    for (int x = 5; x < 8; ++x)
        for (int y = 0; y < 3; ++y)
            for (int z = 0; z < 3; ++z) cubes.push_back({x, y, z});
    Primitive p;
    add_unit_cubes(p, cubes);
    const CellsResult r = cells_of(scene_of_media({p}), 12);
    const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
    // Flat faces: the L's six sides (each at least 3 wide, wider than two
    // voxels) and the box's six; not the L's top and bottom.
    CHECK(tracer.flat_faces() == 12);
    const double tol = 1e-7 * diagonal(r);
    std::vector<Vec3> top;
    for (int x = 0; x < 8; ++x)
        for (int y = 0; y < 4; ++y)
            for (double fx : {0.25, 0.5})
                for (double fy : {0.25, 0.75}) top.push_back({x + fx, y + fy, 3.0});
    const size_t n = top.size();
    std::vector<double> fan(n);
    size_t wrong = 0, partial = 0;
    for (size_t j = 0; j < n; ++j) {
        tracer.fan(top[j], top.data(), n, false, fan.data());
        for (size_t i = 0; i < n; ++i) {
            const double want = unit_cubes_length(top[j], top[i], cubes);
            wrong += std::fabs(fan[i] - want) > tol;
            partial += want > 0.0 && want < length(sub(top[i], top[j])) - 1e-9;
        }
    }
    CHECK(partial > 500);  // chords leaving the faces they start in
    CHECK(wrong == 0);
}

// A prism over a regular polygon of `corners` corners of radius r about
// the z axis, from z = z0 to z1, beside x = cx: its caps fans of
// triangles about their centres (one flat face each, of `corners`
// corners), its sides quads of two triangles.
Primitive polygon_prism(int corners, double r, double cx, double z0, double z1) {
    Primitive p;
    const auto at = [&](int i, double z) {
        const double a = 2.0 * M_PI * double(i % corners) / double(corners);
        return Vec3{cx + r * std::cos(a), r * std::sin(a), z};
    };
    const uint32_t bottom = 0, top = 1;
    p.positions.push_back({cx, 0.0, z0});
    p.positions.push_back({cx, 0.0, z1});
    for (int i = 0; i < corners; ++i) {
        p.positions.push_back(at(i, z0));
        p.positions.push_back(at(i, z1));
    }
    const auto low = [&](int i) { return uint32_t(2 + 2 * (i % corners)); };
    const auto high = [&](int i) { return uint32_t(3 + 2 * (i % corners)); };
    for (int i = 0; i < corners; ++i) {
        for (uint32_t v : {top, high(i), high(i + 1)}) p.indices.push_back(v);     // faces +z
        for (uint32_t v : {bottom, low(i + 1), low(i)}) p.indices.push_back(v);    // faces -z
        for (uint32_t v : {low(i), low(i + 1), high(i + 1)}) p.indices.push_back(v);  // outward
        for (uint32_t v : {low(i), high(i + 1), high(i)}) p.indices.push_back(v);
    }
    return p;
}

TEST_CASE("flat faces of many corners answer their chords as the traversal does alone and beside another medium", "[chords][extremes]") {
    // A 200-gon prism: its caps are flat faces (the test of a point against
    // one bisects its corners). Endpoints: the top cap's corners (exactly
    // on its boundary), points well inside it, and points in its plane just
    // outside each of its sides (not over the face), so every side's test,
    // the first and last sides' from the bisection's corner 0 among them,
    // decides some. Every chord between two of the
    // first two kinds lies in the cap all the way.
    const int corners = 200;
    const double r = 5.0, z1 = 4.0;
    std::vector<Vec3> points;
    size_t over = 0;
    for (int i = 0; i < corners; ++i) {
        const double a = 2.0 * M_PI * double(i) / double(corners);
        points.push_back({r * std::cos(a), r * std::sin(a), z1});
        ++over;
    }
    for (double f : {0.1, 0.3, 0.6, 0.9})
        for (int k = 0; k < 7; ++k) {
            const double a = 0.37 + 2.0 * M_PI * k / 7.0;
            points.push_back({f * r * std::cos(a), f * r * std::sin(a), z1});
            ++over;
        }
    for (int k = 0; k < corners; ++k) {
        // Beyond each side, 1e-3 past its middle in the plane.
        const double a = 2.0 * M_PI * (double(k) + 0.5) / double(corners);
        const double apothem = r * std::cos(M_PI / corners);
        points.push_back({(apothem + 1e-3) * std::cos(a), (apothem + 1e-3) * std::sin(a), z1});
    }
    const size_t n = points.size();
    for (bool second_medium : {false, true}) {
        std::vector<Primitive> prims{polygon_prism(corners, r, 0.0, 0.0, z1)};
        // A box beside it, a medium of its own: the chords in the cap then
        // lie in a face of one medium only, which the faces answer for it
        // while the traversal answers for the other.
        if (second_medium) add_box(prims.emplace_back(), {7.0, -2.0, 0.0}, {10.0, 2.0, 5.0}, false);
        const CellsResult r24 = cells_of(scene_of_media(prims), 24);
        REQUIRE(r24.solids.size() == prims.size());
        const ChordTracer faces(r24.solid_ptrs, r24.cells.grid);
        ::setenv("LUCENT_NO_FACE_REGIONS", "1", 1);
        const ChordTracer traced(r24.solid_ptrs, r24.cells.grid);
        ::unsetenv("LUCENT_NO_FACE_REGIONS");
        // The caps, the sides (4 wide, above the least width of two
        // voxels), and the box's six.
        CHECK(faces.flat_faces() == size_t(corners) + 2 + (second_medium ? 6 : 0));
        CHECK(traced.flat_faces() == 0);
        const size_t media = prims.size();
        std::vector<double> a(n * media), b(n * media);
        size_t answered = 0, differ = 0, full = 0, merged_answered = 0;
        for (size_t j = 0; j < n; ++j) {
            merged_answered += faces.fan(points[j], points.data(), n, true, a.data());
            answered += faces.fan(points[j], points.data(), n, false, a.data());
            traced.fan(points[j], points.data(), n, false, b.data());
            for (size_t i = 0; i < n; ++i) {
                const double len = length(sub(points[i], points[j]));
                for (size_t m = 0; m < media; ++m) differ += std::fabs(a[i * media + m] - b[i * media + m]) > 1e-12 * len;
                full += i != j && a[i * media] == len && i < over && j < over;
            }
        }
        // The cells' own points, every 5th fan.
        std::vector<Vec3> cells;
        for (const Cell& c : r24.cells.cells) cells.push_back(c.point);
        const size_t m = cells.size();
        std::vector<double> ca(m * media), cb(m * media);
        size_t cell_differ = 0, cell_answered = 0;
        for (size_t j = 0; j < m; j += 5) {
            cell_answered += faces.fan(cells[j], cells.data(), m, false, ca.data());
            traced.fan(cells[j], cells.data(), m, false, cb.data());
            for (size_t i = 0; i < m * media; ++i)
                cell_differ += std::fabs(ca[i] - cb[i]) > 1e-12 * length(sub(cells[i / media], cells[j]));
        }
        CAPTURE(second_medium, answered, cell_answered);
        CHECK(differ == 0);
        CHECK(cell_differ == 0);
        CHECK(full == over * (over - 1));
        // Every chord over the cap is answered by the face, and no other
        // (merged, or with the prism alone); per medium beside the box,
        // none is without a traversal, for the box's sake.
        CHECK(merged_answered == over * (over - 1));
        CHECK(answered == (second_medium ? 0 : over * (over - 1)));
        CHECK((cell_answered > 1000) == !second_medium);
    }
}

TEST_CASE("a chord in a face of one medium gives the other media the bits of the traversal", "[chords][media]") {
    // A, a 4^3 box, and B, a 2^3 box over A's top corner, both tiled in
    // unit squares. Chords between points over A's top, in its plane or
    // up to three lattice steps off it (within the tolerance), lie in A's
    // face all the way: A's thickness is their length, found without A's
    // pieces in the face. Those through B's corner of the top cross B,
    // and those from above the plane to below it (or back) also cross A,
    // inside B: B's piece is split at A's crossing. B's thickness must be
    // what tracing every medium gives, to the bit: B's pieces are summed
    // as a union, as with A's pieces present (the union merges touching
    // pieces, which plain sums would not).
    Primitive a, b;
    add_tiled_box(a, 0, 4, false);
    add_tiled_box(b, 3, 5, false);
    const CellsResult r = cells_of(scene_of_media({a, b}), 20);
    REQUIRE(r.solids.size() == 2);
    const ChordTracer faces(r.solid_ptrs, r.cells.grid);
    ::setenv("LUCENT_NO_FACE_REGIONS", "1", 1);
    const ChordTracer traced(r.solid_ptrs, r.cells.grid);
    ::unsetenv("LUCENT_NO_FACE_REGIONS");
    const double step = faces.surface_tolerance() / 4.0;
    std::vector<Vec3> points;
    int k = 0;
    for (double x : {0.3, 1.1, 2.2, 3.3, 3.45, 3.8})
        for (double y : {0.4, 1.7, 2.9, 3.2, 3.6, 3.9}) points.push_back({x, y, 4.0 + double(k++ % 7 - 3) * step});
    const size_t n = points.size();
    std::vector<double> fa(2 * n), fb(2 * n);
    size_t answered = 0, a_full = 0, a_differ = 0, b_differ = 0, b_nonzero = 0;
    for (size_t j = 0; j < n; ++j) {
        answered += faces.fan(points[j], points.data(), n, false, fa.data());
        traced.fan(points[j], points.data(), n, false, fb.data());
        for (size_t i = 0; i < n; ++i) {
            const double len = length(sub(points[i], points[j]));
            a_full += i != j && fa[2 * i] == len;
            a_differ += std::fabs(fa[2 * i] - fb[2 * i]) > 1e-12 * len;
            b_differ += fa[2 * i + 1] != fb[2 * i + 1];
            b_nonzero += fb[2 * i + 1] > 0.0;
        }
    }
    CAPTURE(answered, a_full, b_nonzero);
    CHECK(answered == 0);  // none is in a face of both media
    CHECK(a_full == n * (n - 1));
    CHECK(b_nonzero > 200);
    CHECK(a_differ == 0);
    CHECK(b_differ == 0);
}

TEST_CASE("a chord starting within the tolerance of a face's plane crosses that plane's other triangles", "[chords][extremes]") {
    // The box in box's top (z = 10, unit squares): chords from a point one
    // to three lattice steps off it (within the in-plane tolerance of
    // four) to one well off it on the other side, and back. Such a chord
    // crosses the plane a unit or so away, in a triangle its start does
    // not lie over; the part on the box's side of the plane is inside. And
    // from a point exactly in it, down into the box at a shallow angle:
    // inside all the way, under the face's other triangles, which a leaf
    // visit skips for such an origin once (the origin off them), but not
    // the one the origin lies on. The snapping moves each end by half a
    // step at most, which moves where the chord crosses by at most that
    // much of its height: the bound.
    const Primitive box = tiled_box_in_box();
    const CellsResult r = cells_of(scene_of_media({box}), 12);
    const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
    const double step = tracer.surface_tolerance() / 4.0;
    size_t crossing_checked = 0, wrong = 0, crossing = 0;
    double worst = 0.0;
    for (const auto& xy : std::vector<std::array<double, 4>>{{2.3, 4.6, 3.1, 2.2}, {8.7, 1.4, -3.3, 4.1}, {5.05, 5.05, 0.9, -0.7}})
        for (double near : {-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0})
            for (double far : {6.0, 9.0, 40.0, 1000.0})
                for (bool reverse : {false, true}) {
                    // near and far on opposite sides of the plane (below
                    // it, into the box, from a start exactly in it).
                    const double far_off = near > 0 ? -far : near < 0 ? far : -far;
                    Vec3 p{xy[0], xy[1], 10.0 + near * step};
                    Vec3 q{xy[0] + xy[2], xy[1] + xy[3], 10.0 + far_off * step};
                    if (reverse) std::swap(p, q);
                    const double want = box_length(p, q, {0, 0, 0}, {10, 10, 10}, false);
                    const double len = length(sub(q, p));
                    double got = 0.0;
                    tracer.thickness(p, q, false, &got);
                    const double bound = len / (std::fabs(near) + far) + 1e-12 * len;
                    worst = std::max(worst, std::fabs(got - want) / bound);
                    wrong += !(std::fabs(got - want) <= bound);
                    if (near != 0.0) {
                        crossing += want > 0.0 && want < len;
                        ++crossing_checked;
                    }
                }
    CAPTURE(crossing_checked, worst);
    CHECK(crossing == crossing_checked);
    CHECK(wrong == 0);
}

TEST_CASE("exact chords: cube-cavity equals the cube's length minus the cavity's, within the tessellation", "[chords]") {
    const CellsResult r = cells_of(make_sample("cube-cavity"), 25);
    const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
    // The cavity polyhedron lies between the balls of radius r_in (its
    // faces' nearest distance to the centre) and 0.3 (its vertices).
    const Solid& s = *r.solid_ptrs[0];
    double r_in = 0.3;
    for (const auto& t : s.triangles) {
        const Vec3 &A = s.points[t[0]], &B = s.points[t[1]], &C = s.points[t[2]];
        if (std::fabs(A[0]) == 0.5 || std::fabs(A[1]) == 0.5 || std::fabs(A[2]) == 0.5) continue;  // a cube face
        const Vec3 n = cross(sub(B, A), sub(C, A));
        const double nl = length(n);
        if (nl > 0) r_in = std::min(r_in, std::fabs(dot(n, A)) / nl);
    }
    REQUIRE(r_in > 0.29);
    const auto& cells = r.cells.cells;
    const double tol = 1e-7 * diagonal(r);
    size_t chords = 0, outside = 0;
    for (auto ep : {Endpoints::surface, Endpoints::centre})
        for (size_t j = 0; j < cells.size(); ++j)
            for (size_t i = 0; i < j; i += 5) {
                const Vec3& a = cells[i].endpoint(ep);
                const Vec3& b = cells[j].endpoint(ep);
                // Closed, and a little wider: cells' points on a face can be an
                // ulp off it (0.5 + 1.1e-16), and a chord along the face counts.
                const double w = 0.5 + 1e-12;
                const double cube = box_length(a, b, {-w, -w, -w}, {w, w, w}, false);
                const double most = cube - ball_length(a, b, r_in), least = cube - ball_length(a, b, 0.3);
                double got = 0.0;
                tracer.thickness(a, b, false, &got);
                ++chords;
                outside += got > most + tol || got < least - tol;
            }
    CAPTURE(chords);
    CHECK(outside == 0);
}

TEST_CASE("exact chords: torus equals the analytic torus-line length, within the tessellation", "[chords]") {
    const CellsResult r = cells_of(make_sample("torus"), 60);
    const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
    // How far the tessellated surface strays from the torus (R 1, r 0.4):
    // largest at triangle centroids and edge midpoints.
    const Solid& s = *r.solid_ptrs[0];
    double dev = 0.0;
    auto tube = [](const Vec3& x) { return std::hypot(std::hypot(x[0], x[1]) - 1.0, x[2]); };
    for (const auto& t : s.triangles) {
        const Vec3 &A = s.points[t[0]], &B = s.points[t[1]], &C = s.points[t[2]];
        for (const Vec3& x : {mul(add(add(A, B), C), 1.0 / 3.0), mul(add(A, B), 0.5), mul(add(B, C), 0.5), mul(add(C, A), 0.5)})
            dev = std::max(dev, std::fabs(tube(x) - 0.4));
    }
    dev *= 1.5;
    REQUIRE(dev < 0.01);
    const auto& cells = r.cells.cells;
    const double tol = 1e-7 * diagonal(r);
    std::mt19937_64 rng(7);
    size_t outside = 0;
    const size_t chords = 4000;
    for (size_t k = 0; k < chords; ++k) {
        const Vec3& a = cells[rng() % cells.size()].point;
        const Vec3& b = cells[rng() % cells.size()].point;
        double got = 0.0;
        tracer.thickness(a, b, false, &got);
        const double most = torus_length(a, b, 1.0, 0.4 + dev), least = torus_length(a, b, 1.0, 0.4 - dev);
        outside += got > most + tol || got < least - tol;
    }
    CHECK(outside == 0);
}

TEST_CASE("exact chords agree with the CGAL reference engine, degenerate chords included", "[chords][extremes]") {
    struct Case {
        const char* name;
        Scene scene;
        uint32_t n;
    };
    const Primitive box = tiled_box_in_box();
    std::vector<Case> cases;
    cases.push_back({"box-in-box", scene_of_media({box}), 12});
    cases.push_back({"cube-cavity", make_sample("cube-cavity"), 25});
    cases.push_back({"torus", make_sample("torus"), 40});
    cases.push_back({"bottle", make_sample("bottle"), 32});
    for (const Case& c : cases) {
        const CellsResult r = cells_of(c.scene, c.n);
        const ChordTracer fast(r.solid_ptrs, r.cells.grid);
        const ReferenceChordTracer reference(r.solid_ptrs, fast.surface_tolerance());
        const double tol = 1e-6 * diagonal(r);
        const auto& cells = r.cells.cells;
        std::mt19937_64 rng(11);
        size_t chords = 0, differ = 0;
        double worst = 0.0;
        for (auto ep : {Endpoints::surface, Endpoints::centre})
            for (bool merged : {false, true})
                for (size_t k = 0; k < 600; ++k) {
                    const Vec3& a = cells[rng() % cells.size()].endpoint(ep);
                    const Vec3& b = cells[rng() % cells.size()].endpoint(ep);
                    double x[8] = {}, y[8] = {};
                    fast.thickness(a, b, merged, x);
                    reference.thickness(a, b, merged, y);
                    for (size_t m = 0; m < (merged ? 1 : r.solids.size()); ++m) {
                        const double e = std::fabs(x[m] - y[m]);
                        worst = std::max(worst, e);
                        differ += e > tol;
                    }
                    ++chords;
                }
        CAPTURE(c.name, chords, worst, tol);
        CHECK(differ == 0);
    }
}

TEST_CASE("exact chord table: zero diagonal, within the chord's length, same for 1, 2 and 8 threads", "[chords]") {
    const CellsResult r = cells_of(make_sample("bottle"), 20);
    ChordsJob job;
    const ChordTable t = exact_chords(r.solid_ptrs, r.cells, job);
    REQUIRE(t.thickness.size() == 2);
    const auto& cells = r.cells.cells;
    size_t over = 0, negative = 0;
    for (uint32_t j = 0; j < t.cell_count; ++j) {
        CHECK(t.thickness[0][packed_index(j, j)] == 0.0f);
        for (uint32_t i = 0; i < j; ++i) {
            const double len = length(sub(cells[i].point, cells[j].point));
            const double g = t.thickness[0][packed_index(i, j)], l = t.thickness[1][packed_index(i, j)];
            negative += g < 0 || l < 0;
            // Glass and liquid share only their coincident faces.
            over += g + l > len * (1 + 1e-6) + 1e-9;
        }
    }
    CHECK(negative == 0);
    CHECK(over == 0);
    job.merge_media = true;
    const ChordTable merged = exact_chords(r.solid_ptrs, r.cells, job);
    size_t differ = 0;
    for (uint64_t k = 0; k < packed_count(t.cell_count); ++k)
        differ += std::fabs(merged.thickness[0][k] - (t.thickness[0][k] + t.thickness[1][k])) > 1e-5f;
    CHECK(differ == 0);
    job.merge_media = false;
    for (size_t threads : {1, 2, 8}) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        CHECK(exact_chords(r.solid_ptrs, r.cells, job).thickness == t.thickness);
    }
}

TEST_CASE("exact chords are symmetric in their endpoints and zero for a point", "[chords]") {
    const CellsResult r = cells_of(make_sample("torus"), 30);
    const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
    const auto& cells = r.cells.cells;
    std::mt19937_64 rng(3);
    double worst = 0.0;
    for (size_t k = 0; k < 3000; ++k) {
        const Vec3& a = cells[rng() % cells.size()].point;
        const Vec3& b = cells[rng() % cells.size()].centre;
        double x = 0.0, y = 0.0;
        tracer.thickness(a, b, false, &x);
        tracer.thickness(b, a, false, &y);
        worst = std::max(worst, std::fabs(x - y));
    }
    CHECK(worst <= 1e-12);
    double z = 1.0;
    tracer.thickness(cells[0].point, cells[0].point, false, &z);
    CHECK(z == 0.0);
}

TEST_CASE("the voxel engine converges to the exact engine as the resolution grows", "[chords]") {
    double last = INFINITY;
    for (uint32_t n : {12u, 24u, 48u}) {
        const CellsResult r = cells_of(make_sample("cube-cavity"), n);
        const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
        const auto& cells = r.cells.cells;
        const auto& inside = r.voxels.inside[0];
        double sum = 0.0;
        size_t count = 0;
        std::mt19937_64 rng(5);
        for (size_t k = 0; k < 4000; ++k) {
            const Vec3& a = cells[rng() % cells.size()].centre;
            const Vec3& b = cells[rng() % cells.size()].centre;
            double exact = 0.0;
            tracer.thickness(a, b, false, &exact);
            sum += std::fabs(voxel_segment_length(r.voxels.grid, inside, 1, a, b) - exact);
            ++count;
        }
        const double mean = sum / double(count);
        CAPTURE(n, mean, last);
        CHECK(mean < 0.8 * last);
        last = mean;
    }
}

TEST_CASE("a fan of chords gives what its chords give one by one, to the bit", "[chords]") {
    const CellsResult r = cells_of(make_sample("bottle"), 24);
    const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
    std::vector<Vec3> points;
    for (const Cell& c : r.cells.cells) points.push_back(c.point);
    const size_t m = points.size(), media = tracer.media();
    std::vector<double> fan(m * media);
    size_t differ = 0;
    for (size_t j : {size_t(0), m / 3, m - 1}) {
        tracer.fan(points[j], points.data(), m, false, fan.data());
        for (size_t i = 0; i < m; ++i) {
            double one[2] = {};
            tracer.thickness(points[j], points[i], false, one);
            for (size_t c = 0; c < media; ++c) differ += one[c] != fan[i * media + c];
        }
    }
    CHECK(differ == 0);
}

TEST_CASE("the hull triangles are the cube's sides of the cube-cavity and none of its cavity", "[chords]") {
    // ChordTracer splits off the triangles in a face of the convex hull of
    // every vertex (hull_face_triangles()). On the cube-cavity those are
    // the cube's sides, counted here independently: the triangles whose
    // three vertices share the least or the greatest coordinate on an axis.
    // A convex mesh (every triangle on the hull) is not split.
    const CellsResult r = cells_of(make_sample("cube-cavity"), 12);
    REQUIRE(r.solid_ptrs.size() == 1);
    const Solid& solid = *r.solid_ptrs[0];
    Vec3 lo = solid.points[0], hi = solid.points[0];
    for (const Vec3& p : solid.points)
        for (size_t a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], p[a]);
            hi[a] = std::max(hi[a], p[a]);
        }
    size_t sides = 0;
    for (const auto& t : solid.triangles) {
        bool on_side = false;
        for (size_t a = 0; a < 3; ++a) {
            bool all_lo = true, all_hi = true;
            for (uint32_t v : t) {
                all_lo &= solid.points[v][a] == lo[a];
                all_hi &= solid.points[v][a] == hi[a];
            }
            on_side |= all_lo || all_hi;
        }
        sides += on_side;
    }
    const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
    CAPTURE(solid.triangles.size());
    CHECK(sides > 0);
    CHECK(sides < solid.triangles.size());
    CHECK(tracer.hull_triangles() == sides);

    Primitive block;
    add_box(block, {0, 0, 0}, {1, 2, 3}, false);
    const CellsResult box = cells_of(scene_of_media({block}), 8);
    const ChordTracer convex(box.solid_ptrs, box.cells.grid);
    CHECK(convex.hull_triangles() == 0);
}

TEST_CASE("columns traced a block of targets at a time give the bits of fans traced column by column", "[chords]") {
    // ChordTracer::columns() keeps each origin's prepared state while it
    // traces a block of origins a target block at a time; blocks start and
    // end anywhere (odd sizes, past the target block of 256), and a box in
    // box has chords answered in flat faces. Given the points' hull sides
    // (ChordTracer::hull_sides()), most chords skip the hull triangles'
    // part of the hierarchy and test the few the origin lies on: the same
    // bits again, on surface points (a step off their planes, either side,
    // or on them) and voxel centres (beyond the hull's planes). Without the
    // flat faces, the box's chords along its sides are traced (both ends
    // near one hull plane: they search the hull part, for their pieces in
    // the plane).
    const Primitive boxes = tiled_box_in_box();
    struct Case {
        const char* name;
        Scene scene;
        uint32_t n;
        Endpoints endpoints;
        bool faces;
    };
    std::vector<Case> cases;
    cases.push_back({"bottle", make_sample("bottle"), 24, Endpoints::surface, true});
    cases.push_back({"box in box", scene_of_media({boxes}), 12, Endpoints::surface, true});
    cases.push_back({"box in box, no flat faces", scene_of_media({boxes}), 12, Endpoints::surface, false});
    cases.push_back({"box in box, centres", scene_of_media({boxes}), 12, Endpoints::centre, true});
    cases.push_back({"cube-cavity", make_sample("cube-cavity"), 12, Endpoints::surface, true});
    for (const Case& c : cases) {
        const CellsResult r = cells_of(c.scene, c.n);
        if (!c.faces) ::setenv("LUCENT_NO_FACE_REGIONS", "1", 1);
        const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
        ::unsetenv("LUCENT_NO_FACE_REGIONS");
        std::vector<Vec3> points;
        for (const Cell& cell : r.cells.cells) points.push_back(cell.endpoint(c.endpoints));
        const uint32_t m = uint32_t(points.size());
        REQUIRE(m > 500);
        const std::vector<float> clearances = tracer.end_clearances(points.data(), m);
        const ChordTracer::HullSides hull_sides = tracer.hull_sides(points.data(), m);
        // The hull is split off and some points are not beyond a plane
        // (their chords skip the hull part): both ways are taken. Surface
        // points on the hull lie near planes (the voxel centres of the
        // cavity's cells near none).
        size_t beyond = 0;
        for (uint8_t b : hull_sides.beyond) beyond += b;
        CAPTURE(c.name, tracer.hull_triangles(), beyond, hull_sides.entries.size());
        REQUIRE(tracer.hull_triangles() > 0);
        if (c.endpoints == Endpoints::centre) CHECK(beyond > 0);
        CHECK(beyond < m);
        if (c.endpoints == Endpoints::surface) CHECK(hull_sides.entries.size() > m / 2);
        // Hull sides of fewer points than the columns are refused.
        const ChordTracer::HullSides short_sides = tracer.hull_sides(points.data(), m / 2);
        CHECK_THROWS_AS(tracer.columns(points.data(), nullptr, 0, m, false,
                                       [](uint32_t, uint32_t, uint32_t, const double*) {}, &short_sides),
                        Error);
        for (bool merged : {false, true}) {
            for (int mode : {0, 1, 2}) {
                // 0: no clearances, 1: clearances, 2: clearances and hull sides.
                const bool cleared = mode > 0;
                const ChordTracer::HullSides* hull = mode == 2 ? &hull_sides : nullptr;
                const size_t outputs = merged ? 1 : tracer.media();
                const float* clear = cleared ? clearances.data() : nullptr;
                // Each entry's value and how many times it was handed over.
                std::vector<double> got(packed_count(m) * outputs, -1.0);
                std::vector<uint8_t> times(packed_count(m));
                size_t outside = 0;
                const ChordTracer::ColumnSink sink = [&](uint32_t j, uint32_t i0, uint32_t count, const double* values) {
                    for (uint32_t k = 0; k < count; ++k) {
                        const uint32_t i = i0 + k;
                        if (j >= m || i >= j) {
                            ++outside;
                            continue;
                        }
                        ++times[packed_index(i, j)];
                        for (size_t ch = 0; ch < outputs; ++ch) got[packed_index(i, j) * outputs + ch] = values[k * outputs + ch];
                    }
                };
                // Blocks of 1, 7, 300 and the rest, in an order that is not
                // the columns'.
                const uint32_t cuts[] = {0, 1, 8, 308, m};
                for (size_t b : {3, 0, 2, 1})
                    tracer.columns(points.data(), clear, cuts[b], cuts[b + 1], merged, sink, hull);
                // Empty and reversed ranges hand over nothing.
                tracer.columns(points.data(), clear, 5, 5, merged, sink, hull);
                tracer.columns(points.data(), clear, 9, 2, merged, sink, hull);
                size_t differ = 0, not_once = 0;
                std::vector<double> fan(size_t(m) * outputs);
                for (uint32_t j = 0; j < m; ++j) {
                    tracer.fan(points[j], points.data(), j, merged, fan.data(), clear, clear ? clear[j] : 0.0f);
                    for (uint32_t i = 0; i < j; ++i) {
                        not_once += times[packed_index(i, j)] != 1;
                        for (size_t ch = 0; ch < outputs; ++ch)
                            differ += got[packed_index(i, j) * outputs + ch] != fan[size_t(i) * outputs + ch];
                    }
                }
                CAPTURE(merged, mode, m);
                CHECK(outside == 0);
                CHECK(not_once == 0);
                CHECK(differ == 0);
            }
        }
    }
}

TEST_CASE("the EXR export holds the full symmetric table in mesh units", "[chords]") {
    const CellsResult r = cells_of(make_sample("bottle"), 12);
    ChordsJob job;
    const ChordTable t = exact_chords(r.solid_ptrs, r.cells, job);
    const LutContent content = make_lut(r.cells, Endpoints::surface, t, 16, {"glass.outer", "liquid"});
    const std::vector<uint8_t> file = encode_lut(content);
    Lut lut;
    REQUIRE(lut_load(file.data(), file.size(), lut) == LutResult::ok);
    const std::string path = std::string(LUCENT_TEST_WORK_DIR) + "/chords-table.exr";
    write_lut_exr(lut, path);
    const std::vector<std::string> names = exr_channel_names(lut);
    CHECK(names == std::vector<std::string>{"glass_outer", "liquid"});
    Imf::InputFile in(path.c_str());
    const Imath::Box2i box = in.header().dataWindow();
    const int m = int(lut.cell_count());
    REQUIRE(box.max.x - box.min.x + 1 == m);
    REQUIRE(box.max.y - box.min.y + 1 == m);
    std::vector<float> pixels(size_t(m) * m * 2);
    Imf::FrameBuffer fb;
    for (int c = 0; c < 2; ++c)
        fb.insert(names[size_t(c)], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data() + size_t(c) * m * m),
                                               sizeof(float), sizeof(float) * size_t(m)));
    in.setFrameBuffer(fb);
    in.readPixels(box.min.y, box.max.y);
    size_t differ = 0, asymmetric = 0;
    for (int c = 0; c < 2; ++c)
        for (int y = 0; y < m; ++y)
            for (int x = 0; x < m; ++x) {
                const float v = pixels[size_t(c) * m * m + size_t(y) * m + size_t(x)];
                differ += v != float(lut.thickness(uint32_t(x), uint32_t(y), uint32_t(c)));
                asymmetric += v != pixels[size_t(c) * m * m + size_t(x) * m + size_t(y)];
            }
    CHECK(differ == 0);
    CHECK(asymmetric == 0);
}

TEST_CASE("exact chords do not depend on the mesh's scale or position (1e-6 to 1e6)", "[chords][extremes]") {
    const Scene base = make_sample("cube-cavity");
    const CellsResult r0 = cells_of(base, 12);
    const ChordTracer t0(r0.solid_ptrs, r0.cells.grid);
    for (double scale : {1e-6, 1e6}) {
        const CellsResult r = cells_of(lucent::test::scaled_copy(base, scale, 3.0), 12);
        REQUIRE(r.cells.cells.size() == r0.cells.cells.size());
        const ChordTracer t(r.solid_ptrs, r.cells.grid);
        const auto& c0 = r0.cells.cells;
        const auto& c = r.cells.cells;
        double worst = 0.0;
        for (size_t j = 0; j < c.size(); j += 3)
            for (size_t i = 0; i < j; i += 7) {
                double a = 0.0, b = 0.0;
                t0.thickness(c0[i].centre, c0[j].centre, false, &a);
                t.thickness(c[i].centre, c[j].centre, false, &b);
                worst = std::max(worst, std::fabs(b / scale - a));
            }
        CAPTURE(scale, worst);
        CHECK(worst <= 1e-6);
    }
}

TEST_CASE("fans given their targets' end clearances give the same bits on every kind of endpoint", "[chords][extremes]") {
    // The clearances only let the filter drop, early, the triangles at a
    // chord's end (crossed at t = 1 exactly), and the box tests start past
    // the origin's; a fan must not change. The box in box has faces tiled
    // in unit squares: chords in a face's plane, ends on vertices shared by
    // coplanar triangles.
    const Primitive boxes = tiled_box_in_box();
    struct Case {
        const char* name;
        Scene scene;
        uint32_t n;
        CellPoints cell_points;
        bool curved;  // crossings near the ends: overstated clearances show
        size_t stride = 13;  // fans of every stride-th cell
        bool fine = true;    // triangles finer than the voxels: most vertex cells have a clearance
    };
    std::vector<Case> cases;
    cases.push_back({"box in box", scene_of_media({boxes}), 12, CellPoints::vertex, false});
    cases.push_back({"torus", make_sample("torus"), 30, CellPoints::vertex, true});
    cases.push_back({"bottle", make_sample("bottle"), 24, CellPoints::vertex, true});
    cases.push_back({"bottle, nearest points", make_sample("bottle"), 24, CellPoints::nearest, false});
    // Two CGAL corpus meshes where chords in a triangle's plane reach its
    // vertex from outside it, touching it only there (a stress run over the
    // corpus found them: the in-plane clip gave a sliver of a rounding step
    // when the traversal visited that triangle, none when the end's box cut
    // left it out). Every fan.
    const std::string corpus = lucent::test::corpus_dir();
    REQUIRE(!corpus.empty());
    cases.push_back({"corpus u.off", load_scene(corpus + "/data/meshes/u.off"), 15, CellPoints::vertex, false, 1, false});
    cases.push_back({"corpus cheese.off, nearest points", load_scene(corpus + "/data/meshes/cheese.off"), 10, CellPoints::nearest,
                     false, 1, false});
    for (const Case& c : cases) {
        CellsJob job;
        job.resolution = c.n;
        job.cell_points = c.cell_points;
        const CellsResult r = run_to_cells(c.scene, job);
        const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
        for (auto ep : {Endpoints::surface, Endpoints::centre}) {
            std::vector<Vec3> points;
            for (const Cell& cell : r.cells.cells) points.push_back(cell.endpoint(ep));
            const std::vector<float> clearances = tracer.end_clearances(points.data(), points.size());
            size_t positive = 0;  // clear by more than a lattice step
            for (float x : clearances) positive += x > 1.0f;
            const size_t m = points.size(), media = tracer.media();
            std::vector<double> plain(m * media), cleared(m * media), inflated(m * media);
            std::vector<float> too_far(clearances);
            for (float& x : too_far) x *= 8.0f;
            size_t differ = 0, differ_inflated = 0;
            for (size_t j = 0; j < m; j += c.stride) {
                tracer.fan(points[j], points.data(), m, false, plain.data());
                tracer.fan(points[j], points.data(), m, false, cleared.data(), clearances.data(), clearances[j]);
                tracer.fan(points[j], points.data(), m, false, inflated.data(), too_far.data(), too_far[j]);
                for (size_t k = 0; k < m * media; ++k) {
                    differ += plain[k] != cleared[k];
                    differ_inflated += plain[k] != inflated[k];
                }
            }
            CAPTURE(c.name, ep == Endpoints::surface ? "surface" : "centre", m, positive, differ_inflated);
            CHECK(differ == 0);
            // Most ends are mesh vertices or voxel centres, clear of other
            // triangles (points inside faces are not).
            if (c.fine && (c.cell_points == CellPoints::vertex || ep == Endpoints::centre)) CHECK(double(positive) > 0.5 * double(m));
            // Clearances overstated eightfold drop real crossings on curved
            // surfaces: the case can tell a wrong clearance from a right one.
            if (c.curved) CHECK(differ_inflated > 0);
        }
    }
}

// One voxel whose lattice step is one mesh unit: a test's coordinates are
// the engine's lattice points.
static Grid unit_step_grid() {
    Grid grid;
    grid.dims = {1, 1, 1};
    grid.voxel_size = 0.9 * std::ldexp(1.0, 30);
    grid.origin = {-0.45 * std::ldexp(1.0, 30), -0.45 * std::ldexp(1.0, 30), -0.45 * std::ldexp(1.0, 30)};
    return grid;
}

TEST_CASE("the end clearance of a vertex next to a sliver face is a true lower bound", "[chords][extremes]") {
    // A closed tetrahedron whose face ABC is a sliver about two lattice
    // steps high, with D three steps from it (found by review: a closest-
    // point search in floating point put D 5e5 steps away, and the fan
    // given that clearance lost the crossing of ABC near its end).
    Solid s;
    const Vec3 A{-164418384, 36698035, -178116618}, B{-279344802, -11426283, -171540577},
        C{-191617970, 25308473, -176560271}, D{-211793718, 16860072, -175405822};
    s.points = {A, B, C, D};
    const Vec3 n = cross(sub(B, A), sub(C, A));
    if (dot(n, sub(D, A)) > 0)
        s.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
    else
        s.triangles = {{0, 1, 2}, {0, 3, 1}, {1, 3, 2}, {2, 3, 0}};
    const ChordTracer tracer({&s}, unit_step_grid());
    REQUIRE(tracer.surface_tolerance() == 4.0);
    const std::vector<Vec3> targets{D};
    const std::vector<float> clearance = tracer.end_clearances(targets.data(), 1);
    // Half of D's distance to the plane of ABC bounds the clearance from above.
    const double plane_distance = std::fabs(dot(n, sub(D, A))) / length(n);
    CAPTURE(clearance[0], plane_distance);
    CHECK(double(clearance[0]) <= 0.5 * plane_distance);
    const Vec3 P{-212460385, 19860072, -175405822};
    double plain = -1.0, cleared = -1.0, one = -1.0;
    tracer.fan(P, targets.data(), 1, true, &plain);
    tracer.fan(P, targets.data(), 1, true, &cleared, clearance.data());
    tracer.thickness(P, D, true, &one);
    CHECK(plain > 3.0);  // the chord runs about 3 steps inside
    CHECK(cleared == plain);
    CHECK(one == plain);
}

TEST_CASE("a chord ending at a vertex over a triangle in its plane keeps that piece with end clearances", "[chords][extremes]") {
    // A closed sheet of no volume: one triangle Q B C and its reverse, in the
    // plane z = 0. Every triangle has Q as a vertex, so no other triangle
    // bounds Q's clearance; the chord from P, in the same plane, runs over
    // the sheet from its far edge B C to Q, the last quarter of its length.
    // Ending the box tests short of that (Ray::t_end) would lose the piece
    // unless the far edge bounds the clearance too.
    Solid s;
    const double k = 1e6;  // lattice steps
    const Vec3 Q{0, 0, 0}, B{5 * k, -5 * k, 0}, C{5 * k, 5 * k, 0}, P{20 * k, 0, 0};
    s.points = {Q, B, C};
    s.triangles = {{0, 1, 2}, {0, 2, 1}};
    const ChordTracer tracer({&s}, unit_step_grid());
    REQUIRE(tracer.surface_tolerance() == 4.0);
    const std::vector<Vec3> points{Q, P};
    const std::vector<float> clearance = tracer.end_clearances(points.data(), 2);
    CAPTURE(clearance[0], clearance[1]);
    CHECK(double(clearance[0]) <= 0.5 * 5 * k);
    double plain = -1.0, cleared = -1.0, one = -1.0;
    tracer.fan(P, points.data(), 1, true, &plain);
    tracer.fan(P, points.data(), 1, true, &cleared, clearance.data(), clearance[1]);
    tracer.thickness(P, Q, true, &one);
    CHECK(std::fabs(plain - 5 * k) <= 8.0);  // over the sheet, within the in-plane tolerance
    CHECK(cleared == plain);
    CHECK(one == plain);
}

TEST_CASE("chords in a face's plane are clipped exactly along a shared diagonal and past a needle and when shorter than the clearances",
          "[chords][extremes]") {
    // Found by review. Lattice points are mesh units (unit_step_grid()).
    // One chord from P to Q: a fan without clearances, one with the ends'
    // clearances, and thickness().
    struct Three {
        double plain = -1.0, cleared = -1.0, one = -1.0;
    };
    auto three = [](const ChordTracer& tracer, const Vec3& P, const Vec3& Q) {
        Three r;
        const std::vector<Vec3> points{Q, P};
        const std::vector<float> clearance = tracer.end_clearances(points.data(), 2);
        tracer.fan(P, points.data(), 1, true, &r.plain);
        tracer.fan(P, points.data(), 1, true, &r.cleared, clearance.data(), clearance[1]);
        tracer.thickness(P, Q, true, &r.one);
        return r;
    };
    SECTION("a pyramid's base split along its diagonal: a chord in the base along it is inside all its length") {
        // The base (narrower than two of this grid's one voxel, so traced,
        // not taken as a flat face) holds P and Q within 1e-7 steps of the
        // diagonal V1 V2. In double the two triangles' bounds on that edge disagreed
        // by the products' rounding and left half the chord, or all of it,
        // outside.
        Solid s;
        const Vec3 V1{-380000011, -290000017, 0}, V2{390000023, 310000006, 0};
        const Vec3 X{370000001, -330000007, 0}, Y{-360000019, 320000011, 0}, apex{3, 5, -2e8};
        s.points = {V1, X, V2, Y, apex};
        s.triangles = {{0, 1, 2}, {0, 2, 3}, {1, 0, 4}, {2, 1, 4}, {3, 2, 4}, {0, 3, 4}};
        const ChordTracer tracer({&s}, unit_step_grid());
        const Vec3 P{-256914508, -194089236, 0};
        for (const Vec3& Q : {Vec3{-191078069, -142788115, 0}, Vec3{158141283, 129330859, 0}}) {
            const Three r = three(tracer, P, Q);
            const double chord = length(sub(Q, P));
            CAPTURE(chord, r.plain, r.cleared, r.one);
            CHECK(std::fabs(r.plain - chord) <= 1e-9 * chord);
            CHECK(r.cleared == r.plain);
            CHECK(r.one == r.plain);
        }
    }
    SECTION("a needle face at the chord's end, reached from outside it: no sliver") {
        // Face Q B A of a thin tetrahedron is a needle at Q (1e-5 rad) in
        // z = 0; the chord from P reaches Q in that plane, 1e-5 rad off the
        // needle, touching the solid only at Q. In double its edge A Q gave
        // t = 1 - 6.6e-12 (a piece of 0.0016 steps) when the traversal
        // visited the face, and nothing with the end's box cut.
        Solid s;
        const Vec3 Q{-100000007, -150000013, 0}, A{19999228, 10000561, 0}, B{19997628, 10001761, 0}, C{19999228, 10000561, 1e7};
        s.points = {Q, A, B, C};
        s.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
        const ChordTracer tracer({&s}, unit_step_grid());
        const Three r = three(tracer, Vec3{-243994318, -342004279, 0}, Q);
        CHECK(r.plain == 0.0);
        CHECK(r.cleared == 0.0);
        CHECK(r.one == 0.0);
    }
    SECTION("a chord shorter than its ends' clearances, in a sheet's plane within the tolerance") {
        // 1.4 steps long, 3.5 steps off the sheet's plane (the tolerance is
        // 4), both ends 1.12 steps clear: the box tests' start passed their
        // end, and no box was tested at all.
        Solid s;
        s.points = {{-1000, 0, 1000}, {1000, 0, -1000}, {-1000, 2000, -1000}};
        s.triangles = {{0, 1, 2}, {0, 2, 1}};
        const ChordTracer tracer({&s}, unit_step_grid());
        const Three r = three(tracer, Vec3{3, 0, 3}, Vec3{4, 0, 2});
        CHECK(r.plain == Approx(std::sqrt(2.0)));
        CHECK(r.cleared == r.plain);
        CHECK(r.one == r.plain);
    }
}

TEST_CASE("the AVX2 and baseline traversals give the same table to the bit", "[chords]") {
    // On a CPU without AVX2 both tracers take the baseline; the case then
    // only checks that LUCENT_NO_AVX2 changes nothing.
    const CellsResult r = cells_of(make_sample("bottle"), 20);
    const auto [wide, baseline] = with_and_without_avx2([&] { return exact_chords(r.solid_ptrs, r.cells, ChordsJob{}); });
    CHECK(wide.thickness == baseline.thickness);
}

TEST_CASE("voxel chords: the vector walk and the scalar walk and each chord alone give the same table to the bit",
          "[chords]") {
    // The bottle (two media, surface points) and the cube-cavity with centre
    // endpoints: chords between voxel centres run along voxel faces and
    // through edges and corners, where the walk's tie rule (x, then y, then
    // z) decides which voxel comes first. On a CPU without AVX2 the first
    // comparison is scalar against scalar.
    struct Case {
        const char* sample;
        uint32_t n;
        Endpoints endpoints;
        bool merged;
    };
    for (const Case& c : {Case{"bottle", 20, Endpoints::surface, false}, Case{"bottle", 20, Endpoints::surface, true},
                          Case{"cube-cavity", 12, Endpoints::centre, false}}) {
        CAPTURE(c.sample, c.n, c.merged);
        const CellsResult r = cells_of(make_sample(c.sample), c.n);
        ChordsJob job;
        job.endpoints = c.endpoints;
        job.merge_media = c.merged;
        const auto [wide, scalar] = with_and_without_avx2([&] { return voxel_chords(r.voxels, r.cells, job); });
        CHECK(wide.thickness == scalar.thickness);

        const std::vector<uint8_t> bits = voxel_medium_bits(r.voxels, c.merged);
        const auto& cells = r.cells.cells;
        size_t differ = 0, nonzero = 0, along_faces = 0;
        for (uint32_t j = 0; j < cells.size(); ++j)
            for (uint32_t i = 0; i < j; ++i) {
                const Vec3& p = cells[i].endpoint(c.endpoints);
                const Vec3& q = cells[j].endpoint(c.endpoints);
                along_faces += p[0] == q[0] || p[1] == q[1] || p[2] == q[2];
                for (size_t m = 0; m < wide.thickness.size(); ++m) {
                    const float alone = float(voxel_segment_length(r.voxels.grid, bits, uint8_t(1u << m), p, q));
                    const float table = wide.thickness[m][packed_index(i, j)];
                    differ += alone != table;
                    nonzero += table > 0.0f;
                }
            }
        CHECK(differ == 0);
        CHECK(nonzero > cells.size() * cells.size() / 8);
        if (c.endpoints == Endpoints::centre) CHECK(along_faces > cells.size() * 10);
    }
}

TEST_CASE("voxel walks on random grids of up to eight media: the vector walk's sums equal the scalar walk's in double",
          "[chords]") {
    // Random bits (media overlapping), points at voxel centres, on faces,
    // one ulp off a face, sharing coordinates (chords along an axis or a
    // face), repeated (no length) and anywhere; every column, both walks.
    std::mt19937_64 rng(41);
    size_t columns = 0, vector_columns[2] = {0, 0}, walked = 0, along_axis = 0, zero_length = 0;
    for (int trial = 0; trial < 24; ++trial) {
        Voxelization vox;
        vox.grid.origin = {double(int(rng() % 7)) - 3.0, 0.25, -1.0};
        vox.grid.voxel_size = trial % 3 == 0 ? 1.0 : trial % 3 == 1 ? 0.1 : 0.37;
        vox.grid.dims = {uint32_t(1 + rng() % 9), uint32_t(1 + rng() % 9), uint32_t(1 + rng() % 9)};
        vox.media = 1 + trial % 8;
        vox.inside.assign(vox.media, std::vector<uint8_t>(vox.grid.voxel_count()));
        for (auto& medium : vox.inside)
            for (auto& v : medium) v = rng() % 3 == 0;
        Cells cells;
        cells.grid = vox.grid;
        const uint32_t m = 2 + uint32_t(rng() % 40);
        for (uint32_t k = 0; k < m; ++k) {
            Cell cell;
            for (size_t a = 0; a < 3; ++a) {
                const double unit = double(rng() % (vox.grid.dims[a] * 4 + 1)) / 4.0;  // centres and faces
                double x = vox.grid.origin[a] + unit * vox.grid.voxel_size;
                if (rng() % 5 == 0) x = std::nextafter(x, rng() % 2 ? 1e9 : -1e9);
                if (rng() % 4 == 0)
                    x = vox.grid.origin[a] + double(rng() % 1000) / 1000.0 * vox.grid.dims[a] * vox.grid.voxel_size;
                cell.point[a] = x;
            }
            if (k > 0 && rng() % 6 == 0) cell.point = cells.cells[rng() % k].point;  // repeated, or one axis shared
            if (k > 0 && rng() % 6 == 0) cell.point[rng() % 3] = cells.cells[rng() % k].point[rng() % 3];
            if (k > 0 && rng() % 5 == 0) {  // two coordinates of another: a chord along an axis
                const Vec3& other = cells.cells[rng() % k].point;
                const size_t a = rng() % 3;
                cell.point[a] = other[a];
                cell.point[(a + 1) % 3] = other[(a + 1) % 3];
            }
            cell.centre = cell.point;
            cells.cells.push_back(cell);
        }
        for (uint32_t j = 0; j < m; ++j)
            for (uint32_t i = 0; i < j; ++i) {
                const Vec3 d = sub(cells.cells[i].point, cells.cells[j].point);
                along_axis += (d[0] == 0.0) + (d[1] == 0.0) + (d[2] == 0.0) == 2;
                zero_length += d[0] == 0.0 && d[1] == 0.0 && d[2] == 0.0;
            }
        for (bool merged : {false, true}) {
            ChordsJob job;
            job.merge_media = merged;
            for (uint32_t j = 0; j < m; ++j) {
                std::vector<double> scalar;
                REQUIRE(voxel_column_sums(vox, cells, job, j, 1, scalar));
                ++columns;
                walked += j;
                for (uint32_t lanes : {4u, 8u}) {
                    std::vector<double> vector;
                    if (!voxel_column_sums(vox, cells, job, j, lanes, vector)) continue;
                    ++vector_columns[lanes / 8];
                    REQUIRE(vector.size() == scalar.size());
                    // (Column 0 has no chords: memcmp may not take its null data.)
                    CAPTURE(lanes);
                    CHECK((scalar.empty() ||
                           std::memcmp(vector.data(), scalar.data(), scalar.size() * sizeof(double)) == 0));
                }
                // Each sum within [0, the chord's length].
                const size_t channels = merged ? 1 : vox.media;
                for (uint32_t i = 0; i < j; ++i) {
                    const double len = length(sub(cells.cells[i].point, cells.cells[j].point));
                    for (size_t c = 0; c < channels; ++c) {
                        CHECK(scalar[i * channels + c] >= 0.0);
                        CHECK(scalar[i * channels + c] <= len * (1 + 1e-12));
                    }
                }
            }
        }
    }
    CAPTURE(columns, vector_columns[0], vector_columns[1], walked, along_axis, zero_length);
    CHECK(walked > 5000);
    CHECK(along_axis > 50);
    CHECK(zero_length > 10);
    // Where a vector walk exists (GCC on x86-64 with AVX2, AVX-512), every
    // column took it.
    for (size_t w = 0; w < 2; ++w) {
        if (vector_columns[w] != 0) CHECK(vector_columns[w] == columns);
        else WARN((w == 0 ? "no AVX2" : "no AVX-512") << " walk in this build or on this CPU");
    }
}

TEST_CASE("voxel_segment_length: a mask of several media counts each voxel once and a start outside the grid gives no negative length",
          "[chords]") {
    Grid g;
    g.origin = {0.0, 0.0, 0.0};
    g.voxel_size = 1.0;
    g.dims = {4, 1, 1};
    const std::vector<uint8_t> bits = {3, 3, 0, 1};  // two media in the first two voxels
    CHECK(voxel_segment_length(g, bits, 3, {0.0, 0.5, 0.5}, {4.0, 0.5, 0.5}) == Approx(3.0));
    CHECK(voxel_segment_length(g, bits, 1, {0.0, 0.5, 0.5}, {4.0, 0.5, 0.5}) == Approx(3.0));
    CHECK(voxel_segment_length(g, bits, 2, {0.0, 0.5, 0.5}, {4.0, 0.5, 0.5}) == Approx(2.0));
    // Starting below the grid and moving away from it (the clamped voxel's
    // face is behind the start): nothing, not a negative length.
    CHECK(voxel_segment_length(g, bits, 3, {0.5, 0.5, -0.5}, {3.5, 0.5, -1.5}) == 0.0);
    const std::vector<uint8_t> short_bits(3, 1);
    CHECK_THROWS_AS(voxel_segment_length(g, short_bits, 1, {0.5, 0.5, 0.5}, {3.5, 0.5, 0.5}), Error);
}

TEST_CASE("two media: liquid filling the bottom of a hollow box, on its inner walls, each exact", "[chords][media][extremes]") {
    // A: the walls of a hollow box (outer [-1,1]^3, cavity [-0.75,0.75]^3).
    // B: a box filling the cavity's lower half, its faces coincident with
    // five of the cavity's (the bottle's liquid on the glass, with boxes).
    Primitive walls, liquid;
    add_box(walls, {-1, -1, -1}, {1, 1, 1}, false);
    add_box(walls, {-0.75, -0.75, -0.75}, {0.75, 0.75, 0.75}, true);
    add_box(liquid, {-0.75, -0.75, -0.75}, {0.75, 0.0, 0.75}, false);
    const CellsResult r = cells_of(scene_of_media({walls, liquid}), 16);
    REQUIRE(r.solids.size() == 2);
    const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
    // The engine is exact on its lattice (2^29 steps across the grid, whose
    // origin is not on 1/4): the shared faces move by under a step, which an
    // oblique chord sees as about 1e-8 here.
    const double tol = 1e-7 * diagonal(r);
    const double w = 1.0 + 1e-12, c = 0.75, e = 1e-12;
    const auto& cells = r.cells.cells;
    size_t chords = 0, wrong = 0, through_liquid = 0;
    for (auto ep : {Endpoints::surface, Endpoints::centre})
        for (size_t j = 0; j < cells.size(); ++j)
            for (size_t i = 0; i < j; i += 3) {
                const Vec3& a = cells[i].endpoint(ep);
                const Vec3& b = cells[j].endpoint(ep);
                // A is the closed outer box less the open cavity; B is closed.
                const double want_a = box_length(a, b, {-w, -w, -w}, {w, w, w}, false) -
                                      box_length(a, b, {-c + e, -c + e, -c + e}, {c - e, c - e, c - e}, true);
                const double want_b = box_length(a, b, {-c - e, -c - e, -c - e}, {c + e, e, c + e}, false);
                double got[2] = {0, 0}, merged = 0;
                tracer.thickness(a, b, false, got);
                tracer.thickness(a, b, true, &merged);
                ++chords;
                through_liquid += want_b > 0.1;
                wrong += std::fabs(got[0] - want_a) > tol || std::fabs(got[1] - want_b) > tol;
                // The union: both, less what they share (the coincident faces).
                wrong += merged > got[0] + got[1] + tol || merged < std::max(got[0], got[1]) - tol;
            }
    CAPTURE(chords, through_liquid);
    CHECK(through_liquid > chords / 20);
    CHECK(wrong == 0);
}

TEST_CASE("two media: a ball of B in a cube of A, sharing the cavity's faces, within the tessellation", "[chords][media]") {
    // The cube-cavity sample is A; B is its cavity polyhedron turned outward.
    Scene scene = make_sample("cube-cavity");
    REQUIRE(scene.meshes[0].primitives.size() == 1);
    Primitive ball = scene.meshes[0].primitives[0];
    Primitive& cube = scene.meshes[0].primitives[0];
    std::vector<uint32_t> kept;
    for (size_t t = 0; t + 2 < cube.indices.size(); t += 3) {
        const Vec3& v = cube.positions[cube.indices[t]];
        const bool on_cube = std::fabs(v[0]) == 0.5 || std::fabs(v[1]) == 0.5 || std::fabs(v[2]) == 0.5;
        if (on_cube) continue;
        kept.insert(kept.end(), {cube.indices[t], cube.indices[t + 2], cube.indices[t + 1]});  // flipped: outward
    }
    ball.indices = kept;
    Material b;
    b.name = "ball";
    b.has_volume = true;
    scene.materials.push_back(b);
    ball.material = int(scene.materials.size() - 1);
    ball.source_index = 1;
    scene.meshes[0].primitives.push_back(ball);
    const CellsResult r = cells_of(scene, 20);
    REQUIRE(r.solids.size() == 2);
    const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
    // The polyhedron lies between the balls of radius r_in (its faces'
    // nearest distance to the centre) and 0.3 (its vertices).
    const Solid& bs = *r.solid_ptrs[1];
    double r_in = 0.3;
    for (const auto& t : bs.triangles) {
        const Vec3 &A = bs.points[t[0]], &B = bs.points[t[1]], &C = bs.points[t[2]];
        const Vec3 n = cross(sub(B, A), sub(C, A));
        if (length(n) > 0) r_in = std::min(r_in, std::fabs(dot(n, A)) / length(n));
    }
    REQUIRE(r_in > 0.29);
    const double tol = 1e-7 * diagonal(r), w = 0.5 + 1e-12;
    const auto& cells = r.cells.cells;
    size_t chords = 0, wrong = 0;
    for (size_t j = 0; j < cells.size(); ++j)
        for (size_t i = 0; i < j; i += 7) {
            const Vec3& a = cells[i].point;
            const Vec3& q = cells[j].point;
            const double box = box_length(a, q, {-w, -w, -w}, {w, w, w}, false);
            const double in_ball_most = ball_length(a, q, 0.3), in_ball_least = ball_length(a, q, r_in);
            double got[2] = {0, 0};
            tracer.thickness(a, q, false, got);
            ++chords;
            wrong += got[1] > in_ball_most + tol || got[1] < in_ball_least - tol;
            wrong += got[0] > box - in_ball_least + tol || got[0] < box - in_ball_most - tol;
            // Together they fill the cube: A + B is the cube's length.
            wrong += std::fabs(got[0] + got[1] - box) > tol;
        }
    CAPTURE(chords);
    CHECK(wrong == 0);
}

TEST_CASE("two media: each channel of the bottle is symmetric in its endpoints", "[chords][media]") {
    const CellsResult r = cells_of(make_sample("bottle"), 24);
    REQUIRE(r.solids.size() == 2);
    const ChordTracer tracer(r.solid_ptrs, r.cells.grid);
    const auto& cells = r.cells.cells;
    std::mt19937_64 rng(9);
    double worst[2] = {0, 0};
    size_t liquid = 0;
    for (size_t k = 0; k < 3000; ++k) {
        const Vec3& a = cells[rng() % cells.size()].point;
        const Vec3& b = cells[rng() % cells.size()].point;
        double x[2] = {0, 0}, y[2] = {0, 0};
        tracer.thickness(a, b, false, x);
        tracer.thickness(b, a, false, y);
        for (int m = 0; m < 2; ++m) worst[m] = std::max(worst[m], std::fabs(x[m] - y[m]));
        liquid += x[1] > 0.0;
    }
    CAPTURE(liquid);
    CHECK(liquid > 300);  // the liquid channel is exercised, not all zero
    CHECK(worst[0] <= 1e-12);
    CHECK(worst[1] <= 1e-12);
}
