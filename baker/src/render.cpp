// Rendering a baked asset: the asset's preparation, the view set-up both
// backends share, and the CPU backend (a rasterizer that follows OpenGL's
// rules: pixel centres, 1/256-pixel snapping, the top-left fill rule,
// perspective-correct interpolation, depth test LESS).
#include "render_internal.hpp"

#include "lucent/baker/chords.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/exr.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/solids.hpp"
#include "lucent/baker/vec3.hpp"

#include "first_hit.hpp"

#include <tbb/parallel_for.h>

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace lucent {
namespace {

Vec3 normalized(const Vec3& v) {
    const double l = length(v);
    return l > 0 ? mul(v, 1.0 / l) : Vec3{0, 1, 0};
}

std::array<float, 3> to_float(const Vec3& v) { return {float(v[0]), float(v[1]), float(v[2])}; }

}  // namespace

// ---- The asset ----------------------------------------------------------------

std::shared_ptr<const RenderAsset> load_render_asset(const std::string& path) {
    auto asset = std::make_shared<RenderAsset>();
    asset->scene = load_scene(path);
    const Scene& scene = asset->scene;
    BakedAsset baked = read_baked_gltf(path);
    const std::vector<Solid> solids = build_solids(scene);
    for (BakedTable& t : baked.tables) {
        RenderTable table;
        if (lut_load(t.tlut.data(), t.tlut.size(), table.lut) != LutResult::ok)
            throw Error(Status::invalid_input, "'" + path + "': a table does not decode (run lucent validate)");
        for (const BakedChannel& c : t.channels) {
            const Material& m = scene.materials.at(size_t(c.material));
            std::array<float, 3> sigma{};
            for (size_t k = 0; k < 3; ++k)
                sigma[k] = m.has_volume ? volume_sigma(float(m.attenuation_color[k]), float(m.attenuation_distance)) : 0.0f;
            table.sigma.push_back(sigma);
        }
        // The exact method's media: the solids of this mesh's channels.
        for (const Solid& s : solids)
            if (s.mesh == t.mesh)
                for (const BakedChannel& c : t.channels)
                    if (std::find(c.media.begin(), c.media.end(), s.material) != c.media.end()) {
                        table.solids.push_back(s);
                        break;
                    }
        table.merged = t.channels.size() == 1 && t.channels[0].media.size() > 1;
        const LutGrid& g = table.lut.grid();
        table.grid.origin = g.origin;
        table.grid.voxel_size = g.voxel_size;
        table.grid.dims = g.dims;
        const size_t table_index = asset->tables.size();
        for (const BakedPrimitive& bp : t.primitives) {
            RenderPrimitive p;
            p.table = table_index;
            p.mesh = bp.mesh;
            const Mesh& mesh = scene.meshes.at(size_t(bp.mesh));
            const Primitive* src = nullptr;
            for (const Primitive& q : mesh.primitives)
                if (q.source_index == bp.primitive) src = &q;
            if (!src || src->positions.size() != bp.cells.size())
                throw Error(Status::invalid_input, "'" + path + "': a baked primitive's cells do not match its vertices");
            for (const Vec3& v : src->positions) p.positions.push_back(to_float(v));
            p.indices = src->indices;
            p.cells = bp.cells;
            p.normals = src->normals;
            if (p.normals.size() != p.positions.size()) {
                // Area-weighted vertex normals for lambert.
                std::vector<Vec3> n(p.positions.size(), Vec3{0, 0, 0});
                for (size_t t3 = 0; t3 + 2 < src->indices.size(); t3 += 3) {
                    const uint32_t a = src->indices[t3], b = src->indices[t3 + 1], c = src->indices[t3 + 2];
                    const Vec3 f = cross(sub(src->positions[b], src->positions[a]), sub(src->positions[c], src->positions[a]));
                    for (uint32_t v : {a, b, c}) n[v] = add(n[v], f);
                }
                p.normals.clear();
                for (const Vec3& v : n) p.normals.push_back(to_float(normalized(v)));
            }
            asset->primitives.push_back(std::move(p));
        }
        asset->tables.push_back(std::move(table));
    }
    for (size_t pi = 0; pi < asset->primitives.size(); ++pi)
        for (const Instance& inst : scene.instances)
            if (inst.mesh == asset->primitives[pi].mesh) asset->instances.push_back({pi, inst.world});
    if (asset->instances.empty()) throw Error(Status::invalid_input, "'" + path + "': no node places a baked mesh");
    // The bounding sphere of every placed vertex (centre of the box).
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (const RenderInstance& inst : asset->instances)
        for (const auto& p : asset->primitives[inst.primitive].positions) {
            const Vec3 w = transform_point(inst.world, {p[0], p[1], p[2]});
            for (size_t a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], w[a]);
                hi[a] = std::max(hi[a], w[a]);
            }
        }
    asset->centre = mul(add(lo, hi), 0.5);
    asset->radius = std::max(0.5 * length(sub(hi, lo)), 1e-12);
    return asset;
}

// ---- The view -----------------------------------------------------------------

ViewSetup view_setup(const RenderAsset& asset, const RenderView& view) {
    ViewSetup s;
    const Vec3 c = asset.centre;
    const double r = asset.radius;
    // Light: orthographic along -L over the bounding sphere. Light-view
    // coordinates: x, y in [-1, 1] across, z = -dot(p - c, L) / r (smaller
    // is nearer the light, as a depth test LESS wants).
    const Vec3 w = normalized(view.light_dir);
    const Vec3 ref = std::fabs(w[1]) < 0.99 ? Vec3{0, 1, 0} : Vec3{1, 0, 0};
    const Vec3 u = normalized(cross(ref, w)), v = cross(w, u);
    s.light_dir = to_float(w);
    s.light_u = u;
    s.light_v = v;
    // Column-major 4x4: clip = M * (p, 1).
    s.light_matrix = {float(u[0] / r), float(v[0] / r), float(-w[0] / r), 0,
                      float(u[1] / r), float(v[1] / r), float(-w[1] / r), 0,
                      float(u[2] / r), float(v[2] / r), float(-w[2] / r), 0,
                      float(-dot(u, c) / r), float(-dot(v, c) / r), float(dot(w, c) / r), 1};
    s.light_depth_scale = float(r);  // world units per unit of light z
    // Camera: perspective, framing the sphere.
    const double fov = view.fov_y_degrees * M_PI / 180.0;
    const Vec3 back = normalized(view.view_dir);
    const double dist = r / std::sin(fov / 2) * 1.02;
    const Vec3 eye = add(c, mul(back, dist));
    const Vec3 cref = std::fabs(back[1]) < 0.99 ? Vec3{0, 1, 0} : Vec3{0, 0, 1};
    const Vec3 cx = normalized(cross(cref, back)), cy = cross(back, cx);
    const double n = std::max(dist - 1.05 * r, dist * 1e-3), f = dist + 1.05 * r;
    const double aspect = double(view.width) / double(view.height), t = std::tan(fov / 2);
    const double p00 = 1 / (aspect * t), p11 = 1 / t, p22 = -(f + n) / (f - n), p32 = -2 * f * n / (f - n);
    // view matrix rows: cx, cy, back; translation -R eye.
    const double tx = -dot(cx, eye), ty = -dot(cy, eye), tz = -dot(back, eye);
    s.camera_matrix = {float(p00 * cx[0]), float(p11 * cy[0]), float(p22 * back[0]), float(-back[0]),
                       float(p00 * cx[1]), float(p11 * cy[1]), float(p22 * back[1]), float(-back[1]),
                       float(p00 * cx[2]), float(p11 * cy[2]), float(p22 * back[2]), float(-back[2]),
                       float(p00 * tx), float(p11 * ty), float(p22 * tz + p32), float(-tz)};
    return s;
}

std::array<float, 4> clip_of(const std::array<float, 16>& m, const std::array<float, 3>& p) {
    std::array<float, 4> out{};
    for (int r = 0; r < 4; ++r) out[size_t(r)] = m[size_t(r)] * p[0] + m[size_t(4 + r)] * p[1] + m[size_t(8 + r)] * p[2] + m[size_t(12 + r)];
    return out;
}

std::array<float, 3> world_of(const Mat4& m, const std::array<float, 3>& p) {
    std::array<float, 3> out{};
    for (int r = 0; r < 3; ++r)
        out[size_t(r)] = float(m[size_t(r)]) * p[0] + float(m[size_t(4 + r)]) * p[1] + float(m[size_t(8 + r)]) * p[2] + float(m[size_t(12 + r)]);
    return out;
}

int light_texel(float clip, uint32_t size) {
    const int t = int(std::floor((clip * 0.5f + 0.5f) * float(size)));
    return std::clamp(t, 0, int(size) - 1);
}

std::array<float, 9> linear_part(const Mat4& world) {
    return {float(world[0]), float(world[1]), float(world[2]), float(world[4]), float(world[5]),
            float(world[6]), float(world[8]), float(world[9]), float(world[10])};
}

std::array<float, 3> table_transmittance(const RenderTable& table, const float* d) {
    const size_t channels = table.sigma.size();
    std::array<float, 3> t{};
    float sigma[16];
    for (size_t c = 0; c < 3; ++c) {
        for (size_t k = 0; k < channels; ++k) sigma[k] = table.sigma[k][c];
        t[c] = transmittance(sigma, d, channels);
    }
    return t;
}

std::array<float, 3> lut_transmittance(const RenderTable& table, uint32_t entry, uint32_t cell, const Mat4& world) {
    if (entry == no_cell || cell == no_cell || entry >= table.lut.cell_count() || cell >= table.lut.cell_count()) return {0, 0, 0};
    const auto& pi = table.lut.cells()[entry].point;
    const auto& pj = table.lut.cells()[cell].point;
    const float a[3] = {float(pi[0]), float(pi[1]), float(pi[2])}, b[3] = {float(pj[0]), float(pj[1]), float(pj[2])};
    const std::array<float, 9> m = linear_part(world);
    float d[16];
    for (uint32_t k = 0; k < table.lut.channel_count(); ++k) d[k] = world_thickness(table.lut.thickness(entry, cell, k), m.data(), a, b);
    return table_transmittance(table, d);
}

// ---- The CPU rasterizer ---------------------------------------------------------

namespace {

constexpr size_t attribute_count = 8;
using Attributes = std::array<float, attribute_count>;

struct ClipVertex {
    std::array<float, 4> clip;
    Attributes attr{};  // interpolated per fragment
};

// Rasterizes one triangle into a W x H target (row 0 at the bottom, as in
// GL); calls fragment(x, y, z, attr) for each covered pixel centre whose
// depth passes LESS against depth[], and stores the depth.
template <class Fragment>
void raster_triangle(const ClipVertex* v, uint32_t width, uint32_t height, std::vector<float>& depth, Fragment&& fragment) {
    double sx[3], sy[3], sz[3], iw[3];
    for (int k = 0; k < 3; ++k) {
        const auto& c = v[k].clip;
        if (!(c[3] > 0)) return;  // behind the eye: the views keep every vertex in front
        iw[k] = 1.0 / double(c[3]);
        // Window coordinates snapped to 1/256 pixel, as GL rasterizers do.
        sx[k] = std::round((double(c[0]) * iw[k] * 0.5 + 0.5) * width * 256.0) / 256.0;
        sy[k] = std::round((double(c[1]) * iw[k] * 0.5 + 0.5) * height * 256.0) / 256.0;
        sz[k] = double(c[2]) * iw[k] * 0.5 + 0.5;
    }
    double area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sx[2] - sx[0]) * (sy[1] - sy[0]);
    if (area == 0) return;
    // Counter-clockwise order for the edge functions below.
    int o[3] = {0, 1, 2};
    if (area < 0) {
        std::swap(o[1], o[2]);
        area = -area;
    }
    const double X[3] = {sx[o[0]], sx[o[1]], sx[o[2]]}, Y[3] = {sy[o[0]], sy[o[1]], sy[o[2]]};
    const int x0 = std::max(0, int(std::floor(std::min({X[0], X[1], X[2]}) - 0.5)));
    const int x1 = std::min(int(width) - 1, int(std::ceil(std::max({X[0], X[1], X[2]}) - 0.5)));
    const int y0 = std::max(0, int(std::floor(std::min({Y[0], Y[1], Y[2]}) - 0.5)));
    const int y1 = std::min(int(height) - 1, int(std::ceil(std::max({Y[0], Y[1], Y[2]}) - 0.5)));
    // Edge e runs from vertex e to e+1; the top-left rule (y up: a "top"
    // edge is horizontal with the inside below, a "left" edge goes down).
    bool inclusive[3];
    for (int e = 0; e < 3; ++e) {
        const double dx = X[(e + 1) % 3] - X[e], dy = Y[(e + 1) % 3] - Y[e];
        inclusive[e] = (dy == 0 && dx < 0) || dy < 0;
    }
    for (int py = y0; py <= y1; ++py)
        for (int px = x0; px <= x1; ++px) {
            const double cx = px + 0.5, cy = py + 0.5;
            double b[3];
            bool inside = true;
            for (int e = 0; e < 3 && inside; ++e) {
                const int a0 = e, a1 = (e + 1) % 3;
                const double f = (X[a1] - X[a0]) * (cy - Y[a0]) - (Y[a1] - Y[a0]) * (cx - X[a0]);
                inside = f > 0 || (f == 0 && inclusive[e]);
                b[(e + 2) % 3] = f;  // the weight of the vertex opposite the edge
            }
            if (!inside) continue;
            double w[3];
            for (int k = 0; k < 3; ++k) w[o[k]] = b[k] / area;
            const double z = w[0] * sz[0] + w[1] * sz[1] + w[2] * sz[2];
            float& dz = depth[size_t(py) * width + size_t(px)];
            if (!(z < double(dz))) continue;
            dz = float(z);
            // Perspective-correct attribute weights.
            const double q = w[0] * iw[0] + w[1] * iw[1] + w[2] * iw[2];
            Attributes attr{};
            for (size_t c = 0; c < attribute_count; ++c)
                attr[c] = float((w[0] * iw[0] * v[0].attr[c] + w[1] * iw[1] * v[1].attr[c] + w[2] * iw[2] * v[2].attr[c]) / q);
            fragment(px, py, attr);
        }
}

// The light pass's cell at a mesh-space point, in float as cellOf() in
// common.glsl finds it: the cell of the voxel floor((p - origin) / size +
// 2^-12),
// else the nearest representative point among the 26 neighbours' cells.
uint32_t cell_at_point(const RenderTable& table, const std::array<float, 3>& p) {
    const LutGrid& g = table.lut.grid();
    int v[3];
    for (size_t a = 0; a < 3; ++a) v[a] = int(std::floor((p[a] - float(g.origin[a])) / float(g.voxel_size) + 1.0f / 4096.0f));
    auto cell_at = [&](int x, int y, int z) -> uint32_t {
        if (x < 0 || y < 0 || z < 0 || x >= int(g.dims[0]) || y >= int(g.dims[1]) || z >= int(g.dims[2])) return no_cell;
        return table.lut.cell_at({uint32_t(x), uint32_t(y), uint32_t(z)});
    };
    const uint32_t direct = cell_at(v[0], v[1], v[2]);
    if (direct != no_cell) return direct;
    uint32_t best = no_cell;
    float best_distance = 0.0f;
    for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const uint32_t c = cell_at(v[0] + dx, v[1] + dy, v[2] + dz);
                if (c == no_cell) continue;
                const auto& q = table.lut.cells()[c].point;
                const float d[3] = {float(q[0]) - p[0], float(q[1]) - p[1], float(q[2]) - p[2]};
                const float distance = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                if (best == no_cell || distance < best_distance || (distance == best_distance && c < best)) {
                    best = c;
                    best_distance = distance;
                }
            }
    return best;
}

// lut-fragment's blend across the cells around p, as blendedTransmittance()
// in common.glsl: trilinear weights over the 2x2x2 voxels whose centres
// enclose p, cells only, renormalized; fallback_cell when none is a cell.
std::array<float, 3> blended_transmittance(const RenderTable& table, uint32_t entry, const std::array<float, 3>& p,
                                           uint32_t fallback_cell, const Mat4& world) {
    const LutGrid& g = table.lut.grid();
    int base[3];
    float f[3];
    for (size_t a = 0; a < 3; ++a) {
        const float u = (p[a] - float(g.origin[a])) / float(g.voxel_size) - 0.5f;
        base[a] = int(std::floor(u));
        f[a] = u - float(base[a]);
    }
    if (entry >= table.lut.cell_count()) return {0, 0, 0};
    const uint32_t channels = table.lut.channel_count();
    float d[16] = {0};
    float total = 0.0f;
    const auto& pe = table.lut.cells()[entry].point;
    const float a3[3] = {float(pe[0]), float(pe[1]), float(pe[2])};
    const std::array<float, 9> m = linear_part(world);
    for (int corner = 0; corner < 8; ++corner) {
        const int o[3] = {corner & 1, (corner >> 1) & 1, (corner >> 2) & 1};
        const int x = base[0] + o[0], y = base[1] + o[1], z = base[2] + o[2];
        if (x < 0 || y < 0 || z < 0 || x >= int(g.dims[0]) || y >= int(g.dims[1]) || z >= int(g.dims[2])) continue;
        const uint32_t c = table.lut.cell_at({uint32_t(x), uint32_t(y), uint32_t(z)});
        if (c == no_cell) continue;
        float w3[3];
        for (size_t a = 0; a < 3; ++a) w3[a] = o[a] ? f[a] : 1.0f - f[a];
        const float w = w3[0] * w3[1] * w3[2];
        if (!(w > 0.0f)) continue;
        const auto& pc = table.lut.cells()[c].point;
        const float b3[3] = {float(pc[0]), float(pc[1]), float(pc[2])};
        for (uint32_t k = 0; k < channels; ++k) d[k] += w * world_thickness(table.lut.thickness(entry, c, k), m.data(), a3, b3);
        total += w;
    }
    if (!(total > 0.0f)) return lut_transmittance(table, entry, fallback_cell, world);
    for (uint32_t k = 0; k < channels; ++k) d[k] /= total;
    return table_transmittance(table, d);
}

}  // namespace

LightPass light_pass_cpu(const RenderAsset& asset, const RenderView& view, int only_instance) {
    const ViewSetup s = view_setup(asset, view);
    LightPass out;
    out.size = view.light_size;
    const size_t n = size_t(out.size) * out.size;
    out.cell_plus_one.assign(n, 0);
    std::vector<float> depth(n, 1.0f);
    for (size_t k = 0; k < asset.instances.size(); ++k) {
        if (only_instance >= 0 && size_t(only_instance) != k) continue;
        const RenderInstance& inst = asset.instances[k];
        const RenderPrimitive& p = asset.primitives[inst.primitive];
        const RenderTable& table = asset.tables[p.table];
        for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
            ClipVertex v[3];
            for (int k = 0; k < 3; ++k) {
                const auto& mp = p.positions[p.indices[t + size_t(k)]];
                v[k].clip = clip_of(s.light_matrix, world_of(inst.world, mp));
                v[k].attr = {mp[0], mp[1], mp[2]};
            }
            raster_triangle(v, out.size, out.size, depth, [&](int x, int y, const Attributes& a) {
                const uint32_t cell = cell_at_point(table, {a[0], a[1], a[2]});
                out.cell_plus_one[size_t(y) * out.size + size_t(x)] = cell == no_cell ? 0 : cell + 1;
            });
        }
    }
    out.depth.resize(n);
    // Depth in world units along -L from the light plane through the sphere's near side.
    for (size_t i = 0; i < n; ++i) out.depth[i] = (depth[i] * 2.0f - 1.0f + 1.0f) * s.light_depth_scale;
    return out;
}

namespace {

// Per-vertex colour of the lut, tsm and lambert methods: the equations of
// runtime/shaders, in the same float arithmetic.
std::array<float, 3> vertex_colour(const RenderAsset& asset, const ViewSetup& s, const LightPass& light, RenderMethod method,
                                   const RenderInstance& inst, uint32_t vertex) {
    const RenderPrimitive& p = asset.primitives[inst.primitive];
    const RenderTable& table = asset.tables[p.table];
    const std::array<float, 3> world = world_of(inst.world, p.positions[vertex]);
    if (method == RenderMethod::lambert) {
        const auto& nm = p.normals[vertex];
        // Normals to world space with the linear part (uniform scales keep directions).
        std::array<float, 3> n{};
        for (int r = 0; r < 3; ++r)
            n[size_t(r)] = float(inst.world[size_t(r)]) * nm[0] + float(inst.world[size_t(4 + r)]) * nm[1] + float(inst.world[size_t(8 + r)]) * nm[2];
        const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        const float d = len > 0 ? (n[0] * s.light_dir[0] + n[1] * s.light_dir[1] + n[2] * s.light_dir[2]) / len : 0.0f;
        const float l = std::max(d, 0.0f);
        return {l, l, l};
    }
    const std::array<float, 4> lc = clip_of(s.light_matrix, world);
    const size_t texel = size_t(light_texel(lc[1], light.size)) * light.size + size_t(light_texel(lc[0], light.size));
    if (method == RenderMethod::tsm) {
        // Depth below the light-view surface, world units; every medium as
        // one (channel 0's sigma): cavities count as material.
        const float here = (lc[2] + 1.0f) * s.light_depth_scale;
        const float d = std::max(here - light.depth[texel], 0.0f);
        std::array<float, 3> t{};
        for (size_t c = 0; c < 3; ++c) t[c] = transmittance(table.sigma[0][c], d);
        return t;
    }
    // An uncovered texel: the vertex is on the light view's silhouette, lit
    // at grazing incidence; the light enters at the vertex (shade.vert).
    const uint32_t entry = light.cell_plus_one[texel] == 0 ? p.cells[vertex] : light.cell_plus_one[texel] - 1;
    return lut_transmittance(table, entry, p.cells[vertex], inst.world);
}

}  // namespace

Image render_cpu(const RenderAsset& asset, const RenderView& view, RenderMethod method) {
    const ViewSetup s = view_setup(asset, view);
    Image image;
    image.width = view.width;
    image.height = view.height;
    image.rgb.assign(size_t(view.width) * view.height * 3, 0.0f);
    std::vector<float> depth(size_t(view.width) * view.height, 1.0f);
    std::vector<float> rows(size_t(view.width) * view.height * 3, 0.0f);  // row 0 at the bottom
    std::vector<std::array<float, 3>> hit;  // exact: the world point per pixel
    std::vector<int> hit_instance;  // exact: the instance seen per pixel, -1 for none
    if (method == RenderMethod::exact) {
        hit.assign(size_t(view.width) * view.height, {0, 0, 0});
        hit_instance.assign(hit.size(), -1);
    }
    const bool needs_light = method == RenderMethod::lut || method == RenderMethod::lut_fragment || method == RenderMethod::tsm;
    for (size_t k = 0; k < asset.instances.size(); ++k) {
        // Each instance is lit on its own: the light pass holds the cells of
        // one object's table, so objects do not shadow each other.
        const RenderInstance& inst = asset.instances[k];
        const LightPass light = needs_light ? light_pass_cpu(asset, view, int(k)) : LightPass{};
        const RenderPrimitive& p = asset.primitives[inst.primitive];
        const RenderTable& table = asset.tables[p.table];
        std::vector<std::array<float, 3>> colours;
        if (method != RenderMethod::exact && method != RenderMethod::lut_fragment) {
            colours.resize(p.positions.size());
            tbb::parallel_for(size_t(0), p.positions.size(), [&](size_t v) {
                colours[v] = vertex_colour(asset, s, light, method, inst, uint32_t(v));
            });
        }
        for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
            ClipVertex v[3];
            for (int k = 0; k < 3; ++k) {
                const uint32_t vi = p.indices[t + size_t(k)];
                const auto w = world_of(inst.world, p.positions[vi]);
                v[k].clip = clip_of(s.camera_matrix, w);
                if (method == RenderMethod::exact) {
                    v[k].attr = {w[0], w[1], w[2]};
                } else if (method == RenderMethod::lut_fragment) {
                    const auto lc = clip_of(s.light_matrix, w);
                    const auto& mp = p.positions[vi];
                    v[k].attr = {mp[0], mp[1], mp[2], lc[0], lc[1]};
                } else {
                    v[k].attr = {colours[vi][0], colours[vi][1], colours[vi][2]};
                }
            }
            raster_triangle(v, view.width, view.height, depth, [&](int x, int y, const Attributes& a) {
                const size_t i = size_t(y) * view.width + size_t(x);
                if (method == RenderMethod::lut_fragment) {
                    // shade.frag's per-fragment lookup.
                    const size_t texel = size_t(light_texel(a[4], light.size)) * light.size + size_t(light_texel(a[3], light.size));
                    const uint32_t cell = cell_at_point(table, {a[0], a[1], a[2]});
                    const uint32_t entry = light.cell_plus_one[texel] == 0 ? cell : light.cell_plus_one[texel] - 1;
                    const auto t = cell == no_cell ? std::array<float, 3>{0, 0, 0}
                                                   : blended_transmittance(table, entry, {a[0], a[1], a[2]}, cell, inst.world);
                    for (size_t c = 0; c < 3; ++c) rows[i * 3 + c] = t[c];
                } else if (method == RenderMethod::exact) {
                    hit[i] = {a[0], a[1], a[2]};
                    hit_instance[i] = int(k);
                } else {
                    for (size_t c = 0; c < 3; ++c) rows[i * 3 + c] = a[c];
                }
            });
        }
    }
    if (method == RenderMethod::exact) exact_pixels(asset, s, hit, hit_instance, rows);
    // Flip to row 0 at the top.
    for (uint32_t y = 0; y < view.height; ++y)
        std::copy_n(&rows[size_t(y) * view.width * 3], size_t(view.width) * 3,
                    &image.rgb[size_t(view.height - 1 - y) * view.width * 3]);
    return image;
}

// ---- Exact: ray casts and exact chords per pixel ----------------------------------

void exact_pixels(const RenderAsset& asset, const ViewSetup& s, const std::vector<std::array<float, 3>>& hit,
                  const std::vector<int>& hit_instance, std::vector<float>& rows) {
    // One surface and one tracer per table (per mesh, in mesh space, where
    // chords are measured); instances differ only in their transforms.
    struct PerTable {
        detail::FirstHit surface;
        std::unique_ptr<ChordTracer> tracer;
    };
    std::vector<PerTable> per(asset.tables.size());
    for (size_t t = 0; t < asset.tables.size(); ++t) {
        for (const RenderPrimitive& p : asset.primitives)
            if (p.table == t)
                for (size_t i = 0; i + 2 < p.indices.size(); i += 3) {
                    auto pt = [&](uint32_t v) { return Vec3{p.positions[v][0], p.positions[v][1], p.positions[v][2]}; };
                    per[t].surface.add(pt(p.indices[i]), pt(p.indices[i + 1]), pt(p.indices[i + 2]));
                }
        per[t].surface.build();
        std::vector<const Solid*> ptrs;
        for (const Solid& sld : asset.tables[t].solids) ptrs.push_back(&sld);
        per[t].tracer = std::make_unique<ChordTracer>(ptrs, asset.tables[t].grid);
    }
    std::vector<Mat4> inverse;
    for (const RenderInstance& inst : asset.instances) inverse.push_back(invert_affine(inst.world));
    const Vec3 L = {s.light_dir[0], s.light_dir[1], s.light_dir[2]};
    tbb::parallel_for(size_t(0), hit.size(), [&](size_t i) {
        const int k = hit_instance[i];
        if (k < 0) return;
        const RenderInstance& inst = asset.instances[size_t(k)];
        const size_t t = asset.primitives[inst.primitive].table;
        const RenderTable& table = asset.tables[t];
        const Vec3 v = transform_point(inverse[size_t(k)], {hit[i][0], hit[i][1], hit[i][2]});
        // A start on the light's side, outside the scene, in mesh space.
        const Vec3 far = transform_point(inverse[size_t(k)], add({hit[i][0], hit[i][1], hit[i][2]}, mul(L, 4.0 * asset.radius + 1.0)));
        Vec3 e = v;
        per[t].surface.cast(far, v, e);
        double d[16] = {0};
        per[t].tracer->thickness(e, v, table.merged, d);
        const double len = length(sub(e, v));
        const double scale = len > 0 ? length(sub(transform_point(inst.world, e), transform_point(inst.world, v))) / len : 1.0;
        float dk[16];
        for (size_t c = 0; c < table.sigma.size(); ++c) dk[c] = float(d[c] * scale);
        const std::array<float, 3> tc = table_transmittance(table, dk);
        for (size_t c = 0; c < 3; ++c) rows[i * 3 + c] = tc[c];
    });
}

// ---- Output -------------------------------------------------------------------

LightPass light_pass(const RenderAsset& asset, const RenderView& view, RenderBackend backend) {
    return backend == RenderBackend::gl ? light_pass_gl(asset, view) : light_pass_cpu(asset, view, -1);
}

void light_texel_ray(const RenderAsset& asset, const RenderView& view, uint32_t x, uint32_t y, Vec3& origin, Vec3& direction) {
    const ViewSetup s = view_setup(asset, view);
    const double r = asset.radius;
    const double nx = (x + 0.5) / view.light_size * 2.0 - 1.0, ny = (y + 0.5) / view.light_size * 2.0 - 1.0;
    const Vec3 w = {s.light_dir[0], s.light_dir[1], s.light_dir[2]};
    origin = add(add(asset.centre, mul(s.light_u, nx * r)), add(mul(s.light_v, ny * r), mul(w, 2.0 * r)));
    direction = mul(w, -1.0);
}

Image render(const RenderAsset& asset, const RenderView& view, RenderMethod method, RenderBackend backend) {
    if (view.width == 0 || view.height == 0 || view.width > 16384 || view.height > 16384)
        throw Error(Status::usage, "image size must be 1..16384 per side");
    if (view.light_size < 16 || view.light_size > 16384) throw Error(Status::usage, "light pass size must be 16..16384");
    if (backend == RenderBackend::gl) {
        if (method == RenderMethod::exact) throw Error(Status::unsupported, "--method exact is CPU only (--backend cpu)");
        return render_gl(asset, view, method);
    }
    return render_cpu(asset, view, method);
}

double image_rmse(const Image& a, const Image& b) {
    if (a.width != b.width || a.height != b.height) throw Error(Status::usage, "image_rmse: the images differ in size");
    double sum = 0.0;
    size_t n = 0;
    for (size_t p = 0; p < size_t(a.width) * a.height; ++p) {
        bool any = false;
        for (size_t c = 0; c < 3; ++c) any = any || a.rgb[p * 3 + c] != 0.0f || b.rgb[p * 3 + c] != 0.0f;
        if (!any) continue;
        for (size_t c = 0; c < 3; ++c) {
            const double d = double(a.rgb[p * 3 + c]) - double(b.rgb[p * 3 + c]);
            sum += d * d;
        }
        n += 3;
    }
    return n ? std::sqrt(sum / double(n)) : 0.0;
}

void write_image(const Image& image, const std::string& path) {
    const std::string ext = file_extension(path);
    if (ext == "png") {
        std::vector<uint8_t> px(image.rgb.size());
        for (size_t i = 0; i < px.size(); ++i) px[i] = uint8_t(std::lround(std::clamp(image.rgb[i], 0.0f, 1.0f) * 255.0f));
        int len = 0;
        unsigned char* png = stbi_write_png_to_mem(px.data(), int(image.width * 3), int(image.width), int(image.height), 3, &len);
        if (!png) throw Error(Status::runtime, "PNG encoding failed");
        std::vector<uint8_t> bytes(png, png + len);
        STBIW_FREE(png);
        write_file_bytes(path, bytes);
        return;
    }
    if (ext == "exr") {
        write_rgb_exr(image.width, image.height, image.rgb, path);
        return;
    }
    throw Error(Status::usage, "'" + path + "': images are written as .png or .exr");
}

}  // namespace lucent
