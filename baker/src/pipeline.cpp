#include "lucent/baker/pipeline.hpp"

#include "lucent/baker/error.hpp"

#include <set>

namespace lucent {

namespace {

// The check, once for the whole scene; throws when it is not bakeable.
CheckReport checked(const Scene& scene, const CellsJob& job, const std::vector<Solid>& all) {
    CheckSceneOptions copts;
    copts.materials = job.materials;
    copts.self_intersections = job.self_intersections;
    CheckReport report = check_scene(scene, all, copts);
    if (!report.bakeable()) {
        std::string why;
        for (const std::string& reason : report.reasons) why += "\n  " + reason;
        throw Error(Status::invalid_input, "not bakeable:" + why);
    }
    return report;
}

// Grid and cells of one mesh's baked media, taken out of `all`.
CellsResult cells_of_mesh(std::vector<Solid>& all, const CheckReport& report, int mesh, const CellsJob& job) {
    auto stage = [&](const char* name) {
        if (job.on_stage) job.on_stage(name);
    };
    CellsResult r;
    r.report = report;
    r.mesh = mesh;
    for (size_t i = 0; i < all.size(); ++i)
        if (report.media[i].baked && all[i].mesh == mesh) r.solids.push_back(std::move(all[i]));
    for (const Solid& s : r.solids) r.solid_ptrs.push_back(&s);
    stage("grid");
    const Grid grid = make_grid(r.solid_ptrs, job.resolution);
    r.voxels = voxelize(r.solid_ptrs, grid);
    stage("cells");
    r.cells = extract_cells(r.solid_ptrs, r.voxels, job.cell_points);
    return r;
}

std::set<int> baked_meshes(const CheckReport& report) {
    std::set<int> meshes;
    for (const MediumReport& m : report.media)
        if (m.baked) meshes.insert(m.mesh);
    return meshes;
}

}  // namespace

CellsResult run_to_cells(const Scene& scene, const CellsJob& job) {
    if (job.on_stage) job.on_stage("check");
    std::vector<Solid> all = build_solids(scene);
    const CheckReport report = checked(scene, job, all);
    const std::set<int> meshes = baked_meshes(report);
    int mesh = 0;
    if (job.mesh >= 0) {
        if (!meshes.count(job.mesh))
            throw Error(Status::usage, "mesh " + std::to_string(job.mesh) + " has no baked media");
        mesh = job.mesh;
    } else if (meshes.size() > 1) {
        throw Error(Status::usage, std::to_string(meshes.size()) + " meshes have baked media; choose one with --mesh N");
    } else {
        mesh = *meshes.begin();
    }
    CellsResult r = cells_of_mesh(all, report, mesh, job);
    if (job.on_stage) job.on_stage("done");
    return r;
}

std::vector<CellsResult> run_to_cells_per_mesh(const Scene& scene, const CellsJob& job) {
    if (job.mesh >= 0) {
        std::vector<CellsResult> one;
        one.push_back(run_to_cells(scene, job));
        return one;
    }
    if (job.on_stage) job.on_stage("check");
    std::vector<Solid> all = build_solids(scene);
    const CheckReport report = checked(scene, job, all);
    std::vector<CellsResult> out;
    for (int mesh : baked_meshes(report)) out.push_back(cells_of_mesh(all, report, mesh, job));
    if (job.on_stage) job.on_stage("done");
    return out;
}

}  // namespace lucent
