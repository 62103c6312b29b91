// lucent check: what a bake would see, and whether it can bake.
#include "args.hpp"

#include "lucent/baker/check.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/load.hpp"

#include <cstdio>

namespace lucent::cli {
namespace {

int run_check(const Args& args) {
    const Scene scene = load_scene(args.positional[0]);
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
