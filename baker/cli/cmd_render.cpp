// lucent render: a baked asset lit by one directional light, by the LUT,
// translucent shadow maps, exact ray casting or Lambert (render.hpp).
#include "args.hpp"
#include "common.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/render.hpp"

#include <chrono>
#include <cstdio>
#include <string>

namespace lucent::cli {
namespace {

int run_render(const Args& args) {
    if (!args.has("output")) throw Error(Status::usage, "missing -o OUT.png|OUT.exr");
    const std::string out = args.get("output");
    const std::string method_name = args.get("method", "lut"), backend_name = args.get("backend", "gl");
    RenderMethod method;
    if (method_name == "lut") method = RenderMethod::lut;
    else if (method_name == "tsm") method = RenderMethod::tsm;
    else if (method_name == "exact") method = RenderMethod::exact;
    else if (method_name == "lambert") method = RenderMethod::lambert;
    else if (method_name == "lut-fragment") method = RenderMethod::lut_fragment;
    else throw Error(Status::usage, "--method must be lut, lut-fragment, tsm, exact or lambert, not '" + method_name + "'");
    if (backend_name != "gl" && backend_name != "cpu") throw Error(Status::usage, "--backend must be gl or cpu");
    RenderView view;
    if (args.has("light-dir")) view.light_dir = parse_vec3("light-dir", args.get("light-dir"));
    if (args.has("view")) view.view_dir = parse_vec3("view", args.get("view"));
    if (args.has("size")) {
        unsigned w = 0, h = 0;
        char tail = 0;
        if (std::sscanf(args.get("size").c_str(), "%ux%u%c", &w, &h, &tail) != 2 || w == 0 || h == 0 || w > 16384 || h > 16384)
            throw Error(Status::usage, "--size takes WxH (1..16384 each), not '" + args.get("size") + "'");
        view.width = w;
        view.height = h;
    }
    if (args.has("light-size")) view.light_size = parse_uint("light-size", args.get("light-size"), 16, 16384);
    const auto threads = thread_limit_from(args);
    const auto asset = load_render_asset(args.positional[0]);
    const auto start = std::chrono::steady_clock::now();
    const Image image = render(*asset, view, method, backend_name == "gl" ? RenderBackend::gl : RenderBackend::cpu);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    write_image(image, out);
    std::printf("%s: %ux%u, method %s, backend %s, %.3f s", out.c_str(), image.width, image.height, method_name.c_str(),
                backend_name.c_str(), seconds);
    if (args.has("exact-from") && !args.has("compare-exact")) throw Error(Status::usage, "--exact-from needs --compare-exact");
    if (args.has("compare-exact")) {
        // The ground truth of another bake of the same geometry, for a table
        // whose own exact image is not the truth (media merged into one).
        const auto truth = args.has("exact-from") ? load_render_asset(args.get("exact-from")) : asset;
        const Image exact = method == RenderMethod::exact && !args.has("exact-from")
                                ? image
                                : render(*truth, view, RenderMethod::exact, RenderBackend::cpu);
        std::printf(", RMSE against exact %.5f", image_rmse(image, exact));
    }
    std::printf("\n");
    return 0;
}

}  // namespace

const Command render_command = {
    "render",
    "render a baked asset lit through its thickness table (or by TSM, exact, Lambert)",
    "FILE.glb|FILE.gltf -o OUT.png|OUT.exr [--backend gl|cpu] [--method lut|lut-fragment|tsm|exact|lambert]\n"
    "       [--light-dir X,Y,Z] [--view X,Y,Z] [--size WxH] [--light-size N] [--compare-exact [--exact-from FILE]]",
    "Renders the baked meshes of FILE (a baked .glb or .gltf) under one\n"
    "directional light: each pixel is the light transmitted through the object,\n"
    "T = exp(-sum_k sigma_k d_k) with sigma from KHR_materials_volume. lut reads\n"
    "d from the table between the light's entry cell (a light-view pass) and the\n"
    "vertex's cell, per vertex (the paper); lut-fragment does the same per\n"
    "fragment, with the fragment's cell from a 3D cell-ID texture; tsm uses the depth below the\n"
    "light-view surface (translucent shadow maps: cavities count as material);\n"
    "exact ray-casts the exact thickness per pixel (ground truth, CPU only);\n"
    "lambert is plain diffuse shading. The gl backend runs runtime/shaders\n"
    "through EGL (Mesa's llvmpipe without a GPU); cpu is a software rasterizer\n"
    "with the same equations. Each instance is lit on its own (objects do not\n"
    "shadow each other).",
    {
        {"output", 'o', "OUT", "the image: .png (8-bit, clamped) or .exr (float)"},
        {"backend", 0, "NAME", "gl (default) or cpu"},
        {"method", 0, "NAME", "lut (default), lut-fragment, tsm, exact or lambert"},
        {"light-dir", 0, "X,Y,Z", "direction towards the light (default -0.4,0.5,-1: behind the object)"},
        {"view", 0, "X,Y,Z", "direction from the object to the camera (default 0,0.2,1)"},
        {"size", 0, "WxH", "image size (default 512x512)"},
        {"light-size", 0, "N", "light-view pass texels per side (default 1024)"},
        {"compare-exact", 0, "", "also render the exact image and print this image's RMSE against it"},
        {"exact-from", 0, "FILE", "with --compare-exact: the exact image of this bake of the same geometry (e.g. separate media)"},
        {"threads", 'j', "K", "worker threads of the cpu backend (default: all cores)"},
    },
    1, 1, run_render};

}  // namespace lucent::cli
