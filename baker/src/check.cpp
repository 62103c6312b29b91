// The check report: which media a bake would take, and what blocks it.
#include "lucent/baker/check.hpp"

#include "lucent/baker/error.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <sstream>

namespace lucent {
namespace {

using Json = nlohmann::ordered_json;

// A transform's linear part is a uniform scale (times a rotation) when its
// columns are orthogonal and of equal length; then thickness scales by one
// factor and a mesh-space LUT serves the instance exactly.
bool uniform_scale(const Mat4& m, double& scale) {
    const double c[3][3] = {{m[0], m[1], m[2]}, {m[4], m[5], m[6]}, {m[8], m[9], m[10]}};
    auto dot = [&](int a, int b) { return c[a][0] * c[b][0] + c[a][1] * c[b][1] + c[a][2] * c[b][2]; };
    const double l0 = dot(0, 0), l1 = dot(1, 1), l2 = dot(2, 2);
    scale = std::sqrt(l0);
    const double tol = 1e-6 * std::max({l0, l1, l2, 1e-300});
    return std::fabs(l0 - l1) <= tol && std::fabs(l0 - l2) <= tol && std::fabs(dot(0, 1)) <= tol &&
           std::fabs(dot(0, 2)) <= tol && std::fabs(dot(1, 2)) <= tol;
}

Json vec3(const Vec3& v) { return Json::array({v[0], v[1], v[2]}); }

std::string material_label(const Scene& scene, int material) {
    if (material < 0) return "(none)";
    const std::string& n = scene.materials[size_t(material)].name;
    return n.empty() ? "material " + std::to_string(material) : n;
}

}  // namespace

CheckReport check_scene(const Scene& scene, const CheckSceneOptions& options) {
    return check_scene(scene, build_solids(scene), options);
}

CheckReport check_scene(const Scene& scene, const std::vector<Solid>& solids, const CheckSceneOptions& options) {
    CheckReport report;
    report.scene = &scene;
    report.warnings = scene.warnings;
    for (const std::string& name : options.materials) {
        bool found = false;
        for (const Material& m : scene.materials) found = found || m.name == name;
        if (!found) throw Error(Status::usage, "no material named '" + name + "' in the input");
    }
    const bool has_materials = !scene.materials.empty();
    CheckOptions copts;
    copts.self_intersections = options.self_intersections;
    for (const Solid& solid : solids) {
        MediumReport m;
        m.name = solid.name;
        m.mesh = solid.mesh;
        m.material = solid.material;
        if (!options.materials.empty()) {
            for (const std::string& n : options.materials)
                m.baked = m.baked || (solid.material >= 0 && scene.materials[size_t(solid.material)].name == n);
        } else if (has_materials) {
            m.baked = solid.material >= 0 && scene.materials[size_t(solid.material)].translucent();
        } else {
            m.baked = true;  // OBJ/PLY/STL/OFF: the file is the object
        }
        m.vertices = solid.original_vertices;
        m.welded_vertices = solid.points.size();
        m.triangles = solid.triangles.size();
        // Self-intersections are computed for baked media only: they are the
        // expensive part and matter only for what is baked.
        CheckOptions o = copts;
        o.self_intersections = copts.self_intersections && m.baked;
        m.check = check_solid(solid, o);
        if (m.baked) {
            const SolidCheck& c = m.check;
            if (!c.closed()) m.problems.push_back("open: " + std::to_string(c.boundary_edges) + " boundary edge(s)");
            if (!c.edge_manifold()) m.problems.push_back("non-manifold: " + std::to_string(c.nonmanifold_edges) + " edge(s) with more than two triangles");
            if (!c.oriented()) m.problems.push_back("inconsistently oriented: " + std::to_string(c.misoriented_edges) + " edge(s)");
            if (c.self_intersecting())
                m.problems.push_back("self-intersecting: " + std::string(c.self_intersections_capped ? "at least " : "") +
                                     std::to_string(c.self_intersections) + " triangle pair(s)");
            if (c.closed() && c.edge_manifold() && c.oriented() && !(c.signed_volume > 0.0))
                m.problems.push_back(c.signed_volume < 0.0 ? "inside out: triangles face inwards (negative volume)" : "encloses no volume");
            for (const std::string& p : m.problems) report.reasons.push_back(m.name + ": " + p);
            if (c.degenerate_triangles)
                report.warnings.push_back(m.name + ": " + std::to_string(c.degenerate_triangles) + " degenerate triangle(s)");
        }
        report.media.push_back(std::move(m));
    }
    bool any_baked = false;
    for (const MediumReport& m : report.media) any_baked = any_baked || m.baked;
    if (!any_baked)
        report.reasons.push_back("no translucent material (KHR_materials_volume, KHR_materials_transmission or "
                                 "KHR_materials_diffuse_transmission); name one with --material NAME");
    for (const Instance& inst : scene.instances) {
        double s = 1.0;
        if (!uniform_scale(inst.world, s))
            report.warnings.push_back("node " + std::to_string(inst.node) + (inst.node_name.empty() ? "" : " '" + inst.node_name + "'") +
                                      " scales mesh " + std::to_string(inst.mesh) +
                                      " non-uniformly; one mesh-space LUT cannot give its thickness exactly");
    }
    return report;
}

std::string check_report_json(const CheckReport& report) {
    const Scene& scene = *report.scene;
    Json j;
    j["input"] = scene.source_path;
    j["format"] = scene.format;
    j["bakeable"] = report.bakeable();
    j["vertices"] = scene.vertex_count();
    j["triangles"] = scene.triangle_count();
    Json meshes = Json::array();
    for (size_t mi = 0; mi < scene.meshes.size(); ++mi) {
        const Mesh& mesh = scene.meshes[mi];
        Json jm;
        jm["index"] = mi;
        jm["name"] = mesh.name;
        Json prims = Json::array();
        for (const Primitive& p : mesh.primitives)
            prims.push_back({{"index", p.source_index}, {"material", p.material}, {"vertices", p.positions.size()}, {"triangles", p.triangle_count()}});
        jm["primitives"] = prims;
        Json insts = Json::array();
        for (const Instance& inst : scene.instances) {
            if (inst.mesh != int(mi)) continue;
            double s = 1.0;
            const bool uniform = uniform_scale(inst.world, s);
            Json ji;
            ji["node"] = inst.node;
            ji["name"] = inst.node_name;
            ji["matrix"] = inst.world;
            ji["determinant"] = linear_determinant(inst.world);
            ji["uniform_scale"] = uniform ? Json(s) : Json(nullptr);
            insts.push_back(ji);
        }
        jm["instances"] = insts;
        meshes.push_back(jm);
    }
    j["meshes"] = meshes;
    Json mats = Json::array();
    for (const Material& m : scene.materials) {
        Json jm;
        jm["name"] = m.name;
        jm["translucent"] = m.translucent();
        Json ext = Json::array();
        if (m.has_volume) ext.push_back("KHR_materials_volume");
        if (m.has_transmission) ext.push_back("KHR_materials_transmission");
        if (m.has_diffuse_transmission) ext.push_back("KHR_materials_diffuse_transmission");
        jm["extensions"] = ext;
        if (m.has_volume) {
            jm["attenuation_color"] = m.attenuation_color;
            jm["attenuation_distance"] = std::isfinite(m.attenuation_distance) ? Json(m.attenuation_distance) : Json(nullptr);
            jm["thickness_factor"] = m.thickness_factor;
        }
        mats.push_back(jm);
    }
    j["materials"] = mats;
    Json media = Json::array();
    for (const MediumReport& m : report.media) {
        const SolidCheck& c = m.check;
        Json jm;
        jm["name"] = m.name;
        jm["mesh"] = m.mesh;
        jm["material"] = m.material;
        jm["baked"] = m.baked;
        jm["vertices"] = m.vertices;
        jm["welded_vertices"] = m.welded_vertices;
        jm["triangles"] = m.triangles;
        jm["closed"] = c.closed();
        jm["edge_manifold"] = c.edge_manifold();
        jm["oriented"] = c.oriented();
        jm["self_intersecting"] = m.baked ? Json(c.self_intersecting()) : Json(nullptr);
        jm["self_intersections"] = m.baked ? Json(c.self_intersections) : Json(nullptr);
        jm["boundary_edges"] = c.boundary_edges;
        jm["nonmanifold_edges"] = c.nonmanifold_edges;
        jm["misoriented_edges"] = c.misoriented_edges;
        jm["degenerate_triangles"] = c.degenerate_triangles;
        jm["components"] = c.components;
        jm["volume"] = c.signed_volume;
        jm["bounds"] = {vec3(c.bounds[0]), vec3(c.bounds[1])};
        Json world = Json::array();
        for (const Instance& inst : scene.instances)
            if (inst.mesh == m.mesh) world.push_back({{"node", inst.node}, {"volume", c.signed_volume * std::fabs(linear_determinant(inst.world))}});
        jm["world_volume"] = world;
        jm["problems"] = m.problems;
        media.push_back(jm);
    }
    j["media"] = media;
    j["warnings"] = report.warnings;
    j["reasons"] = report.reasons;
    return j.dump(2) + "\n";
}

std::string check_report_text(const CheckReport& report) {
    const Scene& scene = *report.scene;
    std::ostringstream out;
    out << scene.source_path << " (" << scene.format << "): " << scene.meshes.size() << " mesh(es), "
        << scene.vertex_count() << " vertices, " << scene.triangle_count() << " triangles\n";
    for (size_t mi = 0; mi < scene.meshes.size(); ++mi) {
        const Mesh& mesh = scene.meshes[mi];
        size_t placed = 0;
        for (const Instance& inst : scene.instances) placed += inst.mesh == int(mi);
        out << "  mesh " << mi << (mesh.name.empty() ? "" : " '" + mesh.name + "'") << ": "
            << mesh.primitives.size() << " primitive(s), " << placed << " instance(s)\n";
        for (const Instance& inst : scene.instances) {
            if (inst.mesh != int(mi)) continue;
            double scale = 1.0;
            const bool uniform = uniform_scale(inst.world, scale);
            char buf[200];
            std::snprintf(buf, sizeof buf, "    instance: node %d%s%s%s, translation %.6g %.6g %.6g, %s %.6g\n", inst.node,
                          inst.node_name.empty() ? "" : " '", inst.node_name.c_str(), inst.node_name.empty() ? "" : "'",
                          inst.world[12], inst.world[13], inst.world[14], uniform ? "uniform scale" : "NON-UNIFORM scale, det",
                          uniform ? scale : linear_determinant(inst.world));
            out << buf;
        }
        for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
            const Primitive& p = mesh.primitives[pi];
            out << "    primitive " << p.source_index << ": material " << material_label(scene, p.material) << ", "
                << p.positions.size() << " vertices, " << p.triangle_count() << " triangles\n";
        }
    }
    for (const Material& m : scene.materials) {
        out << "  material '" << m.name << "': " << (m.translucent() ? "translucent" : "opaque");
        if (m.has_volume) {
            char buf[160];
            std::snprintf(buf, sizeof buf, " (attenuation colour %.4g %.4g %.4g, distance %.4g)", m.attenuation_color[0],
                          m.attenuation_color[1], m.attenuation_color[2], m.attenuation_distance);
            out << buf;
        }
        out << "\n";
    }
    for (const MediumReport& m : report.media) {
        const SolidCheck& c = m.check;
        char vol[64];
        std::snprintf(vol, sizeof vol, "%.6g", c.signed_volume);
        out << "  medium '" << m.name << "'" << (m.baked ? " [baked]" : "") << ": " << m.triangles << " triangles, "
            << m.welded_vertices << " welded vertices, " << c.components << " component(s), volume " << vol << "\n"
            << "    closed " << (c.closed() ? "yes" : "no") << ", edge-manifold " << (c.edge_manifold() ? "yes" : "no")
            << ", oriented " << (c.oriented() ? "yes" : "no") << ", self-intersecting "
            << (m.baked ? (c.self_intersecting() ? "yes" : "no") : "not checked") << ", degenerate triangles "
            << c.degenerate_triangles << "\n";
    }
    for (const std::string& w : report.warnings) out << "  warning: " << w << "\n";
    if (report.bakeable()) {
        out << "bakeable: yes\n";
    } else {
        out << "bakeable: no\n";
        for (const std::string& r : report.reasons) out << "  reason: " << r << "\n";
    }
    return out.str();
}

}  // namespace lucent
