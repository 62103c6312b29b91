// Tables reduced to the pairs fixed lights use (fixed_lights.hpp).
#include "lucent/baker/fixed_lights.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/vec3.hpp"
#include "lucent/lut.hpp"

#include "first_hit.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>

namespace lucent {
namespace {

constexpr double pi = 3.14159265358979323846;
constexpr size_t max_samples_per_direction = 4096;

Vec3 normalized(const Vec3& v) { return mul(v, 1.0 / length(v)); }

// Two unit vectors completing the unit vector a to an orthonormal basis.
void basis(const Vec3& a, Vec3& u, Vec3& v) {
    const Vec3 helper = std::fabs(a[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
    u = normalized(cross(a, helper));
    v = cross(a, u);
}

}  // namespace

std::vector<Vec3> fixed_light_samples(const FixedLights& lights, const Grid& grid) {
    if (lights.directions.empty()) throw Error(Status::usage, "a reduced table needs at least one light direction");
    if (lights.directions.size() > lut_max_light_directions)
        throw Error(Status::usage, "at most " + std::to_string(lut_max_light_directions) + " light directions");
    if (!(lights.cone_degrees >= 0.0 && lights.cone_degrees <= 90.0)) throw Error(Status::usage, "the light cone is 0 to 90 degrees");
    // Directions about a voxel apart as seen across the grid: a ray's entry
    // then moves by about a voxel between neighbouring samples, which the
    // entry cell's neighbours (entry_radius 1) cover. Half a voxel apart
    // takes 4x the directions for a mean error 0.2% closer to the full
    // table's between samples (bottle at 24, 8-degree cone).
    const double n = std::max({grid.dims[0], grid.dims[1], grid.dims[2]});
    const double step = 1.0 / n, theta = lights.cone_degrees * pi / 180.0;
    // A cap of half-angle theta has the area 2 pi (1 - cos theta); one sample per step^2.
    const double cap = 2.0 * pi * (1.0 - std::cos(theta));
    const size_t per = std::min(max_samples_per_direction, std::max<size_t>(1, size_t(std::ceil(cap / (step * step)))));
    constexpr size_t max_samples = size_t(1) << 20;
    if (lights.directions.size() * per > max_samples)
        throw Error(Status::usage, std::to_string(lights.directions.size()) + " lights with this cone need " +
                                       std::to_string(lights.directions.size() * per) + " directions, more than " +
                                       std::to_string(max_samples) + ": fewer lights or a narrower cone");
    std::vector<Vec3> out;
    for (const Vec3& d : lights.directions) {
        if (!(length(d) > 0.0) || !std::isfinite(length(d))) throw Error(Status::usage, "a light direction must be finite and not zero");
        const Vec3 a = normalized(d);
        out.push_back(a);
        if (per == 1) continue;
        Vec3 u, v;
        basis(a, u, v);
        // A Fibonacci spiral over the cap, uniform in area; the axis itself
        // is already in.
        for (size_t k = 1; k < per; ++k) {
            const double z = 1.0 - (1.0 - std::cos(theta)) * (double(k) + 0.5) / double(per);
            const double rho = std::sqrt(std::max(0.0, 1.0 - z * z)), phi = double(k) * 2.399963229728653;
            out.push_back(normalized(add(mul(a, z), add(mul(u, rho * std::cos(phi)), mul(v, rho * std::sin(phi))))));
        }
    }
    return out;
}

LightPairs light_pairs(const CellsResult& r, const FixedLights& lights, Endpoints endpoints) {
    const std::vector<Vec3> samples = fixed_light_samples(lights, r.cells.grid);
    const uint32_t m = uint32_t(r.cells.cells.size());
    LightPairs result;
    LightReduction& out = result.stats;
    out.directions = samples.size();
    out.pairs = packed_count(m) - m;

    // cell_of() as the runtime answers it: a table with these cells and an
    // empty channel (PRANS stores its zeros in a few bytes; decoded, it is
    // one byte per pair, less than the float table's four).
    LutContent lookup_content;
    lookup_content.bits = 8;
    lookup_content.endpoints = endpoints;
    lookup_content.grid = r.cells.grid;
    lookup_content.cells = lut_cells(r.cells, endpoints);
    lookup_content.channels.resize(1);
    lookup_content.channels[0].codes8.assign(size_t(packed_count(m)), 0);
    const std::vector<uint8_t> lookup_bytes = encode_lut(lookup_content, LutCodec::prans);
    lookup_content = {};
    Lut lookup;
    if (lut_load(lookup_bytes.data(), lookup_bytes.size(), lookup) != LutResult::ok)
        throw Error(Status::runtime, "fixed lights: the cell table does not decode");

    double diagonal = 0.0;
    const detail::FirstHit surface = detail::first_hit_of(r.solids, diagonal);
    if (surface.empty()) throw Error(Status::usage, "fixed lights: no triangles");
    const double same_point = 1e-9 * diagonal + 1e-300;

    // Exit points: the cells' points, and the vertices that have a cell.
    struct Exit {
        Vec3 point;
        uint32_t cell;
    };
    std::vector<Exit> exits;
    for (uint32_t j = 0; j < m; ++j) exits.push_back({r.cells.cells[j].point, j});
    for (size_t s = 0; s < r.solids.size(); ++s)
        for (size_t k = 0; k < r.solids[s].sources.size(); ++k) {
            const std::vector<uint32_t>& welded = r.solids[s].sources[k].welded;
            const std::vector<uint32_t>& cell = r.cells.vertex_cell[s][k];
            for (size_t v = 0; v < welded.size() && v < cell.size(); ++v)
                if (cell[v] != no_cell) exits.push_back({r.solids[s].points[welded[v]], cell[v]});
        }

    const Grid& g = r.cells.grid;
    const int radius = int(lights.entry_radius);
    // One bit per pair, set from any thread.
    const uint64_t pairs = packed_count(m);
    std::vector<std::atomic<uint64_t>> keep(size_t((pairs + 63) / 64));
    for (auto& k : keep) k.store(0, std::memory_order_relaxed);
    auto kept = [&](uint64_t k) { return (keep[size_t(k / 64)].load(std::memory_order_relaxed) >> (k % 64)) & 1u; };
    tbb::parallel_for(size_t(0), samples.size(), [&](size_t d) {
        const Vec3& L = samples[d];
        for (const Exit& x : exits) {
            const Vec3 far = add(x.point, mul(L, 2.0 * diagonal + 1.0));
            Vec3 e;
            if (!surface.cast(far, x.point, e)) continue;
            // Lit from the front: the light enters at the point itself, and a
            // light-view pass reads the point's own cell or a neighbour.
            const uint32_t i = length(sub(e, x.point)) <= same_point ? x.cell : lookup.cell_of(e);
            if (i == no_cell) continue;
            const auto& v = r.cells.cells[i].voxel;
            for (int dz = -radius; dz <= radius; ++dz)
                for (int dy = -radius; dy <= radius; ++dy)
                    for (int dx = -radius; dx <= radius; ++dx) {
                        const int64_t a = int64_t(v[0]) + dx, b = int64_t(v[1]) + dy, c = int64_t(v[2]) + dz;
                        if (a < 0 || b < 0 || c < 0 || a >= g.dims[0] || b >= g.dims[1] || c >= g.dims[2]) continue;
                        const auto it = r.cells.cell_of_voxel.find(g.index(uint32_t(a), uint32_t(b), uint32_t(c)));
                        if (it == r.cells.cell_of_voxel.end()) continue;
                        const uint64_t k = packed_index(it->second, x.cell);
                        keep[size_t(k / 64)].fetch_or(uint64_t(1) << (k % 64), std::memory_order_relaxed);
                    }
        }
    });

    for (uint32_t j = 0; j < m; ++j)
        for (uint32_t i = 0; i < j; ++i) out.pairs_kept += kept(packed_index(i, j));
    result.kept.resize(keep.size());
    for (size_t w = 0; w < keep.size(); ++w) result.kept[w] = keep[w].load(std::memory_order_relaxed);
    return result;
}

LutLights recorded_lights(const FixedLights& lights) {
    LutLights out;
    for (const Vec3& d : lights.directions) {
        const Vec3 a = normalized(d);
        out.directions.push_back({a[0], a[1], a[2]});
    }
    out.cone_degrees = lights.cone_degrees;
    return out;
}

LightReduction reduce_to_lights(const CellsResult& r, const FixedLights& lights, LutContent& content) {
    if (content.cells.size() != r.cells.cells.size())
        throw Error(Status::usage, "fixed lights: the table was not baked from these cells");
    const LightPairs pairs = light_pairs(r, lights, content.endpoints);
    for (LutChannel& ch : content.channels) drop_pairs(ch, content.bits, pairs.kept);
    content.lights = recorded_lights(lights);
    return pairs.stats;
}

}  // namespace lucent
