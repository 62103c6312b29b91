// lucent baker, stage 3: the Grid, inside/outside per voxel and per medium.
//
// The grid is N divisions along the longest axis of the padded bounding box
// of the baked media, with cubic voxels and one voxel of padding on every
// side, so the outermost layer of voxel centres is always outside every
// medium (the flood fill of the exterior starts there).
//
// Inside/outside is decided exactly, per voxel centre and per medium, from
// the generalized winding number along grid lines: every line through voxel
// centres parallel to an axis is intersected with the triangles, and a
// centre is inside a medium when the signed crossings before it sum to a
// non-zero value. The line-in-triangle test uses exact orientation
// predicates with a symbolic perturbation of the line (simulation of
// simplicity), so a line through a shared edge or vertex, or along a face,
// is counted exactly once or not at all, never twice: grid-aligned input
// cannot flip the answer. Enclosed cavities (triangles facing into them)
// cancel to zero and are outside; nested media and coincident faces are
// classified per medium, each medium on its own triangles.
//
// OpenVDB 10's mesh-to-volume sign fills enclosed cavities, so OpenVDB is
// used here only to store and write the result (write_vdb in cells.hpp).
#pragma once

#include "lucent/baker/scene.hpp"
#include "lucent/baker/solids.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace lucent {

struct Grid {
    Vec3 origin{};            // minimum corner of voxel (0, 0, 0)
    double voxel_size = 0.0;  // edge length of the cubic voxels
    std::array<uint32_t, 3> dims{};

    size_t voxel_count() const { return size_t(dims[0]) * dims[1] * dims[2]; }
    // Linear index, x fastest.
    size_t index(uint32_t i, uint32_t j, uint32_t k) const { return (size_t(k) * dims[1] + j) * dims[0] + i; }
    Vec3 centre(uint32_t i, uint32_t j, uint32_t k) const {
        return {origin[0] + (i + 0.5) * voxel_size, origin[1] + (j + 0.5) * voxel_size,
                origin[2] + (k + 0.5) * voxel_size};
    }
    // The voxel containing p (clamped into the grid); on a voxel boundary
    // the voxel above it.
    std::array<uint32_t, 3> voxel_of(const Vec3& p) const;
};

// Default resolution: voxels along the longest axis.
constexpr uint32_t default_resolution = 64;
// Largest accepted resolution. The stages keep about (media + 4) bytes per
// voxel; 512^3 voxels is then about 0.7 GiB for one medium.
constexpr uint32_t max_resolution = 512;

// The grid of `resolution` divisions over the padded bounds of the solids.
// Throws Error(Status::usage) for a resolution outside [4, max_resolution]
// and Error(Status::invalid_input) for solids with no extent.
Grid make_grid(const std::vector<const Solid*>& solids, uint32_t resolution);

// One signed crossing of a grid line with a triangle.
struct Crossing {
    double t = 0.0;     // coordinate along the line's axis
    int8_t sign = 0;    // +1 entering the medium (going in +axis), -1 leaving
    uint16_t medium = 0;
    uint32_t triangle = 0;
    // The first voxel centre along the line at or past t: the crossing lies
    // between centres centre - 1 and centre, and counts before centre (a
    // centre exactly on a face is taken as just past it). Every stage reads
    // this rule from here rather than comparing t again.
    uint32_t centre = 0;
};

// Everything the later stages read about the grid.
struct Voxelization {
    Grid grid;
    size_t media = 0;
    // inside[m][grid.index(i, j, k)]: the centre lies inside medium m.
    std::vector<std::vector<uint8_t>> inside;
    // crossings[axis][line], sorted by t; the line of axis a through the
    // centres with the other two coordinates (u, v) = ((a+1)%3, (a+2)%3) is
    // line = v * dims[u] + u.
    std::array<std::vector<std::vector<Crossing>>, 3> crossings;
    size_t line_index(int axis, uint32_t u, uint32_t v) const {
        return size_t(v) * grid.dims[size_t((axis + 1) % 3)] + u;
    }
};

// Classifies every voxel centre against every solid (all of one mesh).
Voxelization voxelize(const std::vector<const Solid*>& solids, const Grid& grid);

}  // namespace lucent
