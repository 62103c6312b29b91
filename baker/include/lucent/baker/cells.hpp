// lucent baker, stage 4: Cells, the exterior-visible surface voxels.
//
// A cell is a voxel that holds surface which can be seen or lit from outside.
// Which surface that is comes from the grid lines of voxelize(): the voxel
// centres outside every medium that connect to the grid's boundary without
// crossing a triangle are the exterior; along every grid line, the first
// triangle crossed when leaving an exterior centre is exterior-visible. A
// triangle no grid line crosses (smaller than a voxel) takes the visibility
// of its connected surface component. Cells are the voxels that overlap a
// visible triangle, so the walls of enclosed cavities get none, while open
// cavities (the inside of a cup, the hole of a torus) do. A thin wall cannot
// leak: the exterior is connected only along segments that cross no
// triangle, however close two surfaces are.
//
// Cells are numbered 0..M-1 along a 3D Hilbert curve of their voxel
// coordinates (hilbert.hpp). Each has two representative points: the voxel
// centre (the paper's) and a point of a visible triangle inside the voxel
// (CellPoints: a mesh vertex when the voxel holds one, by default).
//
// Every original vertex of a visible surface component is mapped to a cell
// that holds its own component: its voxel's cell when that holds it, else the
// nearest such cell (by representative point) within two voxels, else the
// nearest of all its component's cells. Vertices of surfaces no light
// reaches from outside (enclosed cavity walls, media hidden inside others)
// get no_cell.
#pragma once

#include "lucent/baker/grid.hpp"
#include "lucent/packed.hpp"  // no_cell

#include <array>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace lucent {

enum class Endpoints { surface, centre };

struct Cell {
    std::array<uint32_t, 3> voxel{};
    Vec3 point{};   // on a visible triangle, inside the voxel
    Vec3 centre{};  // the voxel's centre
    const Vec3& endpoint(Endpoints e) const { return e == Endpoints::surface ? point : centre; }
};

struct Cells {
    Grid grid;
    std::vector<Cell> cells;  // index = cell ID, in Hilbert order
    std::unordered_map<size_t, uint32_t> cell_of_voxel;  // grid.index -> ID
    // vertex_cell[s][k][v]: the cell of original vertex v of source k
    // (Solid::sources[k]) of solid s, or no_cell.
    std::vector<std::vector<std::vector<uint32_t>>> vertex_cell;
    size_t vertices = 0;
    size_t vertices_mapped = 0;
    size_t exterior_voxels = 0;
    std::vector<size_t> inside_voxels;       // per solid
    std::vector<size_t> visible_triangles;   // per solid

    uint32_t cell_at(const std::array<uint32_t, 3>& voxel) const {
        auto it = cell_of_voxel.find(grid.index(voxel[0], voxel[1], voxel[2]));
        return it == cell_of_voxel.end() ? no_cell : it->second;
    }
};

// Cells of the solids voxelize() classified (the same solids, same order).
// Where a cell's representative surface point goes (`--cell-points`).
enum class CellPoints {
    // A vertex of a visible triangle inside the voxel and mapped to the cell,
    // the one nearest the point below, when the voxel holds one; else the
    // point below. Per-vertex shading (the paper's) reads the table at those
    // vertices, so their chords are exact at that end: the default.
    vertex,
    // The centroid of the visible triangle part nearest the voxel's centre:
    // central in the voxel, better for per-fragment blending.
    nearest,
};

Cells extract_cells(const std::vector<const Solid*>& solids, const Voxelization& vox, CellPoints points = CellPoints::vertex);

// Writes the inside grids (BoolGrid "inside_<name>", one per solid) and the
// cell grid (Int32Grid "cells", cell IDs, background -1) as an OpenVDB file
// whose index space has voxel (i, j, k)'s centre at integer (i, j, k).
// Throws Error(Status::io) when the file cannot be written.
void write_vdb(const std::vector<const Solid*>& solids, const Voxelization& vox, const Cells& cells,
               const std::string& path);

}  // namespace lucent
