// lucent sample: writes one of the paper's scenes.
#include "args.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/samples.hpp"
#include "lucent/baker/write.hpp"

#include <cstdio>

namespace lucent::cli {
namespace {

int run_sample(const Args& args) {
    if (args.has("list")) {
        for (const std::string& n : sample_names()) std::printf("%s\n", n.c_str());
        return 0;
    }
    if (args.positional.empty()) throw Error(Status::usage, "'lucent sample' needs NAME (one of: cube-cavity, torus, bottle)");
    if (!args.has("output")) throw Error(Status::usage, "'lucent sample' needs -o OUT");
    const Scene scene = make_sample(args.positional[0]);
    WriteOptions options;
    options.ascii = args.has("ascii");
    const std::string out = args.get("output");
    write_scene(scene, out, options);
    std::fprintf(stderr, "lucent: wrote sample '%s' (%zu vertices, %zu triangles) to %s\n", args.positional[0].c_str(),
                 scene.vertex_count(), scene.triangle_count(), out.c_str());
    return 0;
}

}  // namespace

const Command sample_command = {
    "sample",
    "write one of the paper's scenes (cube-cavity, torus, bottle)",
    "NAME -o OUT [--ascii] | --list",
    "Writes the sample scene NAME deterministically. The format follows OUT's\n"
    "extension: .glb, .gltf (+ .bin), .obj, .off, .ply, .stl. The geometry-only\n"
    "formats keep no materials.",
    {
        {"output", 'o', "OUT", "output file"},
        {"ascii", 0, "", "ASCII PLY/STL instead of binary"},
        {"list", 0, "", "list the sample names"},
    },
    0, 1, run_sample};

}  // namespace lucent::cli
