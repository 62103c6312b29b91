// lucent check: what a bake would see, and whether it can bake.
#include "args.hpp"

#include "lucent/baker/check.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/load.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>

namespace lucent::cli {
namespace {

// With --json a refused input still gets a JSON answer on stdout, so tools
// need not parse stderr; the error is then reported as usual.
Scene load_for_check(const Args& args) {
    try {
        return load_scene(args.positional[0]);
    } catch (const Error& e) {
        if (args.has("json")) {
            nlohmann::ordered_json j;
            j["input"] = args.positional[0];
            j["bakeable"] = false;
            j["error"] = {{"status", status_name(e.status())}, {"exit_code", int(e.status())}, {"message", e.what()}};
            std::fputs((j.dump(2) + "\n").c_str(), stdout);
        }
        throw;
    }
}

int run_check(const Args& args) {
    const Scene scene = load_for_check(args);
    CheckSceneOptions options;
    options.materials = args.all("material");
    options.self_intersections = !args.has("no-self-intersections");
    const CheckReport report = check_scene(scene, options);
    const std::string text = args.has("json") ? check_report_json(report) : check_report_text(report);
    std::fputs(text.c_str(), stdout);
    if (!args.has("json"))
        for (const std::string& r : report.reasons) std::fprintf(stderr, "lucent: error: not bakeable: %s\n", r.c_str());
    return report.bakeable() ? 0 : int(Status::invalid_input);
}

}  // namespace

const Command check_command = {
    "check",
    "report what a bake would see in a mesh file",
    "IN [--json] [--material NAME]...",
    "Loads IN (.gltf .glb .obj .ply .stl .off) and reports its meshes, primitives,\n"
    "materials (which are translucent), node instances, and per medium whether it is\n"
    "closed, edge-manifold, consistently oriented, self-intersecting, its degenerate\n"
    "triangles, connected components and enclosed volume.\n"
    "Exit 0 when a bake can take the input, 3 when not (the reasons are listed).",
    {
        {"json", 0, "", "machine-readable output on stdout"},
        {"material", 'm', "NAME", "bake this material (repeatable); default: the translucent ones", true},
        {"no-self-intersections", 0, "", "skip the self-intersection test (fast on huge meshes)"},
    },
    1, 1, run_check};

}  // namespace lucent::cli
