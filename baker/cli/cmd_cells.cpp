// lucent cells: the grid, inside/outside and the exterior-visible cells.
#include "args.hpp"
#include "common.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/pipeline.hpp"

#include <nlohmann/json.hpp>


#include <cstdio>

namespace lucent::cli {
namespace {

int run_cells(const Args& args) {
    const Scene scene = load_scene(args.positional[0]);
    CellsJob job = cells_job_from(args);
    const bool surface = endpoints_from(args) == Endpoints::surface;
    // The output does not depend on the thread count.
    const auto threads = thread_limit_from(args);
    StageTimer timer(args);
    job.on_stage = [&](const char* name) { timer.stage(name); };
    const CellsResult r = run_to_cells(scene, job);
    const Grid& g = r.cells.grid;
    if (args.has("vdb")) write_vdb(r.solid_ptrs, r.voxels, r.cells, args.get("vdb"));
    const double voxel_volume = g.voxel_size * g.voxel_size * g.voxel_size;
    if (args.has("json")) {
        nlohmann::ordered_json j;
        j["input"] = scene.source_path;
        j["mesh"] = r.mesh;
        j["grid"] = {{"origin", g.origin}, {"voxel_size", g.voxel_size}, {"dims", g.dims}};
        j["endpoints"] = surface ? "surface" : "center";
        j["cells"] = r.cells.cells.size();
        j["vertices"] = r.cells.vertices;
        j["vertices_mapped"] = r.cells.vertices_mapped;
        j["exterior_voxels"] = r.cells.exterior_voxels;
        nlohmann::ordered_json media = nlohmann::ordered_json::array();
        for (size_t m = 0; m < r.solids.size(); ++m)
            media.push_back({{"name", r.solids[m].name},
                             {"inside_voxels", r.cells.inside_voxels[m]},
                             {"voxel_volume", double(r.cells.inside_voxels[m]) * voxel_volume},
                             {"visible_triangles", r.cells.visible_triangles[m]},
                             {"triangles", r.solids[m].triangles.size()}});
        j["media"] = media;
        nlohmann::ordered_json list = nlohmann::ordered_json::array();
        for (size_t id = 0; id < r.cells.cells.size(); ++id) {
            const Cell& c = r.cells.cells[id];
            list.push_back({{"id", id}, {"voxel", c.voxel}, {"point", c.point}, {"centre", c.centre}});
        }
        j["cell_list"] = list;
        std::fputs((j.dump(args.has("compact") ? -1 : 1) + "\n").c_str(), stdout);
        return 0;
    }
    std::printf("%s: mesh %d, grid %u x %u x %u, voxel %.6g, origin %.6g %.6g %.6g\n", scene.source_path.c_str(), r.mesh,
                g.dims[0], g.dims[1], g.dims[2], g.voxel_size, g.origin[0], g.origin[1], g.origin[2]);
    for (size_t m = 0; m < r.solids.size(); ++m)
        std::printf("  medium '%s': %zu inside voxels (volume %.6g), %zu of %zu triangles exterior-visible\n",
                    r.solids[m].name.c_str(), r.cells.inside_voxels[m], double(r.cells.inside_voxels[m]) * voxel_volume,
                    r.cells.visible_triangles[m], r.solids[m].triangles.size());
    std::printf("  cells: %zu; vertices mapped: %zu of %zu\n", r.cells.cells.size(), r.cells.vertices_mapped,
                r.cells.vertices);
    if (args.has("vdb")) std::printf("  wrote %s\n", args.get("vdb").c_str());
    return 0;
}

}  // namespace

const Command cells_command = {
    "cells",
    "voxelize with cavities and list the exterior-visible surface cells",
    "IN [--resolution N] [--endpoints surface|center] [--json] [--vdb OUT.vdb]",
    "Loads and checks IN, builds the grid (N voxels along the longest axis of the\n"
    "padded bounds), classifies every voxel centre exactly against every baked\n"
    "medium (enclosed cavities are outside), and finds the cells: voxels holding\n"
    "surface visible from outside, numbered along a Hilbert curve. Every vertex\n"
    "of a visible surface is mapped to a cell of its own surface.",
    {
        {"resolution", 'r', "N", "voxels along the longest axis (default 64, 4..512)"},
        {"endpoints", 0, "MODE", "representative point chords use: surface (default) or center"},
        {"json", 0, "", "machine-readable output on stdout (grid, cells, cell_list, ...)"},
        {"compact", 0, "", "with --json: one line"},
        {"vdb", 0, "OUT.vdb", "write the inside and cell grids as OpenVDB"},
        {"material", 'm', "NAME", "bake this material (repeatable); default: the translucent ones", true},
        {"mesh", 0, "INDEX", "the mesh to bake when several have baked media"},
        {"cell-points", 0, "MODE", "surface endpoints: vertex (default: a mesh vertex in the cell when there is one, best for per-vertex shading) or nearest (the surface point nearest the voxel centre, best for per-fragment)"},
        {"no-self-intersections", 0, "", "skip the self-intersection test of the check (unchecked input)"},
        {"threads", 'j', "K", "worker threads (default: all cores; the output is the same for any K)"},
        {"verbose", 'v', "", "report each stage's time on stderr (default when stderr is a terminal)"},
    },
    1, 1, run_cells};

}  // namespace lucent::cli
