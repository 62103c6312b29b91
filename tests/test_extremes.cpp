// Behaviour at the extremes, through the whole bake (scene -> cells ->
// chords -> .tlut bytes -> runtime decode -> query), each with its expected
// outcome. Together with the cases tagged [extremes] elsewhere (grazing and
// edge/vertex chords, M = 1 and 2, attenuation extremes on GL and CPU,
// truncated and hostile files) this is the extremes suite:
// `lucent_tests "[extremes]"`; docs/extremes.md lists every case.
#include <catch2/catch.hpp>

#include "shapes.hpp"

#include "lucent/baker/cells.hpp"
#include "lucent/baker/chords.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/pipeline.hpp"
#include "lucent/baker/samples.hpp"
#include "lucent/lut.hpp"
#include "lucent/packed.hpp"

#include <cmath>
#include <limits>

using namespace lucent;
using lucent::test::add_box;
using lucent::test::scene_of;

namespace {

struct Baked {
    CellsResult cells;
    std::vector<uint8_t> bytes;
    Lut lut;
};

// The whole bake with the chosen engine and endpoints, 16-bit codes (so the
// quantization, scale / 2, stays far below the tolerances asserted here).
Baked bake(const Scene& scene, uint32_t n, bool exact = true, Endpoints endpoints = Endpoints::surface, uint32_t bits = 16) {
    Baked b;
    CellsJob job;
    job.resolution = n;
    b.cells = run_to_cells(scene, job);
    ChordsJob cj;
    cj.endpoints = endpoints;
    cj.merge_media = true;
    ChordTable table = exact ? exact_chords(b.cells.solid_ptrs, b.cells.cells, cj) : voxel_chords(b.cells.voxels, b.cells.cells, cj);
    b.bytes = encode_lut(make_lut(b.cells.cells, endpoints, std::move(table), bits, {"medium"}));
    REQUIRE(lut_load(b.bytes.data(), b.bytes.size(), b.lut) == LutResult::ok);
    return b;
}

double distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
    return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

}  // namespace

TEST_CASE("Walls thinner than a voxel: the exact table holds them and the paper's voxel counting loses them", "[extremes]") {
    // A closed box [0,10]^3 with a cavity [0.3,9.7]^3: walls of 0.3 at N = 12
    // (0.36 voxel). No voxel centre lies in a wall.
    Primitive p;
    add_box(p, {0, 0, 0}, {10, 10, 10}, false);
    add_box(p, {0.3, 0.3, 0.3}, {9.7, 9.7, 9.7}, true);
    const Scene scene = scene_of({p});
    const Baked exact = bake(scene, 12, true);
    const Baked voxel = bake(scene, 12, false);
    REQUIRE(exact.lut.cell_count() == voxel.lut.cell_count());
    const uint32_t m = exact.lut.cell_count();
    size_t opposite = 0;
    for (uint32_t j = 0; j < m; ++j)
        for (uint32_t i = 0; i < j; ++i) {
            const auto a = exact.cells.cells.cells[i].point, b = exact.cells.cells.cells[j].point;
            // Chords between the x = 0 and x = 10 faces, away from the other
            // faces, cross exactly two walls: 0.6 of material along x, so
            // 0.6 * length / dx in all.
            const bool across = (a[0] == 0.0 && b[0] == 10.0) || (a[0] == 10.0 && b[0] == 0.0);
            bool inner = true;
            for (size_t axis = 1; axis < 3; ++axis)
                inner = inner && a[axis] > 0.5 && a[axis] < 9.5 && b[axis] > 0.5 && b[axis] < 9.5;
            if (!across || !inner) continue;
            ++opposite;
            const double want = 0.6 * distance(a, b) / 10.0;
            REQUIRE(std::fabs(exact.lut.thickness(i, j) - want) <= exact.lut.scale(0) / 2 + 1e-6);
            // Documented outcome of voxel counting: no inside voxel, so zero.
            REQUIRE(voxel.lut.thickness(i, j) == 0.0f);
        }
    CHECK(opposite > 1000);
}

TEST_CASE("Scales 1e-6 and 1e6 through the whole bake give the same cells and the same codes", "[extremes]") {
    const Scene base = make_sample("cube-cavity");
    const Baked b0 = bake(base, 10);
    for (double scale : {1e-6, 1e6}) {
        const Baked b = bake(lucent::test::scaled_copy(base, scale, 2.0), 10);
        CAPTURE(scale);
        REQUIRE(b.lut.cell_count() == b0.lut.cell_count());
        CHECK(b.lut.grid().voxel_size == Approx(b0.lut.grid().voxel_size * scale).epsilon(1e-12));
        // The exact engine works on a lattice of 2^29 steps across the grid:
        // lengths agree to about 1e-7 relative, not to the last bit.
        CHECK(b.lut.scale(0) == Approx(b0.lut.scale(0) * scale).epsilon(1e-7));
        size_t differ = 0, far = 0;
        for (uint32_t j = 0; j < b.lut.cell_count(); ++j) {
            // Each cell's point finds its own cell at every scale.
            REQUIRE(b.lut.cell_of(b.cells.cells.cells[j].point) == j);
            for (uint32_t i = 0; i <= j; ++i) {
                const int d = std::abs(int(b.lut.code(i, j, 0)) - int(b0.lut.code(i, j, 0)));
                differ += d != 0;
                far += d > 1;  // a chord on a rounding boundary may move one code
            }
        }
        CAPTURE(differ);
        CHECK(far == 0u);
        CHECK(double(differ) <= 1e-2 * double(packed_count(b.lut.cell_count())));
    }
}

TEST_CASE("M near 65535: the largest cube under the limit gets its cells and header and one more step is refused", "[extremes]") {
    // A cube has about 6 N^2 cells: N = 105 is the last under 65535.
    Primitive p;
    add_box(p, {0, 0, 0}, {1, 1, 1}, false);
    const Scene scene = scene_of({p});
    CellsJob job;
    uint32_t last_ok = 0, last_m = 0;
    for (job.resolution = 100; job.resolution <= 110; ++job.resolution) {
        const CellsResult r = run_to_cells(scene, job);
        const size_t m = r.cells.cells.size();
        if (m <= lut_max_cells) {
            const std::vector<LutCellRecord> records = lut_cells(r.cells, Endpoints::surface);  // the format accepts it
            CHECK(records.size() == m);
            last_ok = job.resolution;
            last_m = uint32_t(m);
            continue;
        }
        // Past the limit: refused before any chord is traced, with the remedy.
        try {
            (void)lut_cells(r.cells, Endpoints::surface);
            FAIL("a table of " << m << " cells was accepted");
        } catch (const Error& e) {
            CHECK(e.status() == Status::unsupported);
            CHECK(std::string(e.what()).find("lower --resolution") != std::string::npos);
        }
        break;
    }
    CAPTURE(last_ok, last_m);
    CHECK(last_m >= 60000u);
    CHECK(last_ok < 110u);

    // The shaders' index math is 32-bit (GLSL uint): j (j + 1) / 2 + i must
    // not wrap for any pair of a 65535-cell table. Every row end, as the
    // shader computes it, against the 64-bit index.
    for (uint32_t j = 0; j < lut_max_cells; ++j) {
        const uint32_t glsl = j * (j + 1u) / 2u + j;  // uint32 arithmetic, as in common.glsl
        REQUIRE(uint64_t(glsl) == packed_index(j, j));
    }
    // The texture layout at the limit: 2048 x 2048 texels, 512 layers per
    // group of four channels; the last entry is on the last layer.
    const PackedTextureLayout one = packed_texture_layout(lut_max_cells, 1);
    CHECK(one.width == 2048u);
    CHECK(one.layers_per_group == 512u);
    const uint64_t last = packed_count(lut_max_cells) - 1, per_layer = uint64_t(one.width) * one.width;
    CHECK(last / per_layer == one.layers_per_group - 1);
    CHECK(packed_texture_layout(lut_max_cells, 5).layers() == 1024u);  // within GL 4.5's 2048 layers
    CHECK(packed_texture_layout(lut_max_cells, 9).layers() == 1536u);
    // Small tables take the smallest square that holds them.
    CHECK(packed_texture_layout(1, 1).width == 1u);
    CHECK(packed_texture_layout(2, 1).width == 2u);  // 3 entries
    CHECK(packed_texture_layout(3, 4).width == 3u);  // 6 entries
    CHECK(packed_texture_layout(3, 4).layers() == 1u);
}

TEST_CASE("Degenerate triangles and duplicated vertices bake the same table as the clean mesh", "[extremes]") {
    Primitive clean;
    add_box(clean, {0, 0, 0}, {4, 3, 2}, false);
    add_box(clean, {1, 1, 0.5}, {2, 2, 1.5}, true);
    // The same triangles, each with its own three vertices (nothing shared),
    // plus zero-area triangles with a repeated corner: by index, and by two
    // vertices at one position (what strip conversion and welding leave).
    Primitive messy;
    for (size_t t = 0; t < clean.indices.size(); ++t) {
        messy.positions.push_back(clean.positions[clean.indices[t]]);
        messy.indices.push_back(uint32_t(t));
    }
    const uint32_t twin = uint32_t(messy.positions.size());
    messy.positions.push_back(messy.positions[0]);
    for (uint32_t i : {0u, 0u, 1u, 2u, 1u, 1u, twin, 0u, 5u}) messy.indices.push_back(i);
    const Baked a = bake(scene_of({clean}), 16), b = bake(scene_of({messy}), 16);
    REQUIRE(a.lut.cell_count() == b.lut.cell_count());
    for (uint32_t i = 0; i < a.lut.cell_count(); ++i) REQUIRE(a.cells.cells.cells[i].point == b.cells.cells.cells[i].point);
    CHECK(a.lut.scale(0) == b.lut.scale(0));
    bool same = true;
    for (uint32_t j = 0; j < a.lut.cell_count() && same; ++j)
        for (uint32_t i = 0; i <= j && same; ++i) same = a.lut.code(i, j, 0) == b.lut.code(i, j, 0);
    CHECK(same);
}

TEST_CASE("A component inside another of the same medium: the union counts once and the hidden one gets no cells", "[extremes]") {
    // Both boxes outward: the inner one is material inside material (winding
    // 2), not a cavity. The table is the outer box's alone.
    Primitive outer, nested;
    add_box(outer, {0, 0, 0}, {6, 6, 6}, false);
    add_box(nested, {0, 0, 0}, {6, 6, 6}, false);
    add_box(nested, {2, 2, 2}, {4, 4, 4}, false);
    const Baked a = bake(scene_of({outer}), 12), b = bake(scene_of({nested}), 12);
    REQUIRE(a.lut.cell_count() == b.lut.cell_count());
    double worst = 0.0;
    for (uint32_t j = 0; j < a.lut.cell_count(); ++j)
        for (uint32_t i = 0; i <= j; ++i) worst = std::max(worst, double(std::fabs(a.lut.thickness(i, j) - b.lut.thickness(i, j))));
    CHECK(worst <= 1e-9);
    // Inside the same box turned inward, it is a cavity and is subtracted.
    Primitive cavity;
    add_box(cavity, {0, 0, 0}, {6, 6, 6}, false);
    add_box(cavity, {2, 2, 2}, {4, 4, 4}, true);
    const Baked c = bake(scene_of({cavity}), 12);
    REQUIRE(c.lut.cell_count() == a.lut.cell_count());
    size_t through = 0;
    for (uint32_t j = 0; j < c.lut.cell_count(); ++j)
        for (uint32_t i = 0; i < j; ++i) {
            const auto p = c.cells.cells.cells[i].point, q = c.cells.cells.cells[j].point;
            // Chords along x through the cavity's middle lose exactly its 2.
            if (!(p[0] == 0.0 && q[0] == 6.0) && !(p[0] == 6.0 && q[0] == 0.0)) continue;
            if (std::fabs(p[1] - q[1]) > 1e-9 || std::fabs(p[2] - q[2]) > 1e-9 || std::fabs(p[1] - 3) > 0.9 || std::fabs(p[2] - 3) > 0.9)
                continue;
            ++through;
            CHECK(a.lut.thickness(i, j) - c.lut.thickness(i, j) == Approx(2.0).margin(2e-4));
        }
    CHECK(through > 0u);
}

TEST_CASE("Inputs with no translucent material are refused with the reason and nothing is baked", "[extremes]") {
    Primitive p;
    add_box(p, {0, 0, 0}, {1, 1, 1}, false);
    CellsJob job;
    job.resolution = 8;
    try {
        (void)run_to_cells(scene_of({p}, false, false), job);
        FAIL("an opaque scene was baked");
    } catch (const Error& e) {
        CHECK(e.status() == Status::invalid_input);
        CHECK(std::string(e.what()).find("no translucent material") != std::string::npos);
    }
}

TEST_CASE("Attenuation from 0 to sigma d = 1e4 on a baked table: transmittance in 0..1 and never NaN", "[extremes]") {
    const Baked b = bake(make_sample("torus"), 12);
    const float dmax = b.lut.scale(0) * 65535.0f;
    REQUIRE(dmax > 0.0f);
    const uint32_t m = b.lut.cell_count();
    for (float sigma_d : {0.0f, 1e-30f, 1.0f, 88.0f, 104.0f, 1e4f}) {
        const float sigma = sigma_d / dmax;
        for (uint32_t j = 0; j < m; j += 7)
            for (uint32_t i = 0; i <= j; i += 5) {
                const float d = b.lut.thickness(i, j);
                const float t = transmittance(sigma, d);
                REQUIRE(std::isfinite(t));
                REQUIRE(t >= 0.0f);
                REQUIRE(t <= 1.0f);
                if (sigma == 0.0f || d == 0.0f) REQUIRE(t == 1.0f);
                // Past sigma d = 104, exp(-sigma d) is below binary32's smallest subnormal.
                if (sigma * d > 104.0f) REQUIRE(t == 0.0f);
            }
    }
}

TEST_CASE("The smallest bake: a tetrahedron at the lowest resolution gives a valid small table", "[extremes]") {
    Primitive p;
    p.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    p.indices = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
    const Baked b = bake(scene_of({p}), 4, true, Endpoints::surface, 8);
    const uint32_t m = b.lut.cell_count();
    CAPTURE(m);
    REQUIRE(m >= 4u);
    for (uint32_t j = 0; j < m; ++j) {
        CHECK(b.lut.thickness(j, j) == 0.0f);
        for (uint32_t i = 0; i < j; ++i)
            CHECK(b.lut.thickness(i, j) <= distance(b.cells.cells.cells[i].point, b.cells.cells.cells[j].point) + b.lut.scale(0) / 2 + 1e-6);
    }
}
