// The whole bake as the tests run it: a loaded scene to one baked table.
#pragma once

#include "lucent/baker/chords.hpp"
#include "lucent/baker/gltf_bake.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/pipeline.hpp"

#include <string>
#include <vector>

namespace lucent::test {

// Resolution n, exact chords, surface endpoints, 8 bits; one channel for
// all media when merged.
inline BakedTable bake(const Scene& scene, uint32_t n, bool merged = false) {
    CellsJob job;
    job.resolution = n;
    const CellsResult r = run_to_cells(scene, job);
    ChordsJob cj;
    cj.merge_media = merged;
    std::vector<std::string> names;
    if (merged) names.push_back("all media");
    else
        for (const Solid& s : r.solids) names.push_back(s.name);
    const LutContent lut = make_lut(r.cells, cj.endpoints, exact_chords(r.solid_ptrs, r.cells, cj), 8, names);
    return baked_table(scene, r, merged, encode_lut(lut));
}

}  // namespace lucent::test
