// lucent baker: rendering a baked asset (`lucent render`), to check the
// runtime half of the method and to reproduce the paper's figures.
//
// One directional light, one perspective camera, the baked meshes of the
// asset (every instance). A pixel shows the light that reaches it through
// the object: T_c = exp(-sum_k sigma_{k,c} d_k) (runtime/shaders, and the
// extension's "Attenuation"), where d is
//   lut           the table's thickness between the light's entry cell (a
//                 light-view pass of cell IDs, texel nearest the vertex)
//                 and the vertex's cell, per vertex, interpolated (the paper)
//   lut_fragment  the same per fragment: the fragment's cell from the grid
//                 (a 3D cell-ID texture), the entry cell at its light-view
//                 texel; needs no dense tessellation
//   tsm           the translucent shadow map's depth difference between the
//                 light-view depth at the vertex and the vertex's own
//                 depth: cavities count as material (the baseline)
//   exact         per pixel: the exact thickness from the point where the
//                 light enters (the first hit of a ray from the light) to
//                 the visible point, against the triangles (ground truth)
//   lambert       max(0, n . L), plain diffuse shading, for frame-time
//                 comparisons
// Each instance is lit on its own (its own light pass: objects do not
// shadow each other, as the light pass holds one table's cells).
// Two backends give the same image up to rasterization: `cpu` (a software
// rasterizer following OpenGL's rules) and `gl` (OpenGL 4.5 through EGL:
// Mesa's llvmpipe without a GPU). `exact` is CPU only.
#pragma once

#include "lucent/baker/gltf_bake.hpp"
#include "lucent/baker/scene.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace lucent {

enum class RenderMethod { lut, tsm, lut_fragment, exact, lambert };
enum class RenderBackend { cpu, gl };

struct RenderView {
    // Towards the light; normalized when used. The default lights the
    // object from behind and above, as the paper's figures do, so what the
    // camera sees is light that crossed the object.
    Vec3 light_dir = {-0.4, 0.5, -1.0};
    // The camera looks at the scene's centre from this direction, at a
    // distance that frames its bounding sphere.
    Vec3 view_dir = {0.0, 0.2, 1.0};
    double fov_y_degrees = 40.0;
    uint32_t width = 512, height = 512;
    uint32_t light_size = 1024;  // texels per side of the light-view pass
};

// Linear RGB, row 0 at the top.
struct Image {
    uint32_t width = 0, height = 0;
    std::vector<float> rgb;
};

// A baked asset prepared for rendering: per baked primitive the positions,
// indices and cell IDs in mesh space, its instances' transforms, the decoded
// table and each channel's sigma per colour.
struct RenderAsset;

// Throws Error(Status::invalid_input) for a file that is not a baked asset,
// Error(Status::io) when it cannot be read.
std::shared_ptr<const RenderAsset> load_render_asset(const std::string& path);

// The light-view pass of every instance together, as a backend computes
// it: cell ID + 1 per texel (0: no surface), light_size^2 texels, row 0 at
// the bottom as in GL; and the light-view depth of each texel.
struct LightPass {
    uint32_t size = 0;
    std::vector<uint32_t> cell_plus_one;
    std::vector<float> depth;  // light-view depth of the nearest surface, world units along -L
};
LightPass light_pass(const RenderAsset& asset, const RenderView& view, RenderBackend backend);

// The world-space ray through the centre of light-pass texel (x, y): it
// starts outside the scene on the light's side and travels along -L.
void light_texel_ray(const RenderAsset& asset, const RenderView& view, uint32_t x, uint32_t y, Vec3& origin,
                     Vec3& direction);

// Throws Error(Status::unsupported) for the gl backend when no OpenGL 4.5
// context can be created, and for exact on gl.
Image render(const RenderAsset& asset, const RenderView& view, RenderMethod method, RenderBackend backend);

// Root-mean-square difference per colour channel over the pixels where
// either image is not black (the background is black in both).
double image_rmse(const Image& a, const Image& b);

// Seconds per frame (light pass + shading pass, to glFinish) of `frames`
// frames on the gl backend, after one warm-up frame; for benchmarks.
std::vector<double> gl_frame_seconds(const RenderAsset& asset, const RenderView& view, RenderMethod method, int frames);

// PNG (8-bit, values clamped to [0, 1], no transfer curve) or EXR (float),
// by extension. Throws Error(Status::io) / Error(Status::usage).
void write_image(const Image& image, const std::string& path);

}  // namespace lucent
