// lucent baker: the error metric every accuracy claim uses
// (../shared/DESIGN.md, section 4).
//
// For a directional light L (towards the light) and a surface vertex v lit
// from behind (n . L < 0): the ray from far outside along -L towards v
// first hits the surface at the entry point e. The exact thickness is the
// length of [e, v] inside the media, against the triangles (ChordTracer).
// The estimates:
//   lut   the table's thickness between cell_of(e) and cell_of(v), as the
//         runtime reads it (the ideal entry map);
//   tsm   |v - e|, the depth difference of translucent shadow maps, which
//         counts cavities as material.
// Errors are taken over many light directions (a Fibonacci sphere) and every
// back-lit vertex of the baked media that has a cell (what the runtime
// shades through the table: enclosed walls and hidden media have none), in voxels and as a fraction of the
// bounding-box diagonal, and in transmittance |T - T_exact| with
// T = exp(-sum_k sigma_k d_k) per colour (sigma from each channel's
// material; TSM, knowing one medium, uses channel 0's).
#pragma once

#include "lucent/baker/pipeline.hpp"
#include "lucent/lut.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace lucent {

struct ErrorStats {
    double mean = 0.0, p95 = 0.0, max = 0.0;
};

struct MethodError {
    ErrorStats voxels;         // |d - d_exact| / voxel size (d summed over the media)
    ErrorStats diagonal;       // |d - d_exact| / bounding-box diagonal
    ErrorStats transmittance;  // |T - T_exact|, over the three colours
};

struct AccuracyReport {
    uint32_t light_directions = 0;
    size_t samples = 0;  // (direction, back-lit vertex) pairs measured
    MethodError lut, tsm;
};

struct AccuracyJob {
    uint32_t light_directions = 32;  // on a Fibonacci sphere
    // When not empty: these directions (towards the light, any length)
    // instead of the sphere; light_directions is then ignored.
    std::vector<std::array<double, 3>> directions;
    // sigma[c] per colour, per mesh unit, for channel c of the table; empty:
    // 1 per mesh unit for every channel.
    std::vector<std::array<double, 3>> sigma;
};

// The metric for the cells and solids of `cells` and the decoded table
// `lut` baked from them. Deterministic; parallel over directions.
AccuracyReport measure_accuracy(const CellsResult& cells, const Lut& lut, const AccuracyJob& job = {});

}  // namespace lucent
