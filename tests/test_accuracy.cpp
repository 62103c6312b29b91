// The error metric (accuracy.hpp) and `lucent study`.
#include "lucent/baker/accuracy.hpp"
#include "lucent/baker/chords.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/pipeline.hpp"
#include "lucent/lut.hpp"

#include <catch2/catch.hpp>

#include <string>

using namespace lucent;

namespace {

struct Measured {
    AccuracyReport report;
    size_t bytes = 0;
};

Measured measure(const CellsResult& r, bool exact, Endpoints endpoints, uint32_t bits) {
    ChordsJob cj;
    cj.endpoints = endpoints;
    const ChordTable table = exact ? exact_chords(r.solid_ptrs, r.cells, cj) : voxel_chords(r.voxels, r.cells, cj);
    std::vector<std::string> names;
    for (const Solid& s : r.solids) names.push_back(s.name);
    const std::vector<uint8_t> bytes = encode_lut(make_lut(r.cells, endpoints, table, bits, names));
    Lut lut;
    REQUIRE(lut_load(bytes.data(), bytes.size(), lut) == LutResult::ok);
    AccuracyJob job;
    job.light_directions = 8;
    return {measure_accuracy(r, lut, job), bytes.size()};
}

// lucent's default (exact, surface, 8 bits) against the paper's
// configuration (voxel counting, centre endpoints, 8 bits) on `sample` at the
// paper's resolution n, by the metric of DESIGN.md section 4: at most a
// third of the error in no more bytes. Returns lucent's measurement.
Measured check_default_against_paper(const char* sample, uint32_t n) {
    CellsJob job;
    job.resolution = n;
    const CellsResult r = run_to_cells(load_scene(std::string(LUCENT_SOURCE_DIR) + "/samples/" + sample + ".glb"), job);
    const Measured lucent_default = measure(r, true, Endpoints::surface, 8);
    const Measured paper = measure(r, false, Endpoints::centre, 8);
    INFO(sample << " mean |error| in voxels: lucent " << lucent_default.report.lut.voxels.mean << " (" << lucent_default.bytes
                << " bytes), paper " << paper.report.lut.voxels.mean << " (" << paper.bytes << " bytes), tsm "
                << paper.report.tsm.voxels.mean);
    REQUIRE(lucent_default.report.samples > 1000);
    CHECK(lucent_default.report.samples == paper.report.samples);  // the same vertices and lights
    CHECK(lucent_default.report.lut.voxels.mean <= paper.report.lut.voxels.mean / 3.0);
    CHECK(lucent_default.bytes <= paper.bytes);
    return lucent_default;
}

}  // namespace

TEST_CASE("at the paper's resolution lucent's default has a third of the paper configuration's error in fewer bytes", "[accuracy]") {
    // Cube-cavity at 25 (the paper's Fig. 10).
    const Measured lucent_default = check_default_against_paper("cube-cavity", 25);
    // The cavity is in the light's path: TSM, which counts it, is worse.
    CHECK(lucent_default.report.lut.voxels.mean < lucent_default.report.tsm.voxels.mean);
    // The statistics are consistent.
    const ErrorStats& s = lucent_default.report.lut.voxels;
    CHECK(s.mean <= s.max);
    CHECK(s.p95 <= s.max);
    CHECK(lucent_default.report.lut.transmittance.max <= 1.0);
}

TEST_CASE("the exact table's error shrinks as the resolution grows", "[accuracy]") {
    const Scene scene = load_scene(std::string(LUCENT_SOURCE_DIR) + "/samples/torus.glb");
    double previous = 1e300;
    for (uint32_t n : {12u, 24u, 48u}) {
        CellsJob job;
        job.resolution = n;
        const CellsResult r = run_to_cells(scene, job);
        const Measured m = measure(r, true, Endpoints::surface, 16);
        // In mesh units (voxels shrink with n): the diagonal fraction.
        INFO("N " << n << ": mean " << m.report.lut.diagonal.mean << " of the diagonal");
        CHECK(m.report.lut.diagonal.mean < previous);
        previous = m.report.lut.diagonal.mean;
    }
}

TEST_CASE("the bottle at the paper's 56: lucent's default has at most a third of the paper configuration's error", "[accuracy]") {
    // Two media and the thin glass: the hardest of the paper's scenes for
    // the cells. Fewer light directions than docs/study.md's 16, same rule.
    const Measured lucent_default = check_default_against_paper("bottle", 56);
    // TSM counts the liquid as glass and loses it.
    CHECK(lucent_default.report.lut.voxels.mean * 5.0 < lucent_default.report.tsm.voxels.mean);
}
