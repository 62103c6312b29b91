#include "lucent/baker/pipeline.hpp"

#include "lucent/baker/error.hpp"

#include <set>

namespace lucent {

CellsResult run_to_cells(const Scene& scene, const CellsJob& job) {
    CellsResult r;
    auto stage = [&](const char* name) {
        if (job.on_stage) job.on_stage(name);
    };
    stage("check");
    CheckSceneOptions copts;
    copts.materials = job.materials;
    copts.self_intersections = job.self_intersections;
    std::vector<Solid> all = build_solids(scene);
    r.report = check_scene(scene, all, copts);
    if (!r.report.bakeable()) {
        std::string why;
        for (const std::string& reason : r.report.reasons) why += "\n  " + reason;
        throw Error(Status::invalid_input, "not bakeable:" + why);
    }
    std::set<int> meshes;
    for (const MediumReport& m : r.report.media)
        if (m.baked) meshes.insert(m.mesh);
    if (job.mesh >= 0) {
        if (!meshes.count(job.mesh))
            throw Error(Status::usage, "mesh " + std::to_string(job.mesh) + " has no baked media");
        r.mesh = job.mesh;
    } else if (meshes.size() > 1) {
        throw Error(Status::usage, std::to_string(meshes.size()) + " meshes have baked media; choose one with --mesh N");
    } else {
        r.mesh = *meshes.begin();
    }
    for (size_t i = 0; i < all.size(); ++i)
        if (r.report.media[i].baked && all[i].mesh == r.mesh) r.solids.push_back(std::move(all[i]));
    for (const Solid& s : r.solids) r.solid_ptrs.push_back(&s);
    stage("grid");
    const Grid grid = make_grid(r.solid_ptrs, job.resolution);
    r.voxels = voxelize(r.solid_ptrs, grid);
    stage("cells");
    r.cells = extract_cells(r.solid_ptrs, r.voxels);
    stage("done");
    return r;
}

}  // namespace lucent
