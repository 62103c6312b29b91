// Fuzz target for the exact chord engine (ChordTracer), a differential one:
// its thickness against the CGAL reference engine's, and its own fast paths
// against its single-chord path. The bytes become up to four closed shapes
// with corners on a small integer lattice, in one or two media: boxes (their
// sides whole or tiled in unit squares, so chords run along shared edges and
// lie in flat faces), tetrahedra and octahedra, each outward or, inverted,
// a cavity; then a scale (powers of two keep the corners exact, the others
// round them). Inputs the check refuses (shapes of one medium that cross)
// are dropped, as a bake would refuse them. The chords join the
// cells' surface points and centres and the shapes' corners, edge midpoints
// and face centres: chords through edges and vertices, along faces, and
// starting and ending on the surface. A disagreement prints the shapes and
// the chord and traps.
#include "lucent/baker/chords.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/pipeline.hpp"
#include "lucent/baker/vec3.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace {

using lucent::Vec3;

// Reads the input a byte at a time; past the end every byte is 0.
struct Bytes {
    const uint8_t* data;
    size_t size, at = 0;
    uint8_t next() { return at < size ? data[at++] : 0; }
    bool done() const { return at >= size; }
};

struct Shapes {
    lucent::Primitive media[2];
    std::vector<Vec3> features;  // corners, edge midpoints, face centres
    std::string text;            // what was built, for a failure's report
};

void add_triangle(Shapes& s, lucent::Primitive& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    const uint32_t base = uint32_t(p.positions.size());
    p.positions.push_back(a);
    p.positions.push_back(b);
    p.positions.push_back(c);
    for (uint32_t k = 0; k < 3; ++k) p.indices.push_back(base + k);
    const Vec3 v[3] = {a, b, c};
    for (size_t e = 0; e < 3; ++e) s.features.push_back(v[e]);
    for (size_t e = 0; e < 3; ++e) s.features.push_back(lucent::mul(lucent::add(v[e], v[(e + 1) % 3]), 0.5));
    s.features.push_back(lucent::mul(lucent::add(lucent::add(a, b), c), 1.0 / 3.0));
}

// The parallelogram a, b, b + d - a, d (counter-clockwise seen from
// outside) as two triangles, or, tiled, as unit squares (its sides are whole
// lattice steps).
void add_quad(Shapes& s, lucent::Primitive& p, const Vec3& a, const Vec3& b, const Vec3& d, bool tiled) {
    const Vec3 u = lucent::sub(b, a), w = lucent::sub(d, a);
    const int nu = tiled ? int(std::lround(lucent::length(u))) : 1, nw = tiled ? int(std::lround(lucent::length(w))) : 1;
    for (int i = 0; i < nu; ++i)
        for (int j = 0; j < nw; ++j) {
            auto at = [&](int x, int y) {
                return lucent::add(a, lucent::add(lucent::mul(u, double(x) / nu), lucent::mul(w, double(y) / nw)));
            };
            add_triangle(s, p, at(i, j), at(i + 1, j), at(i + 1, j + 1));
            add_triangle(s, p, at(i, j), at(i + 1, j + 1), at(i, j + 1));
        }
}

void add_box(Shapes& s, lucent::Primitive& p, const Vec3& lo, const Vec3& hi, bool inward, bool tiled) {
    for (size_t axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) {
            const size_t u = (axis + 1) % 3, w = (axis + 2) % 3;
            Vec3 a = lo;
            a[axis] = side ? hi[axis] : lo[axis];
            Vec3 b = a, d = a;
            // (u, w) turns counter-clockwise about +axis: outward on the high
            // side; swapped on the low side, and again for a cavity.
            const bool swap = (side == 0) != inward;
            b[swap ? w : u] = hi[swap ? w : u];
            d[swap ? u : w] = hi[swap ? u : w];
            add_quad(s, p, a, b, d, tiled);
        }
}

double orient(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
    return lucent::dot(lucent::cross(lucent::sub(b, a), lucent::sub(c, a)), lucent::sub(d, a));
}

// A tetrahedron, its faces turned outward (inward for a cavity); false when flat.
bool add_tetrahedron(Shapes& s, lucent::Primitive& p, Vec3 v[4], bool inward) {
    const double o = orient(v[0], v[1], v[2], v[3]);
    if (o == 0.0) return false;
    if ((o > 0.0) != inward) std::swap(v[1], v[2]);  // now orient(v0, v1, v2, v3) < 0 outward
    add_triangle(s, p, v[0], v[1], v[2]);
    add_triangle(s, p, v[0], v[3], v[1]);
    add_triangle(s, p, v[1], v[3], v[2]);
    add_triangle(s, p, v[2], v[3], v[0]);
    return true;
}

void add_octahedron(Shapes& s, lucent::Primitive& p, const Vec3& c, const Vec3& r, bool inward) {
    for (int sx = -1; sx <= 1; sx += 2)
        for (int sy = -1; sy <= 1; sy += 2)
            for (int sz = -1; sz <= 1; sz += 2) {
                Vec3 v[3] = {c, c, c};
                v[0][0] += sx * r[0];
                v[1][1] += sy * r[1];
                v[2][2] += sz * r[2];
                // The octant's face: (v0, v1, v2) turns counter-clockwise
                // about (sx, sy, sz) when their product is positive (each
                // sign mirrors it).
                const bool ccw = (sx * sy * sz > 0) != inward;
                if (ccw) add_triangle(s, p, v[0], v[1], v[2]);
                else add_triangle(s, p, v[0], v[2], v[1]);
            }
}

Shapes build(Bytes& in) {
    Shapes s;
    const size_t count = 1 + in.next() % 4;
    for (size_t k = 0; k < count && !in.done(); ++k) {
        const uint8_t kind = in.next();
        const bool inward = kind & 4, tiled = kind & 8;
        lucent::Primitive& p = s.media[(kind >> 4) & 1];
        auto coord = [&] { return double(in.next() % 9); };
        char line[160];
        switch ((kind & 3) % 3) {
            case 0: {
                Vec3 a{coord(), coord(), coord()}, b{coord(), coord(), coord()}, lo, hi;
                for (size_t x = 0; x < 3; ++x) {
                    lo[x] = std::min(a[x], b[x]);
                    hi[x] = std::max(a[x], b[x]);
                }
                if (lo[0] == hi[0] || lo[1] == hi[1] || lo[2] == hi[2]) continue;
                add_box(s, p, lo, hi, inward, tiled);
                std::snprintf(line, sizeof line, "box %g %g %g .. %g %g %g%s%s, medium %d\n", lo[0], lo[1], lo[2], hi[0],
                              hi[1], hi[2], inward ? " inward" : "", tiled ? " tiled" : "", (kind >> 4) & 1);
                break;
            }
            case 1: {
                Vec3 v[4];
                for (Vec3& x : v) x = {coord(), coord(), coord()};
                if (!add_tetrahedron(s, p, v, inward)) continue;
                std::snprintf(line, sizeof line, "tetrahedron %g %g %g, %g %g %g, %g %g %g, %g %g %g%s, medium %d\n",
                              v[0][0], v[0][1], v[0][2], v[1][0], v[1][1], v[1][2], v[2][0], v[2][1], v[2][2], v[3][0],
                              v[3][1], v[3][2], inward ? " inward" : "", (kind >> 4) & 1);
                break;
            }
            default: {
                const Vec3 c{coord(), coord(), coord()};
                const Vec3 r{double(1 + in.next() % 4), double(1 + in.next() % 4), double(1 + in.next() % 4)};
                add_octahedron(s, p, c, r, inward);
                std::snprintf(line, sizeof line, "octahedron at %g %g %g radii %g %g %g%s, medium %d\n", c[0], c[1], c[2],
                              r[0], r[1], r[2], inward ? " inward" : "", (kind >> 4) & 1);
                break;
            }
        }
        s.text += line;
    }
    return s;
}

// Whether both ends of [a, b] lie within `tolerance` of one triangle edge's
// line: a chord along an edge, which the reference engine cannot decide.
// An endpoint computed on the edge (a cell's surface point, a corner or
// midpoint scaled by 0.1) lies off it by a rounding; the reference engine,
// in double, then finds the chord outside both faces (its midpoint a
// rounding outside, its piece in each face clipped to nothing), where the
// exact engine finds it within its tolerance of both faces' planes and,
// on its lattice, over them: on the surface, so inside the closed solid.
// Its tests cover such chords against analytic lengths.
bool along_an_edge(const lucent::CellsResult& r, const Vec3& a, const Vec3& b, double tolerance) {
    auto near_line = [&](const Vec3& p, const Vec3& u, const Vec3& v) {
        const Vec3 e = lucent::sub(v, u);
        const double ee = lucent::dot(e, e);
        if (!(ee > 0.0)) return false;
        const Vec3 q = lucent::add(u, lucent::mul(e, lucent::dot(lucent::sub(p, u), e) / ee));
        return lucent::distance_squared(p, q) <= tolerance * tolerance;
    };
    for (const lucent::Solid& solid : r.solids)
        for (const auto& t : solid.triangles)
            for (size_t e = 0; e < 3; ++e) {
                const Vec3& u = solid.points[t[e]];
                const Vec3& v = solid.points[t[(e + 1) % 3]];
                if (near_line(a, u, v) && near_line(b, u, v)) return true;
            }
    return false;
}

// How far snapping may move the thickness of [a, b]: the engine snaps both
// ends to its lattice (half a step each way), which moves where the chord
// meets a plane through or near an end by up to a step / sin(angle) along
// it, the angle being the chord's with the plane. So for every triangle an
// end lies within `tolerance` of (its plane, and over it within that much),
// that much, but not for a plane that holds both ends (the chord is then
// clipped in it); 0 for chords clear of every triangle at both ends. (A chord
// from a face leaving it at 1e-4 rad, its start snapped half a step off the
// face's plane, enters the solid a few thousand steps late.)
double snapping_bound(const lucent::CellsResult& r, const Vec3& a, const Vec3& b, double tolerance) {
    const Vec3 d = lucent::sub(b, a);
    const double dl = lucent::length(d), step = tolerance / 4;
    double bound = 0.0;
    for (const lucent::Solid& solid : r.solids)
        for (const auto& t : solid.triangles) {
            const Vec3 &u = solid.points[t[0]], &v = solid.points[t[1]], &w = solid.points[t[2]];
            const Vec3 n = lucent::cross(lucent::sub(v, u), lucent::sub(w, u));
            const double nl = lucent::length(n);
            if (!(nl > 0.0) || !(dl > 0.0)) continue;
            // A chord in the plane (both ends within the tolerance) is
            // clipped to the triangle in its plane, which snapping moves by
            // a step at most.
            if (std::fabs(lucent::dot(n, lucent::sub(a, u))) <= tolerance * nl &&
                std::fabs(lucent::dot(n, lucent::sub(b, u))) <= tolerance * nl)
                continue;
            for (const Vec3* p : {&a, &b}) {
                if (std::fabs(lucent::dot(n, lucent::sub(*p, u))) > tolerance * nl) continue;
                // Over the triangle (within the tolerance): the nearest point
                // of its plane inside it, or near an edge.
                bool over = true;
                const Vec3 corner[3] = {u, v, w};
                for (size_t e = 0; e < 3 && over; ++e) {
                    const Vec3 edge = lucent::sub(corner[(e + 1) % 3], corner[e]);
                    const Vec3 inward = lucent::cross(n, edge);
                    over = lucent::dot(inward, lucent::sub(*p, corner[e])) >= -tolerance * lucent::length(inward);
                }
                if (!over) continue;
                const double sine = std::fabs(lucent::dot(n, d)) / (nl * dl);
                bound += sine > 0.0 ? std::min(dl, step / sine) : dl;
            }
        }
    return bound;
}

// Whether [a, b] may or may not lie in a triangle's plane, by the engine's
// snapped plane: the engine tests both ends against the plane of the
// triangle's snapped corners, within its tolerance, and a chord in the
// plane gets its part over the triangle; snapping moves each corner by up
// to half a step, which tilts the plane by up to about a step over the
// triangle's smallest height, so at a point far from a small triangle the
// snapped plane can lie many steps off the true one. A chord in the true
// plane of a small triangle, running over it and ending far away (from a
// tetrahedron's corner down its face to a cell across the grid), can then
// get its part over the triangle or not, both right within the snapping.
// Only with corners off the lattice (rounding scales): the lattice's own
// corners snap to themselves.
bool in_plane_undecided(const lucent::CellsResult& r, const Vec3& a, const Vec3& b, double tolerance) {
    const double step = tolerance / 4;
    for (const lucent::Solid& solid : r.solids)
        for (const auto& t : solid.triangles) {
            const Vec3 &u = solid.points[t[0]], &v = solid.points[t[1]], &w = solid.points[t[2]];
            const Vec3 n = lucent::cross(lucent::sub(v, u), lucent::sub(w, u));
            const double nl = lucent::length(n);
            const double longest = std::max({lucent::length(lucent::sub(v, u)), lucent::length(lucent::sub(w, v)),
                                             lucent::length(lucent::sub(u, w))});
            if (!(nl > 0.0)) continue;
            const double height = nl / longest;  // the smallest
            const Vec3 c = lucent::mul(lucent::add(lucent::add(u, v), w), 1.0 / 3.0);
            bool certain_in = true, certain_out = false;
            for (const Vec3* p : {&a, &b}) {
                const double off = std::fabs(lucent::dot(n, lucent::sub(*p, u))) / nl;
                const double tilt = step * (1.0 + 4.0 * lucent::length(lucent::sub(*p, c)) / height);
                certain_in = certain_in && off + tilt < tolerance;
                certain_out = certain_out || off > tolerance + tilt;
            }
            if (!certain_in && !certain_out) return true;
        }
    return false;
}

[[noreturn]] void fail(const Shapes& s, double scale, uint32_t resolution, const char* what, const Vec3& a,
                       const Vec3& b, size_t medium, double got, double want) {
    std::fprintf(stderr,
                 "fuzz_chords: %s\n%sscale %g, resolution %u\nchord %.17g %.17g %.17g -> %.17g %.17g %.17g, "
                 "output %zu: %.17g against %.17g\n",
                 what, s.text.c_str(), scale, resolution, a[0], a[1], a[2], b[0], b[1], b[2], medium, got, want);
    __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 3) return 0;
    Bytes in{data, size};
    const uint32_t resolution = 4 + in.next() % 13;
    const uint8_t flags = in.next();
    // Powers of two keep the corners and their midpoints exact; 0.1 and 3.7
    // round them.
    const double scales[4] = {1.0, 1.0 / 1024, 0.1, 3.7};
    const double scale = scales[flags & 3];
    const bool rounding_scale = (flags & 3) >= 2;
    Shapes s = build(in);

    lucent::Scene scene;
    lucent::Mesh mesh;
    for (int m = 0; m < 2; ++m) {
        if (s.media[m].indices.empty()) continue;
        lucent::Material material;
        material.name = "m" + std::to_string(m);
        material.has_volume = true;
        scene.materials.push_back(material);
        s.media[m].material = int(scene.materials.size()) - 1;
        s.media[m].source_index = int(mesh.primitives.size());
        for (Vec3& v : s.media[m].positions) v = lucent::mul(v, scale);
        mesh.primitives.push_back(s.media[m]);
    }
    if (mesh.primitives.empty()) return 0;
    for (Vec3& f : s.features) f = lucent::mul(f, scale);
    scene.meshes.push_back(mesh);
    scene.instances.push_back(lucent::Instance{});

    lucent::CellsJob job;
    job.resolution = resolution;
    job.cell_points = flags & 4 ? lucent::CellPoints::nearest : lucent::CellPoints::vertex;
    lucent::CellsResult r;
    try {
        r = lucent::run_to_cells(scene, job);
    } catch (const lucent::Error&) {
        return 0;  // refused: not a bakeable solid
    }
    const lucent::Grid& g = r.cells.grid;
    const double diagonal = g.voxel_size * std::sqrt(double(g.dims[0]) * g.dims[0] + double(g.dims[1]) * g.dims[1] +
                                                     double(g.dims[2]) * g.dims[2]);

    // At most 24 points: some cells (surface points and centres), then
    // features, picked by the input's remaining bytes.
    std::vector<Vec3> points;
    const auto& cells = r.cells.cells;
    for (size_t k = 0; k < cells.size() && points.size() < 12; k += 1 + cells.size() / 6) {
        points.push_back(cells[k].point);
        points.push_back(cells[k].centre);
    }
    for (size_t k = 0; k < 12 && !s.features.empty(); ++k)
        points.push_back(s.features[(size_t(in.next()) * 7 + k * 13) % s.features.size()]);

    const lucent::ChordTracer fast(r.solid_ptrs, g);
    const lucent::ReferenceChordTracer reference(r.solid_ptrs, fast.surface_tolerance());
    const size_t media = fast.media();
    const std::vector<float> clearances = fast.end_clearances(points.data(), points.size());
    const lucent::ChordTracer::HullSides hull = fast.hull_sides(points.data(), points.size());
    const double tolerance = 1e-6 * diagonal;
    for (bool merged : {false, true}) {
        const size_t outputs = merged ? 1 : media;
        // The table's way: columns() with the clearances and the hull sides.
        const size_t n = points.size();
        std::vector<double> table(n * n * outputs, -1.0);
        const lucent::ChordTracer::ColumnSink store = [&](uint32_t j, uint32_t i0, uint32_t count, const double* values) {
            std::copy(values, values + size_t(count) * outputs, table.begin() + ptrdiff_t((size_t(j) * n + i0) * outputs));
        };
        fast.columns(points.data(), clearances.data(), 0, uint32_t(n), merged, store, &hull);
        std::vector<double> fan(points.size() * outputs), fan_clear(points.size() * outputs);
        for (size_t j = 1; j < points.size(); ++j) {
            fast.fan(points[j], points.data(), j, merged, fan.data());
            fast.fan(points[j], points.data(), j, merged, fan_clear.data(), clearances.data(), clearances[j]);
            for (size_t i = 0; i < j; ++i) {
                const Vec3 &a = points[j], &b = points[i];
                double one[8] = {}, back[8] = {}, want[8] = {};
                fast.thickness(a, b, merged, one);
                fast.thickness(b, a, merged, back);
                reference.thickness(a, b, merged, want);
                const double chord = lucent::length(lucent::sub(b, a));
                for (size_t m = 0; m < outputs; ++m) {
                    const double got = fan[i * outputs + m];
                    if (got != one[m]) fail(s, scale, resolution, "fan() differs from thickness()", a, b, m, got, one[m]);
                    if (fan_clear[i * outputs + m] != got)
                        fail(s, scale, resolution, "fan() with end clearances differs", a, b, m, fan_clear[i * outputs + m], got);
                    if (table[(j * n + i) * outputs + m] != got)
                        fail(s, scale, resolution, "columns() with the hull sides differs from fan()", a, b, m,
                             table[(j * n + i) * outputs + m], got);
                    if (!(got >= 0.0 && got <= chord * (1 + 1e-12)))
                        fail(s, scale, resolution, "thickness outside [0, the chord's length]", a, b, m, got, chord);
                    if (std::fabs(back[m] - got) > 1e-9 * diagonal)
                        fail(s, scale, resolution, "thickness(b, a) differs from thickness(a, b)", a, b, m, back[m], got);
                    if (std::fabs(got - want[m]) > tolerance &&
                        std::fabs(got - want[m]) > tolerance + snapping_bound(r, a, b, fast.surface_tolerance()) &&
                        !along_an_edge(r, a, b, fast.surface_tolerance()) &&
                        !(rounding_scale && in_plane_undecided(r, a, b, fast.surface_tolerance())))
                        fail(s, scale, resolution, "differs from the CGAL reference engine", a, b, m, got, want[m]);
                }
            }
        }
    }
    return 0;
}
