// Grid and cells: exact inside/outside with cavities, exterior-visible cells,
// Hilbert numbering, the vertex map, on meshes whose answers are known.
#include <catch2/catch.hpp>

#include "shapes.hpp"

#include "lucent/baker/cells.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/hilbert.hpp"
#include "lucent/baker/pipeline.hpp"
#include "lucent/baker/samples.hpp"
#include "lucent/baker/vec3.hpp"

#include <tbb/global_control.h>

#include <cmath>

using namespace lucent;
using lucent::test::add_box;
using lucent::test::scene_of;

namespace {

constexpr double pi = 3.14159265358979323846;

CellsResult cells_of(const Scene& scene, uint32_t n) {
    CellsJob job;
    job.resolution = n;
    return run_to_cells(scene, job);
}

double surface_area(const Solid& s) {
    double a = 0.0;
    for (const auto& t : s.triangles) a += 0.5 * double_area(s.points[t[0]], s.points[t[1]], s.points[t[2]]);
    return a;
}


Scene transformed(const Scene& in, double scale, const Vec3& shift, double angle) {
    Scene s = in;
    // Rotation about the axis (1, 2, 3)/|.| by angle (Rodrigues).
    const double n = std::sqrt(14.0), kx = 1 / n, ky = 2 / n, kz = 3 / n, c = std::cos(angle), sn = std::sin(angle);
    for (Primitive& p : s.meshes[0].primitives)
        for (Vec3& v : p.positions) {
            const double dot = kx * v[0] + ky * v[1] + kz * v[2];
            const Vec3 cr{ky * v[2] - kz * v[1], kz * v[0] - kx * v[2], kx * v[1] - ky * v[0]};
            Vec3 r;
            for (size_t a = 0; a < 3; ++a) r[a] = v[a] * c + cr[a] * sn + (a == 0 ? kx : a == 1 ? ky : kz) * dot * (1 - c);
            for (size_t a = 0; a < 3; ++a) v[a] = r[a] * scale + shift[a];
        }
    return s;
}

}  // namespace

TEST_CASE("inside voxel volume converges to each medium's volume", "[cells]") {
    for (const char* name : {"cube-cavity", "torus", "bottle"}) {
        const Scene scene = make_sample(name);
        double previous_error = 1e300;
        for (uint32_t n : {16u, 32u, 64u, 128u}) {
            INFO(name << " at N = " << n);
            const CellsResult r = cells_of(scene, n);
            const double h = r.voxels.grid.voxel_size;
            double worst = 0.0;
            for (size_t m = 0; m < r.solids.size(); ++m) {
                const double exact = check_solid(r.solids[m]).signed_volume;
                const double voxels = double(r.cells.inside_voxels[m]) * h * h * h;
                const double error = std::fabs(voxels - exact);
                // Only voxels the surface cuts can be wrong: at most a layer of
                // thickness sqrt(3)/2 h over the surface.
                CHECK(error <= surface_area(r.solids[m]) * h * 0.8660254);
                worst = std::max(worst, error / exact);
            }
            // The error bound halves with h; allow the noise of small N.
            if (n >= 64) CHECK(worst <= previous_error);
            previous_error = worst;
        }
    }
}

TEST_CASE("analytic volumes: cube minus sphere and torus within a few percent at N = 128", "[cells]") {
    const CellsResult cube = cells_of(make_sample("cube-cavity"), 128);
    const double h3 = std::pow(cube.voxels.grid.voxel_size, 3);
    CHECK(cube.cells.inside_voxels[0] * h3 == Approx(1.0 - 4.0 / 3.0 * pi * 0.027).epsilon(0.005));
    const CellsResult torus = cells_of(make_sample("torus"), 128);
    CHECK(torus.cells.inside_voxels[0] * std::pow(torus.voxels.grid.voxel_size, 3) ==
          Approx(2 * pi * pi * 1.0 * 0.16).epsilon(0.01));
}

TEST_CASE("cube-cavity: cells lie on the outer faces only, none on the cavity", "[cells]") {
    for (uint32_t n : {25u, 64u}) {
        const CellsResult r = cells_of(make_sample("cube-cavity"), n);
        REQUIRE(!r.cells.cells.empty());
        for (const Cell& c : r.cells.cells) {
            const double m = std::max({std::fabs(c.point[0]), std::fabs(c.point[1]), std::fabs(c.point[2])});
            REQUIRE(m == Approx(0.5).margin(1e-12));
        }
        // Cube vertices map, cavity vertices (an enclosed, hidden surface) do not.
        const auto& map = r.cells.vertex_cell[0][0];
        const Scene sample = make_sample("cube-cavity");
        const Primitive& prim = sample.meshes[0].primitives[0];
        for (size_t v = 0; v < map.size(); ++v) {
            const Vec3& p = prim.positions[v];
            const bool on_cube = std::max({std::fabs(p[0]), std::fabs(p[1]), std::fabs(p[2])}) == 0.5;
            CHECK((map[v] != no_cell) == on_cube);
        }
    }
}

TEST_CASE("torus: cells lie on the surface, and every vertex maps to a nearby cell", "[cells]") {
    const Scene scene = make_sample("torus");
    const CellsResult r = cells_of(scene, 60);
    // Points are on triangles; triangles are within the sagitta of the 96-gon
    // (R + r)(1 - cos(pi / 96)) of the analytic torus, both ways.
    const double tol = 1.4 * (1 - std::cos(pi / 96)) * 2 + 1e-9;
    for (const Cell& c : r.cells.cells) {
        const double rho = std::hypot(c.point[0], c.point[1]);
        REQUIRE(std::fabs(std::hypot(rho - 1.0, c.point[2]) - 0.4) <= tol);
    }
    // The hole of the torus is an open cavity: cells on the inner rim exist.
    size_t inner = 0;
    for (const Cell& c : r.cells.cells) inner += std::hypot(c.point[0], c.point[1]) < 0.7;
    CHECK(inner > 0);
    CHECK(r.cells.vertices_mapped == r.cells.vertices);
    const double h = r.voxels.grid.voxel_size;
    const auto& map = r.cells.vertex_cell[0][0];
    const Primitive& prim = scene.meshes[0].primitives[0];
    for (size_t v = 0; v < map.size(); ++v) {
        REQUIRE(map[v] != no_cell);
        const Vec3& p = prim.positions[v];
        const Vec3& q = r.cells.cells[map[v]].point;
        REQUIRE(std::sqrt(std::pow(p[0] - q[0], 2) + std::pow(p[1] - q[1], 2) + std::pow(p[2] - q[2], 2)) <= 2.0 * h);
    }
}

TEST_CASE("an open cup has cells inside it", "[cells]") {
    // A box with a box-shaped well open at the top: the well's walls are
    // exterior-visible surface.
    Primitive p;
    // Outer box minus a well [3,7]x[3,7]x[2,10]: built as a closed solid from
    // a box with an inward box whose top is flush would not be closed, so
    // the cup is assembled from 5 outward boxes (floor and four walls).
    add_box(p, {0, 0, 0}, {10, 10, 2}, false);
    add_box(p, {0, 0, 2}, {3, 10, 10}, false);
    add_box(p, {7, 0, 2}, {10, 10, 10}, false);
    add_box(p, {3, 0, 2}, {7, 3, 10}, false);
    add_box(p, {3, 7, 2}, {7, 10, 10}, false);
    // The boxes touch face to face: a bake refuses that as self-intersecting,
    // so classify directly.
    const Scene scene = scene_of({p});
    const std::vector<Solid> solids = build_solids(scene);
    const std::vector<const Solid*> ptrs = {&solids[0]};
    const Voxelization vox = voxelize(ptrs, make_grid(ptrs, 22));
    const Cells cells = extract_cells(ptrs, vox);
    size_t in_well = 0;
    for (const Cell& c : cells.cells)
        in_well += c.point[0] >= 3 && c.point[0] <= 7 && c.point[1] >= 3 && c.point[1] <= 7 && c.point[2] >= 2;
    CHECK(in_well > 0);
    // The floor of the well at z = 2 is visible from outside.
    size_t floor = 0;
    for (const Cell& c : cells.cells)
        floor += c.point[2] == 2.0 && c.point[0] > 3 && c.point[0] < 7 && c.point[1] > 3 && c.point[1] < 7;
    CHECK(floor > 0);
}

TEST_CASE("a box cavity on voxel boundaries: exact counts, no cells inside", "[cells]") {
    Primitive p;
    add_box(p, {0, 0, 0}, {10, 10, 10}, false);
    add_box(p, {3, 3, 3}, {7, 7, 7}, true);
    const Scene scene = scene_of({p});
    // N = 12: voxel size 1, origin -1, so every face lies on voxel boundaries
    // and every centre on a half-integer.
    const CellsResult r = cells_of(scene, 12);
    REQUIRE(r.voxels.grid.voxel_size == 1.0);
    CHECK(r.cells.inside_voxels[0] == 1000u - 64u);
    for (const Cell& c : r.cells.cells) {
        const bool on_outer = c.point[0] == 0 || c.point[0] == 10 || c.point[1] == 0 || c.point[1] == 10 ||
                              c.point[2] == 0 || c.point[2] == 10;
        REQUIRE(on_outer);
    }
    // Half-open voxels: each outer face gives one layer of cells, 6 * 10^2
    // plus the voxels that only its edges and corners touch from below.
    CHECK(r.cells.cells.size() >= 600u);
    CHECK(r.cells.cells.size() <= 600u + 3 * 4 * 10 + 8);
}

TEST_CASE("a wall thinner than a voxel keeps its cavity sealed", "[cells][extremes]") {
    // Outer box [0,10]^3, cavity [0.3,9.7]^3: walls of 0.3 voxel at N = 12.
    Primitive p;
    add_box(p, {0, 0, 0}, {10, 10, 10}, false);
    add_box(p, {0.3, 0.3, 0.3}, {9.7, 9.7, 9.7}, true);
    const CellsResult r = cells_of(scene_of({p}), 12);
    // Documented outcome: no voxel centre lies in the wall, so nothing is
    // inside; the cavity is not reached from outside, so its walls have no
    // cells and no cavity vertex maps.
    CHECK(r.cells.inside_voxels[0] == 0u);
    for (const Cell& c : r.cells.cells) {
        const bool on_outer = c.point[0] == 0 || c.point[0] == 10 || c.point[1] == 0 || c.point[1] == 10 ||
                              c.point[2] == 0 || c.point[2] == 10;
        REQUIRE(on_outer);
    }
    const auto& map = r.cells.vertex_cell[0][0];
    for (size_t v = 0; v < 8; ++v) CHECK(map[v] != no_cell);
    for (size_t v = 8; v < 16; ++v) CHECK(map[v] == no_cell);
}

TEST_CASE("the bottle: cells only on the glass's outer wall", "[cells]") {
    const Scene scene = make_sample("bottle");
    const CellsResult r = cells_of(scene, 56);
    REQUIRE(r.solids.size() == 2);
    CHECK(r.cells.visible_triangles[1] == 0u);  // the liquid is inside the glass
    CHECK(r.cells.visible_triangles[0] > 0u);
    CHECK(r.cells.visible_triangles[0] < r.solids[0].triangles.size());
    // Outer wall: radius 0.30 body, 0.10 neck, y in [0, 1]; every cell point
    // is at least as far out as the inner wall plus half the wall thickness.
    for (const Cell& c : r.cells.cells) {
        const double rho = std::hypot(c.point[0], c.point[2]);
        const bool outer = c.point[1] <= 1e-12 || c.point[1] >= 1 - 1e-12 || rho >= 0.095;
        REQUIRE(outer);
    }
    CHECK(r.cells.vertices_mapped > 0u);
}

TEST_CASE("cells are numbered along the Hilbert curve", "[cells]") {
    const CellsResult r = cells_of(make_sample("torus"), 32);
    const Grid& g = r.cells.grid;
    const int bits = hilbert_bits_for(std::max({g.dims[0], g.dims[1], g.dims[2]}));
    for (size_t id = 1; id < r.cells.cells.size(); ++id) {
        const auto& a = r.cells.cells[id - 1].voxel;
        const auto& b = r.cells.cells[id].voxel;
        REQUIRE(hilbert_index(a[0], a[1], a[2], bits) < hilbert_index(b[0], b[1], b[2], bits));
    }
    for (size_t id = 0; id < r.cells.cells.size(); ++id) REQUIRE(r.cells.cell_at(r.cells.cells[id].voxel) == id);
}

TEST_CASE("scaled, translated and rotated copies give the same cells", "[cells][extremes]") {
    const Scene torus = make_sample("torus");
    const size_t m = cells_of(torus, 48).cells.cells.size();
    // Pure scale and translation keep the grid's relation to the mesh: equal
    // up to rounding at the few faces that sit within an ulp of a boundary.
    for (double scale : {1e-6, 1e6}) {
        INFO("scale " << scale);
        const size_t ms = cells_of(transformed(torus, scale, {3 * scale, -7 * scale, 1e6 * scale}, 0.0), 48).cells.cells.size();
        CHECK(double(ms) == Approx(double(m)).epsilon(0.002));
    }
    // A rotation changes how the surface meets the voxels: within 5%.
    const size_t mr = cells_of(transformed(torus, 1.0, {0, 0, 0}, 0.7), 48).cells.cells.size();
    CHECK(double(mr) == Approx(double(m)).epsilon(0.05));
}

TEST_CASE("inputs a bake cannot take are refused with the reason", "[cells]") {
    Primitive p;
    add_box(p, {0, 0, 0}, {1, 1, 1}, false);
    p.indices.resize(p.indices.size() - 3);  // open
    try {
        cells_of(scene_of({p}), 16);
        FAIL("accepted an open box");
    } catch (const Error& e) {
        CHECK(e.status() == Status::invalid_input);
        CHECK(std::string(e.what()).find("open") != std::string::npos);
    }
    CHECK_THROWS_AS(cells_of(make_sample("torus"), 3), Error);
    CHECK_THROWS_AS(cells_of(make_sample("torus"), max_resolution + 1), Error);
}

TEST_CASE("the bottle's media never share a voxel centre", "[cells]") {
    // The liquid's surface lies on the glass's inner wall (coincident faces):
    // each medium is classified on its own triangles, and the two are disjoint.
    for (uint32_t n : {32u, 56u, 100u}) {
        const CellsResult r = cells_of(make_sample("bottle"), n);
        size_t both = 0;
        for (size_t i = 0; i < r.voxels.grid.voxel_count(); ++i) both += r.voxels.inside[0][i] && r.voxels.inside[1][i];
        CHECK(both == 0u);
        CHECK(r.cells.inside_voxels[1] > 0u);
    }
}

TEST_CASE("cells are deterministic", "[cells]") {
    const Scene scene = make_sample("bottle");
    const CellsResult a = cells_of(scene, 40), b = cells_of(scene, 40);
    REQUIRE(a.cells.cells.size() == b.cells.cells.size());
    for (size_t i = 0; i < a.cells.cells.size(); ++i) {
        REQUIRE(a.cells.cells[i].voxel == b.cells.cells[i].voxel);
        REQUIRE(a.cells.cells[i].point == b.cells.cells[i].point);
    }
    CHECK(a.cells.vertex_cell == b.cells.vertex_cell);
}

TEST_CASE("cells are bit-identical for 1, 2 and 8 threads", "[cells]") {
    const Scene scene = make_sample("bottle");
    std::vector<CellsResult> runs;
    for (size_t threads : {1u, 2u, 8u}) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        runs.push_back(cells_of(scene, 48));
    }
    for (size_t r = 1; r < runs.size(); ++r) {
        INFO("run " << r);
        REQUIRE(runs[r].cells.cells.size() == runs[0].cells.cells.size());
        for (size_t i = 0; i < runs[0].cells.cells.size(); ++i) {
            REQUIRE(runs[r].cells.cells[i].voxel == runs[0].cells.cells[i].voxel);
            REQUIRE(runs[r].cells.cells[i].point == runs[0].cells.cells[i].point);
        }
        CHECK(runs[r].cells.vertex_cell == runs[0].cells.vertex_cell);
        CHECK(runs[r].voxels.inside == runs[0].voxels.inside);
    }
}

TEST_CASE("grid lines through vertices and shared edges count once", "[cells][extremes]") {
    // An octahedron |x| + |y| + |z| <= 4.5 at N = 11: voxel size 1, centres on
    // the integers, so grid lines run exactly through its six vertices and
    // across its shared edges. Exactly the integer points with
    // |i| + |j| + |k| <= 4 are inside: (2n+1)(2n^2+2n+3)/3 = 129 for n = 4.
    Primitive p;
    const double a = 4.5;
    p.positions = {{a, 0, 0}, {-a, 0, 0}, {0, a, 0}, {0, -a, 0}, {0, 0, a}, {0, 0, -a}};
    p.indices = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    const CellsResult r = cells_of(scene_of({p}), 11);
    REQUIRE(r.voxels.grid.voxel_size == 1.0);
    REQUIRE(r.voxels.grid.centre(5, 5, 5) == Vec3{0, 0, 0});
    CHECK(r.cells.inside_voxels[0] == 129u);
    CHECK(r.cells.vertices_mapped == 6u);
}

namespace {

// A closed solid is entered as often as it is left along every grid line,
// and every crossing lies inside its triangle's extent along the line.
void require_balanced_lines(const std::vector<const Solid*>& solids, const Voxelization& vox) {
    for (int axis = 0; axis < 3; ++axis)
        for (const auto& line : vox.crossings[size_t(axis)]) {
            std::vector<int> sum(solids.size(), 0);
            for (const Crossing& x : line) {
                const Solid& s = *solids[x.medium];
                const auto& t = s.triangles[x.triangle];
                const double lo = std::min({s.points[t[0]][size_t(axis)], s.points[t[1]][size_t(axis)], s.points[t[2]][size_t(axis)]});
                const double hi = std::max({s.points[t[0]][size_t(axis)], s.points[t[1]][size_t(axis)], s.points[t[2]][size_t(axis)]});
                REQUIRE(x.t >= lo);
                REQUIRE(x.t <= hi);
                sum[x.medium] += x.sign;
            }
            for (int w : sum) REQUIRE(w == 0);
        }
}

Solid solid_of(std::vector<Vec3> points, std::vector<std::array<uint32_t, 3>> triangles) {
    Solid s;
    s.points = std::move(points);
    s.triangles = std::move(triangles);
    return s;
}

}  // namespace

TEST_CASE("every grid line enters and leaves each medium equally often", "[cells]") {
    for (const char* name : {"cube-cavity", "torus", "bottle"})
        for (uint32_t n : {17u, 64u}) {
            INFO(name << " N = " << n);
            const CellsResult r = cells_of(make_sample(name), n);
            require_balanced_lines(r.solid_ptrs, r.voxels);
        }
}

TEST_CASE("a vertex exactly on a centre line far from the origin keeps its line", "[cells][extremes]") {
    // Found by review: with coordinates ~1e7 voxels from the origin, the
    // candidate-line range rounded a bound that equals a centre coordinate
    // past that centre, dropping one face's crossing and flooding the rest
    // of the line with "inside".
    for (double off : {0.0, 1e5, 1e7, 1e8})
        for (uint32_t n : {8u, 64u}) {
            INFO("offset " << off << " N = " << n);
            const double y0 = off + 0.1234, z0 = off * 0.7 + 0.377;
            Solid s = solid_of({{0, y0, z0}, {1, y0 + 3, z0 - 1}, {1, y0 + 3, z0 + 1}, {1, y0 - 3, z0}},
                               {{1, 2, 3}, {0, 2, 1}, {0, 3, 2}, {0, 1, 3}});
            std::vector<const Solid*> ptrs{&s};
            const Grid g = make_grid(ptrs, n);
            const uint32_t jy = uint32_t((y0 - g.origin[1]) / g.voxel_size), jz = uint32_t((z0 - g.origin[2]) / g.voxel_size);
            s.points[0][1] = g.origin[1] + (jy + 0.5) * g.voxel_size;
            s.points[0][2] = g.origin[2] + (jz + 0.5) * g.voxel_size;
            const Voxelization vox = voxelize(ptrs, g);
            require_balanced_lines(ptrs, vox);
            for (uint32_t k = 0; k < g.dims[2]; ++k)
                for (uint32_t j = 0; j < g.dims[1]; ++j)
                    for (uint32_t i = 0; i < g.dims[0]; ++i)
                        if (g.centre(i, j, k)[0] > 1.0) REQUIRE(vox.inside[0][g.index(i, j, k)] == 0);
        }
}

TEST_CASE("a face that is a sliver in projection gets a finite crossing", "[cells]") {
    // Found by review: the plane equation divided by a normal component that
    // cancelled to zero although the exact projected orientation is not
    // zero, giving t = NaN and breaking the sort and the winding count.
    const Vec3 A{0.5, -0.21048231175777737, 0.078638604706429388}, B{0.5, 0.33944289309801623, 0.22361045504380195},
        C{2, 0.37138412891918537, 0.23203083661236729}, D{1, 0.029195592288403432, 0.76232139360688544};
    std::vector<Vec3> pts = {{-1, -1.3, -1.3}, {-0.5, -1.3, -1.3}, {-1, -0.8, -1.3}, {-1, -1.3, -0.8},
                             {3, 7, 7},       {2.5, 7, 7},       {3, 6.5, 7},     {3, 7, 6.5},
                             A,               B,                 C,               D};
    // Each tetrahedron oriented outward by the sign of its volume.
    std::vector<std::array<uint32_t, 3>> tris;
    for (uint32_t o : {0u, 4u, 8u}) {
        const Vec3 &a = pts[o], &b = pts[o + 1], &c = pts[o + 2], &d = pts[o + 3];
        const double vol = dot(cross(sub(b, a), sub(c, a)), sub(d, a));
        if (vol < 0) tris.insert(tris.end(), {{o, o + 1, o + 2}, {o, o + 3, o + 1}, {o + 1, o + 3, o + 2}, {o, o + 2, o + 3}});
        else tris.insert(tris.end(), {{o, o + 2, o + 1}, {o, o + 1, o + 3}, {o + 1, o + 2, o + 3}, {o, o + 3, o + 2}});
    }
    Solid s = solid_of(pts, tris);
    REQUIRE(check_solid(s).signed_volume > 0);
    std::vector<const Solid*> ptrs{&s};
    const Voxelization vox = voxelize(ptrs, make_grid(ptrs, 16));
    require_balanced_lines(ptrs, vox);
}

TEST_CASE("a cell whose voxel holds vertices of visible triangles takes one of them as its point", "[cells]") {
    const CellsResult r = cells_of(make_sample("torus"), 32);
    const Solid& s = r.solids[0];
    const Grid& g = r.cells.grid;
    std::vector<std::vector<Vec3>> held(r.cells.cells.size());  // the vertices mapped to each cell from inside its voxel
    for (size_t k = 0; k < s.sources.size(); ++k)
        for (size_t v = 0; v < s.sources[k].welded.size(); ++v) {
            const uint32_t id = r.cells.vertex_cell[0][k][v];
            const Vec3& p = s.points[s.sources[k].welded[v]];
            if (id != no_cell && g.voxel_of(p) == r.cells.cells[id].voxel) held[id].push_back(p);
        }
    size_t with = 0;
    for (size_t id = 0; id < held.size(); ++id) {
        if (held[id].empty()) continue;
        ++with;
        REQUIRE(std::find(held[id].begin(), held[id].end(), r.cells.cells[id].point) != held[id].end());
    }
    CAPTURE(with, held.size());
    CHECK(with > held.size() / 10);
}

TEST_CASE("faces on voxel boundaries get their cells at every resolution", "[cells][extremes]") {
    // Cube-cavity's faces at +-0.5 lie on voxel boundaries at many N. A
    // voxel's upper bound computed as lo + size rounded an ulp away from the
    // next voxel's lower bound, and the three upper faces then had no cells
    // (N = 31, 96 and 107 among these).
    const Scene scene = make_sample("cube-cavity");
    for (uint32_t n : {20u, 24u, 25u, 29u, 31u, 33u, 40u, 96u, 107u}) {
        const CellsResult r = cells_of(scene, n);
        std::array<size_t, 6> on_face{};  // -x, +x, -y, +y, -z, +z
        for (const Cell& c : r.cells.cells)
            for (size_t a = 0; a < 3; ++a) {
                if (std::fabs(c.point[a] + 0.5) < 1e-12) ++on_face[2 * a];
                if (std::fabs(c.point[a] - 0.5) < 1e-12) ++on_face[2 * a + 1];
            }
        const size_t most = *std::max_element(on_face.begin(), on_face.end());
        CAPTURE(n, on_face[0], on_face[1], on_face[2], on_face[3], on_face[4], on_face[5]);
        for (size_t f : on_face) CHECK(f * 10 >= most * 8);  // edges count for one face or the other
        CHECK(most >= size_t(n - 4) * size_t(n - 4) / 2);
    }
}
