// lucent baker: tables reduced to what fixed lights can use.
//
// When the lights are fixed relative to the object (a prop lit by the sun
// of its scene, `lucent bake --light-dir` with an optional --light-cone), a
// runtime only ever reads the pairs (entry, exit) that those lights produce:
// the cell where a light's ray enters and the cell of the shaded point it
// reaches. reduce_to_lights() keeps those pairs and sets every other code to
// 0, which the PRANS codec stores almost for free (RAW keeps every byte);
// the file shrinks, the format and the runtime path stay as they are, and
// the values that the lights use are unchanged, code for code (within E
// codes, as every code, with --near-lossless E). The table then records its lights
// in an optional LIGHTS section (format/SPEC.md section 5.5) so that tools
// can say it is reduced; a reader that skips the section reads zeros (no
// material) for the pairs other lights would need.
//
// The pairs kept, per sampled direction L (each given direction, plus, with
// a cone, directions spread over the cap of that half-angle, about a voxel
// apart as seen across the grid):
//   - exit points: every cell's representative point and every vertex that
//     has a cell (what per-vertex shading reads);
//   - entry: the first hit of the ray from far along L towards the point
//     (the point itself when it is lit from the front);
//   - the pair (cell_of(entry), cell_of(exit)) and the pairs of the entry
//     cell's neighbours within `entry_radius` voxels, because a light-view
//     pass resolves the entry cell only to its texel.
#pragma once

#include "lucent/baker/lut.hpp"
#include "lucent/baker/pipeline.hpp"

#include <cstdint>
#include <vector>

namespace lucent {

struct FixedLights {
    std::vector<Vec3> directions;  // towards the lights, in the mesh's space; any non-zero length
    double cone_degrees = 0.0;     // half-angle of the cone around each direction, 0 to 90
    uint32_t entry_radius = 1;     // neighbour cells kept around each entry cell, in voxels
};

struct LightReduction {
    size_t directions = 0;  // directions sampled
    uint64_t pairs = 0;     // pairs i < j in the table
    uint64_t pairs_kept = 0;
};

// The directions reduce_to_lights() samples for `lights` on `grid`, unit
// length. Throws Error(Status::usage) for no direction, a zero direction or
// a cone outside 0..90 degrees.
std::vector<Vec3> fixed_light_samples(const FixedLights& lights, const Grid& grid);

// The pairs the sampled directions use, for a table of `cells`' cells with
// these endpoints (as make_lut() records them): packed index k is kept when
// bit k % 64 of kept[k / 64] is set.
struct LightPairs {
    LightReduction stats;
    std::vector<uint64_t> kept;
    bool has(uint64_t k) const { return pair_kept(kept, k); }
};
LightPairs light_pairs(const CellsResult& cells, const FixedLights& lights, Endpoints endpoints);

// The lights as a table records them (unit directions, the cone).
LutLights recorded_lights(const FixedLights& lights);

// Zeroes in every channel of `content` (baked from `cells`) the codes of the
// pairs no sampled direction uses, and records the lights in
// content.lights. Deterministic; parallel over directions.
LightReduction reduce_to_lights(const CellsResult& cells, const FixedLights& lights, LutContent& content);

}  // namespace lucent
