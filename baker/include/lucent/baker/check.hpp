// lucent baker: what a bake would see (`lucent check`).
//
// check_scene() runs the loader's Scene through the Solids stage and decides
// which media a bake would take and whether it can: every baked medium must
// be closed, edge-manifold, consistently oriented, free of self-intersections
// and enclose a positive volume (outward-facing triangles). Degenerate
// triangles are reported but do not block a bake: they bound no volume.
#pragma once

#include "lucent/baker/scene.hpp"
#include "lucent/baker/solids.hpp"

#include <string>
#include <vector>

namespace lucent {

struct CheckSceneOptions {
    // Materials to bake, by name. Empty: the translucent ones (glTF), or the
    // whole mesh for formats without materials.
    std::vector<std::string> materials;
    bool self_intersections = true;
};

struct MediumReport {
    std::string name;
    int mesh = 0;
    int material = -1;
    bool baked = false;         // a bake would take this medium
    size_t vertices = 0;        // original vertices
    size_t welded_vertices = 0;
    size_t triangles = 0;
    SolidCheck check;
    std::vector<std::string> problems;  // why it blocks a bake (baked media only)
};

struct CheckReport {
    const Scene* scene = nullptr;  // the scene the report describes (not owned)
    std::vector<MediumReport> media;
    std::vector<std::string> warnings;  // loader and check warnings
    std::vector<std::string> reasons;   // why the input is not bakeable
    bool bakeable() const { return reasons.empty(); }
};

// Throws Error(Status::usage) when a material named in options does not exist.
CheckReport check_scene(const Scene& scene, const CheckSceneOptions& options = {});
// The same over the scene's solids as build_solids(scene) made them (so a
// caller that needs them too welds once); report.media follows their order.
CheckReport check_scene(const Scene& scene, const std::vector<Solid>& solids, const CheckSceneOptions& options = {});

// The report as pretty-printed JSON (stable key order) and as text for people.
std::string check_report_json(const CheckReport& report);
std::string check_report_text(const CheckReport& report);

}  // namespace lucent
