// Internal: what the render backends share (render.cpp, render_gl.cpp).
#pragma once

#include "lucent/baker/grid.hpp"
#include "lucent/baker/render.hpp"
#include "lucent/baker/solids.hpp"
#include "lucent/lut.hpp"

#include <array>
#include <vector>

namespace lucent {

struct RenderTable {
    Lut lut;
    std::vector<std::array<float, 3>> sigma;  // per channel, per colour
    std::vector<Solid> solids;                // the media the channels measure (exact method)
    bool merged = false;                      // one channel for several media
    Grid grid;                                // the table's grid, for the exact tracer
};

struct RenderPrimitive {
    size_t table = 0;
    int mesh = 0;
    std::vector<std::array<float, 3>> positions;  // mesh space
    std::vector<std::array<float, 3>> normals;
    std::vector<uint32_t> indices;
    std::vector<uint32_t> cells;  // per vertex; no_cell for none
};

struct RenderInstance {
    size_t primitive = 0;
    Mat4 world = identity_matrix();
};

struct RenderAsset {
    Scene scene;
    std::vector<RenderTable> tables;
    std::vector<RenderPrimitive> primitives;
    std::vector<RenderInstance> instances;
    Vec3 centre{};
    double radius = 1.0;
};

// The light and camera of a view, as column-major matrices both backends use.
struct ViewSetup {
    std::array<float, 16> light_matrix{};   // world -> light clip (orthographic)
    std::array<float, 16> camera_matrix{};  // world -> camera clip (perspective)
    std::array<float, 3> light_dir{};       // towards the light, unit
    Vec3 light_u{}, light_v{};              // the light view's x and y axes (world)
    float light_depth_scale = 1.0f;         // world units per unit of light clip z
};

ViewSetup view_setup(const RenderAsset& asset, const RenderView& view);

// m * (p, 1) for a column-major 4x4.
std::array<float, 4> clip_of(const std::array<float, 16>& m, const std::array<float, 3>& p);
// An instance's transform applied in float, as the vertex shader does.
std::array<float, 3> world_of(const Mat4& m, const std::array<float, 3>& p);
// The light-pass texel of a light clip coordinate.
int light_texel(float clip, uint32_t size);
// A transform's linear part, column-major 3x3, in float as the shaders take it.
std::array<float, 9> linear_part(const Mat4& world);
// T per colour for world thicknesses d[k] of the table's channels.
std::array<float, 3> table_transmittance(const RenderTable& table, const float* d);
// The table's transmittance per colour between two cells (no_cell: 0).
std::array<float, 3> lut_transmittance(const RenderTable& table, uint32_t entry, uint32_t cell, const Mat4& world);

Image render_cpu(const RenderAsset& asset, const RenderView& view, RenderMethod method);
// Throws Error(Status::unsupported) when no OpenGL 4.5 context can be made.
Image render_gl(const RenderAsset& asset, const RenderView& view, RenderMethod method);
// The light pass of each backend, read back; the CPU's of one instance
// (only_instance >= 0) or of all.
LightPass light_pass_cpu(const RenderAsset& asset, const RenderView& view, int only_instance);
LightPass light_pass_gl(const RenderAsset& asset, const RenderView& view);
// The exact method's pixels: rows (row 0 at the bottom) from the visible
// world point and instance of each pixel (-1: background).
void exact_pixels(const RenderAsset& asset, const ViewSetup& s, const std::vector<std::array<float, 3>>& hit,
                  const std::vector<int>& hit_instance, std::vector<float>& rows);

}  // namespace lucent
