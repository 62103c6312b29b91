// Reduced tables for fixed lights (fixed_lights.hpp): what the lights use is
// unchanged, what they do not use is gone, the file shrinks, and the LIGHTS
// section says so.
#include <catch2/catch.hpp>

#include "lucent/baker/accuracy.hpp"
#include "lucent/baker/chords.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/fixed_lights.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/pipeline.hpp"
#include "lucent/baker/samples.hpp"
#include "lucent/lut.hpp"

#include <cmath>
#include <cstring>

using namespace lucent;

namespace {

struct Tables {
    CellsResult cells;
    LutContent full;
};

Tables bake_content(const char* sample, uint32_t n) {
    Tables t;
    CellsJob job;
    job.resolution = n;
    t.cells = run_to_cells(make_sample(sample), job);
    ChordsJob cj;
    std::vector<std::string> names;
    for (const Solid& s : t.cells.solids) names.push_back(s.name);
    t.full = make_lut(t.cells.cells, cj.endpoints, exact_chords(t.cells.solid_ptrs, t.cells.cells, cj), 8, names);
    return t;
}

Lut decode(const std::vector<uint8_t>& bytes) {
    Lut lut;
    REQUIRE(lut_load(bytes.data(), bytes.size(), lut) == LutResult::ok);
    return lut;
}

// DESIGN.md's metric for the given light directions.
AccuracyReport metric(const CellsResult& r, const Lut& lut, const std::vector<std::array<double, 3>>& directions) {
    AccuracyJob job;
    job.directions = directions;
    return measure_accuracy(r, lut, job);
}

std::array<double, 3> rotate_towards(const std::array<double, 3>& axis, double degrees, double around) {
    // A direction at `degrees` from the unit axis, turned by `around` radians about it.
    const double a = degrees * 3.14159265358979323846 / 180.0;
    const std::array<double, 3> helper = std::fabs(axis[0]) < 0.9 ? std::array<double, 3>{1, 0, 0} : std::array<double, 3>{0, 1, 0};
    std::array<double, 3> u{axis[1] * helper[2] - axis[2] * helper[1], axis[2] * helper[0] - axis[0] * helper[2],
                            axis[0] * helper[1] - axis[1] * helper[0]};
    const double nu = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (double& x : u) x /= nu;
    const std::array<double, 3> v{axis[1] * u[2] - axis[2] * u[1], axis[2] * u[0] - axis[0] * u[2], axis[0] * u[1] - axis[1] * u[0]};
    std::array<double, 3> d{};
    for (size_t k = 0; k < 3; ++k)
        d[k] = std::cos(a) * axis[k] + std::sin(a) * (std::cos(around) * u[k] + std::sin(around) * v[k]);
    return d;
}

}  // namespace

TEST_CASE("A table reduced to one fixed light answers that light exactly as the full table and is far smaller", "[fixed_lights]") {
    Tables t = bake_content("torus", 24);
    const std::vector<uint8_t> full_bytes = encode_lut(t.full);
    const Lut full = decode(full_bytes);
    const std::array<double, 3> L{0.0, 0.3 / std::sqrt(1.09), -1.0 / std::sqrt(1.09)};
    FixedLights lights;
    lights.directions = {{0.0, 0.3, -1.0}};
    LutContent reduced_content = t.full;
    const LightReduction red = reduce_to_lights(t.cells, lights, reduced_content);
    CHECK(red.directions == 1u);
    CHECK(red.pairs_kept > 0u);
    CHECK(red.pairs_kept < red.pairs / 20);
    const std::vector<uint8_t> reduced_bytes = encode_lut(reduced_content);
    const Lut reduced = decode(reduced_bytes);
    CAPTURE(full_bytes.size(), reduced_bytes.size(), red.pairs_kept, red.pairs);
    CHECK(reduced_bytes.size() * 5 < full_bytes.size());

    // The light's own samples: the same error, to the last bit.
    const AccuracyReport a = metric(t.cells, full, {L}), b = metric(t.cells, reduced, {L});
    REQUIRE(a.samples > 100u);
    CHECK(a.samples == b.samples);
    CHECK(a.lut.voxels.mean == b.lut.voxels.mean);
    CHECK(a.lut.voxels.max == b.lut.voxels.max);
    // The opposite light uses the same chords, walked the other way: the
    // symmetric table serves it too (its entries are the exits here).
    const std::array<double, 3> back{-L[0], -L[1], -L[2]};
    const AccuracyReport c = metric(t.cells, full, {back}), d = metric(t.cells, reduced, {back});
    CHECK(d.lut.voxels.mean <= 1.05 * c.lut.voxels.mean);
    // A light from the side is not served: its pairs read 0.
    const std::array<double, 3> side{1.0, 0.0, 0.0};
    const AccuracyReport e = metric(t.cells, full, {side}), f = metric(t.cells, reduced, {side});
    CHECK(f.lut.voxels.mean > 3.0 * e.lut.voxels.mean);

    // Every code that survived is the full table's, and no more codes than
    // the kept pairs are non-zero (the rest were zeroed).
    bool kept_same = true;
    uint64_t non_zero = 0, zeroed = 0;
    for (uint32_t j = 0; j < full.cell_count(); ++j)
        for (uint32_t i = 0; i < j; ++i) {
            const uint32_t r = reduced.code(i, j, 0), f = full.code(i, j, 0);
            non_zero += r != 0;
            zeroed += r == 0 && f != 0;
            if (r != 0 && r != f) kept_same = false;
        }
    CHECK(kept_same);
    CHECK(non_zero <= red.pairs_kept);
    CHECK(non_zero > red.pairs_kept / 2);  // most kept chords cross material
    CHECK(zeroed > 10 * non_zero);

    // The LIGHTS section round-trips; a table without one reads as full.
    const LutLights read = read_lut_lights(reduced_bytes.data(), reduced_bytes.size());
    REQUIRE(read.directions.size() == 1u);
    for (size_t k = 0; k < 3; ++k) CHECK(read.directions[0][k] == Approx(L[k]).margin(1e-15));
    CHECK(read.cone_degrees == 0.0);
    CHECK(read_lut_lights(full_bytes.data(), full_bytes.size()).directions.empty());
}

TEST_CASE("A table reduced to a light cone serves directions inside the cone and not outside it", "[fixed_lights]") {
    Tables t = bake_content("bottle", 24);
    const Lut full = decode(encode_lut(t.full));
    FixedLights lights;
    const std::array<double, 3> axis{0.0, 0.0, -1.0};
    lights.directions = {{axis[0], axis[1], axis[2]}};
    lights.cone_degrees = 8.0;
    LutContent content = t.full;
    const LightReduction red = reduce_to_lights(t.cells, lights, content);
    CHECK(red.directions > 10u);
    const std::vector<uint8_t> bytes = encode_lut(content);
    const Lut reduced = decode(bytes);
    CHECK(read_lut_lights(bytes.data(), bytes.size()).cone_degrees == 8.0);
    // Directions inside the cone, between the sampled ones.
    double worst_ratio = 0.0;
    for (double deg : {2.7, 5.3, 7.9})
        for (double around : {0.4, 2.5, 4.1}) {
            const std::array<double, 3> L = rotate_towards(axis, deg, around);
            const AccuracyReport a = metric(t.cells, full, {L}), b = metric(t.cells, reduced, {L});
            REQUIRE(a.samples == b.samples);
            worst_ratio = std::max(worst_ratio, b.lut.voxels.mean / std::max(a.lut.voxels.mean, 1e-12));
        }
    CAPTURE(worst_ratio);
    CHECK(worst_ratio <= 1.05);  // within 5% of the full table's mean error
    // Far outside the cone, the table no longer holds what is needed.
    const std::array<double, 3> outside = rotate_towards(axis, 60.0, 1.0);
    CHECK(metric(t.cells, reduced, {outside}).lut.voxels.mean > 2.0 * metric(t.cells, full, {outside}).lut.voxels.mean);
}

TEST_CASE("Fixed lights: bad directions and cones are refused, and a broken LIGHTS section is invalid", "[fixed_lights]") {
    Tables t = bake_content("torus", 8);
    FixedLights none;
    CHECK_THROWS_AS(reduce_to_lights(t.cells, none, t.full), Error);
    FixedLights zero;
    zero.directions = {{0, 0, 0}};
    CHECK_THROWS_AS(reduce_to_lights(t.cells, zero, t.full), Error);
    FixedLights wide;
    wide.directions = {{0, 0, 1}};
    wide.cone_degrees = 120.0;
    CHECK_THROWS_AS(reduce_to_lights(t.cells, wide, t.full), Error);
    // The writer refuses a direction that is not of unit length.
    LutContent c = t.full;
    c.lights.directions = {{0.0, 0.0, 2.0}};
    CHECK_THROWS_AS(encode_lut(c), Error);
    // A file whose LIGHTS section says so anyway (patched, checksums redone):
    // still a valid table, since the section is optional, but INVALID_LIGHTS
    // for a reader that reads it.
    c.lights.directions = {{0.0, 0.0, 1.0}};
    std::vector<uint8_t> bytes = encode_lut(c);
    REQUIRE(!read_lut_lights(bytes.data(), bytes.size()).directions.empty());
    const uint32_t sections = lut_detail::load_u32(bytes.data() + 36);
    bool patched = false;
    for (uint32_t s = 0; s < sections; ++s) {
        uint8_t* e = bytes.data() + lut_header_bytes + size_t(s) * lut_section_entry_bytes;
        if (lut_detail::load_u32(e) != lut_section_lights) continue;
        const size_t offset = size_t(lut_detail::load_u64(e + 8)), length = size_t(lut_detail::load_u64(e + 16));
        const double two = 2.0;
        std::memcpy(bytes.data() + offset + 16 + 16, &two, 8);  // z of the first direction (little-endian host)
        const uint32_t crc = lut_detail::crc32c_update(0, bytes.data() + offset, length);
        for (int k = 0; k < 4; ++k) e[24 + k] = uint8_t(crc >> (8 * k));
        patched = true;
    }
    REQUIRE(patched);
    uint32_t header = lut_detail::crc32c_update(0, bytes.data(), 92);
    header = lut_detail::crc32c_update(header, bytes.data() + lut_header_bytes, size_t(sections) * lut_section_entry_bytes);
    for (int k = 0; k < 4; ++k) bytes[92 + size_t(k)] = uint8_t(header >> (8 * k));
    Lut lut;
    CHECK(lut_load(bytes.data(), bytes.size(), lut) == LutResult::ok);  // an optional section: readers may skip it
    CHECK_THROWS_AS(read_lut_lights(bytes.data(), bytes.size()), Error);
}

TEST_CASE("light_pairs is what reduce_to_lights keeps, and a table reduced before its code tolerance keeps the dropped pairs at 0",
          "[fixed_lights]") {
    CellsJob job;
    job.resolution = 24;
    const CellsResult cells = run_to_cells(make_sample("torus"), job);
    const ChordsJob cj;
    const ChordTable table = exact_chords(cells.solid_ptrs, cells.cells, cj);
    const std::vector<std::string> names{"torus"};
    const LutContent full = make_lut(cells.cells, cj.endpoints, table, 8, names);
    FixedLights lights;
    lights.directions = {{0.0, 0.3, -1.0}};
    const LightPairs pairs = light_pairs(cells, lights, full.endpoints);
    LutContent reduced = full;
    const LightReduction red = reduce_to_lights(cells, lights, reduced);
    CHECK(red.pairs_kept == pairs.stats.pairs_kept);
    const uint64_t entries = packed_count(uint32_t(full.cells.size()));
    uint64_t differ = 0;
    for (uint64_t k = 0; k < entries; ++k)
        differ += reduced.channels[0].codes8[k] != (pairs.has(k) ? full.channels[0].codes8[k] : 0);
    CHECK(differ == 0);
    CHECK(reduced.lights.directions.size() == recorded_lights(lights).directions.size());
    // The bake's order with --code-tolerance: the pairs to keep first, then
    // the codes chosen around the dropped ones, held at 0.
    const double tolerance = 2.5;
    const LutContent shaped = make_lut(cells.cells, cj.endpoints, table, 8, names, tolerance, &pairs.kept);
    CHECK(shaped.channels[0].scale == full.channels[0].scale);
    // At 0.5, the mask alone: reduce_to_lights' codes.
    CHECK(make_lut(cells.cells, cj.endpoints, table, 8, names, 0.5, &pairs.kept).channels[0].codes8 == reduced.channels[0].codes8);
    uint64_t nonzero_dropped = 0, outside = 0;
    for (uint64_t k = 0; k < entries; ++k) {
        const double code = shaped.channels[0].codes8[k];
        if (!pairs.has(k)) {
            nonzero_dropped += code != 0.0;
        } else {
            const float d = table.thickness[0][k];
            const double v = d > 0.0f ? std::min(255.0, double(d) / shaped.channels[0].scale) : 0.0;
            outside += std::abs(code - v) > tolerance * (1.0 + 1e-12);
        }
    }
    CHECK(nonzero_dropped == 0);
    CHECK(outside == 0);
    CHECK(encode_lut(shaped).size() < encode_lut(reduced).size());
}
