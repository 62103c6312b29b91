// lucent baker: the stages chained, from a loaded Scene to its cells.
//
// run_to_cells() checks the scene (check.hpp), refuses it when a bake could
// not take it, picks the mesh to bake, and runs Grid (grid.hpp) and Cells
// (cells.hpp) over that mesh's baked media. Later stages (chords, LUT) start
// from its result.
#pragma once

#include "lucent/baker/cells.hpp"
#include "lucent/baker/check.hpp"
#include "lucent/baker/grid.hpp"
#include "lucent/baker/solids.hpp"

#include <functional>
#include <string>
#include <vector>

namespace lucent {

struct CellsJob {
    uint32_t resolution = default_resolution;
    std::vector<std::string> materials;  // as CheckSceneOptions::materials
    int mesh = -1;                       // -1: the only mesh with baked media
    bool self_intersections = true;      // check them (refusing the input if any)
    CellPoints cell_points = CellPoints::vertex;
    // Called as each stage starts ("check", "grid", "cells"), for progress
    // output; may be empty.
    std::function<void(const char* stage)> on_stage;
};

struct CellsResult {
    CellsResult() = default;
    // solid_ptrs point into solids: moving keeps them valid, copying would not.
    CellsResult(CellsResult&&) = default;
    CellsResult& operator=(CellsResult&&) = default;
    CellsResult(const CellsResult&) = delete;
    CellsResult& operator=(const CellsResult&) = delete;

    CheckReport report;
    int mesh = 0;
    std::vector<Solid> solids;  // the baked media of that mesh, in report order
    std::vector<const Solid*> solid_ptrs;
    Voxelization voxels;
    Cells cells;
};

// Throws Error(Status::invalid_input) with the check's reasons when the
// scene is not bakeable, Error(Status::usage) for a bad mesh index or when
// several meshes have baked media and none was chosen.
CellsResult run_to_cells(const Scene& scene, const CellsJob& job);

// The same for every mesh with baked media (in mesh order), checking the
// scene once: what a glTF output bakes, one table per mesh. With job.mesh
// set, only that mesh.
std::vector<CellsResult> run_to_cells_per_mesh(const Scene& scene, const CellsJob& job);

}  // namespace lucent
