// Exterior flood, visibility along grid lines, cells, numbering, vertex map.
#include "lucent/baker/cells.hpp"

#include "lucent/baker/box_triangle.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/hilbert.hpp"
#include "lucent/baker/vec3.hpp"

#include "union_find.hpp"

#include <algorithm>
#include <limits>
#include <cmath>
#include <deque>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

namespace lucent {
namespace {

// Per-solid connected components of the welded surface.
std::vector<uint32_t> triangle_components(const Solid& s, uint32_t& count) {
    UnionFind points(s.points.size());
    for (const auto& t : s.triangles) {
        points.unite(t[0], t[1]);
        points.unite(t[1], t[2]);
    }
    std::vector<uint32_t> label(s.points.size(), UINT32_MAX);
    count = 0;
    std::vector<uint32_t> vertex_component(s.points.size(), UINT32_MAX);
    for (uint32_t v = 0; v < s.points.size(); ++v) {
        const uint32_t r = points.find(v);
        if (label[r] == UINT32_MAX) label[r] = count++;
        vertex_component[v] = label[r];
    }
    return vertex_component;
}

// The area centroid of a convex polygon (its vertex average when it has no
// area), clamped into the box: a point of the triangle inside the voxel.
Vec3 polygon_point(const std::vector<Vec3>& poly, const Box3& box) {
    Vec3 avg{0, 0, 0};
    for (const Vec3& q : poly)
        for (size_t a = 0; a < 3; ++a) avg[a] += q[a] / double(poly.size());
    Vec3 sum{0, 0, 0};
    double total = 0.0;
    for (size_t i = 1; i + 1 < poly.size(); ++i) {
        const Vec3 &p0 = poly[0], &p1 = poly[i], &p2 = poly[i + 1];
        const double area = double_area(p0, p1, p2);
        for (size_t a = 0; a < 3; ++a) sum[a] += area * (p0[a] + p1[a] + p2[a]) / 3.0;
        total += area;
    }
    Vec3 out = total > 0.0 ? Vec3{sum[0] / total, sum[1] / total, sum[2] / total} : avg;
    for (size_t a = 0; a < 3; ++a) out[a] = std::min(std::max(out[a], box.lo[a]), box.hi[a]);
    return out;
}

// |p - q|^2 in voxel units, divided before squaring so that tiny or huge
// voxels neither underflow nor overflow.
double voxel_distance_squared(const Vec3& p, const Vec3& q, double voxel_size) {
    double sum = 0.0;
    for (size_t a = 0; a < 3; ++a) {
        const double d = (p[a] - q[a]) / voxel_size;
        sum += d * d;
    }
    return sum;
}

struct Candidate {
    Vec3 point{};
    double d2 = 0.0;
    uint32_t solid = 0, triangle = 0;
    std::vector<uint64_t> components;  // (solid << 32 | component), sorted, unique
};

}  // namespace

Cells extract_cells(const std::vector<const Solid*>& solids, const Voxelization& vox, CellPoints points) {
    const Grid& g = vox.grid;
    Cells out;
    out.grid = g;
    const size_t nvox = g.voxel_count();

    // Air: outside every medium.
    std::vector<uint8_t> air(nvox, 1);
    out.inside_voxels.assign(solids.size(), 0);
    for (size_t m = 0; m < solids.size(); ++m)
        for (size_t i = 0; i < nvox; ++i)
            if (vox.inside[m][i]) {
                air[i] = 0;
                ++out.inside_voxels[m];
            }

    // blocked[voxel] bit a: a triangle lies between this centre and the next along axis a.
    std::vector<uint8_t> blocked(nvox, 0);
    auto voxel_on_line = [&](int axis, uint32_t u, uint32_t v, uint32_t j) {
        uint32_t c[3];
        c[axis] = j;
        c[(axis + 1) % 3] = u;
        c[(axis + 2) % 3] = v;
        return g.index(c[0], c[1], c[2]);
    };
    for (int axis = 0; axis < 3; ++axis) {
        const uint32_t nu = g.dims[size_t((axis + 1) % 3)], nv = g.dims[size_t((axis + 2) % 3)];
        for (uint32_t v = 0; v < nv; ++v)
            for (uint32_t u = 0; u < nu; ++u)
                for (const Crossing& x : vox.crossings[size_t(axis)][vox.line_index(axis, u, v)]) {
                    const uint32_t j = x.centre;
                    if (j > 0 && j < g.dims[size_t(axis)]) blocked[voxel_on_line(axis, u, v, j - 1)] |= uint8_t(1u << axis);
                }
    }

    // The exterior: air connected to the boundary through unblocked steps.
    std::vector<uint8_t> exterior(nvox, 0);
    std::deque<size_t> queue;
    for (uint32_t k = 0; k < g.dims[2]; ++k)
        for (uint32_t j = 0; j < g.dims[1]; ++j)
            for (uint32_t i = 0; i < g.dims[0]; ++i) {
                const bool boundary = i == 0 || j == 0 || k == 0 || i + 1 == g.dims[0] || j + 1 == g.dims[1] || k + 1 == g.dims[2];
                const size_t id = g.index(i, j, k);
                if (boundary && air[id] && !exterior[id]) {
                    exterior[id] = 1;
                    queue.push_back(id);
                }
            }
    const size_t stride[3] = {1, g.dims[0], size_t(g.dims[0]) * g.dims[1]};
    while (!queue.empty()) {
        const size_t id = queue.front();
        queue.pop_front();
        const uint32_t c[3] = {uint32_t(id % g.dims[0]), uint32_t((id / g.dims[0]) % g.dims[1]), uint32_t(id / stride[2])};
        for (int axis = 0; axis < 3; ++axis) {
            if (c[axis] + 1 < g.dims[size_t(axis)] && !(blocked[id] & (1u << axis))) {
                const size_t n = id + stride[axis];
                if (air[n] && !exterior[n]) { exterior[n] = 1; queue.push_back(n); }
            }
            if (c[axis] > 0) {
                const size_t n = id - stride[axis];
                if (!(blocked[n] & (1u << axis)) && air[n] && !exterior[n]) { exterior[n] = 1; queue.push_back(n); }
            }
        }
    }
    out.exterior_voxels = size_t(std::count(exterior.begin(), exterior.end(), 1));

    // Visibility: the first crossing past an exterior centre, either way.
    std::vector<std::vector<uint8_t>> visible(solids.size()), crossed(solids.size());
    for (size_t m = 0; m < solids.size(); ++m) {
        visible[m].assign(solids[m]->triangles.size(), 0);
        crossed[m].assign(solids[m]->triangles.size(), 0);
    }
    for (int axis = 0; axis < 3; ++axis) {
        const uint32_t nu = g.dims[size_t((axis + 1) % 3)], nv = g.dims[size_t((axis + 2) % 3)];
        for (uint32_t v = 0; v < nv; ++v)
            for (uint32_t u = 0; u < nu; ++u) {
                const auto& line = vox.crossings[size_t(axis)][vox.line_index(axis, u, v)];
                for (size_t a = 0; a < line.size();) {
                    // Crossings a..b-1 lie between centres j-1 and j.
                    const uint32_t j = line[a].centre;
                    size_t b = a + 1;
                    while (b < line.size() && line[b].centre == j) ++b;
                    for (size_t x = a; x < b; ++x) crossed[line[x].medium][line[x].triangle] = 1;
                    if (j > 0 && exterior[voxel_on_line(axis, u, v, j - 1)]) visible[line[a].medium][line[a].triangle] = 1;
                    if (j < g.dims[size_t(axis)] && exterior[voxel_on_line(axis, u, v, j)])
                        visible[line[b - 1].medium][line[b - 1].triangle] = 1;
                    a = b;
                }
            }
    }

    // Components: triangles too small for any line inherit their surface's visibility.
    std::vector<std::vector<uint32_t>> vertex_component(solids.size());
    std::vector<std::vector<uint8_t>> component_visible(solids.size());
    out.visible_triangles.assign(solids.size(), 0);
    for (size_t m = 0; m < solids.size(); ++m) {
        const Solid& s = *solids[m];
        uint32_t count = 0;
        vertex_component[m] = triangle_components(s, count);
        component_visible[m].assign(count, 0);
        for (size_t t = 0; t < s.triangles.size(); ++t)
            if (visible[m][t]) component_visible[m][vertex_component[m][s.triangles[t][0]]] = 1;
        for (size_t t = 0; t < s.triangles.size(); ++t) {
            if (!crossed[m][t] && component_visible[m][vertex_component[m][s.triangles[t][0]]]) visible[m][t] = 1;
            out.visible_triangles[m] += visible[m][t];
        }
    }

    // Cells: voxels overlapping visible triangles; the representative surface
    // point is the triangle point in the voxel nearest its centre (distances
    // rounded to 2^-24 voxel^2, ties to the lowest (solid, triangle)).
    // Each thread collects candidates for its triangles; merging keeps, per
    // voxel, the nearest point with ties broken by (solid, triangle), a total
    // order, so the result is the same for any thread count and split.
    using CandidateMap = std::unordered_map<size_t, Candidate>;
    auto offer = [](CandidateMap& map, size_t id, const Vec3& p, double d2, uint32_t m, uint32_t t,
                    const std::vector<uint64_t>& components) {
        auto [it, inserted] = map.try_emplace(id);
        Candidate& cand = it->second;
        if (inserted || d2 < cand.d2 || (d2 == cand.d2 && std::make_pair(m, t) < std::make_pair(cand.solid, cand.triangle))) {
            cand.point = p;
            cand.d2 = d2;
            cand.solid = m;
            cand.triangle = t;
        }
        for (uint64_t c : components)
            if (std::find(cand.components.begin(), cand.components.end(), c) == cand.components.end())
                cand.components.push_back(c);
    };
    std::vector<std::pair<uint32_t, uint32_t>> work;  // (solid, triangle) of the visible triangles
    for (size_t m = 0; m < solids.size(); ++m)
        for (size_t t = 0; t < solids[m]->triangles.size(); ++t)
            if (visible[m][t]) work.emplace_back(uint32_t(m), uint32_t(t));
    tbb::enumerable_thread_specific<CandidateMap> partial;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, work.size(), 256), [&](const tbb::blocked_range<size_t>& range) {
        CandidateMap& local = partial.local();
        for (size_t w = range.begin(); w != range.end(); ++w) {
            const size_t m = work[w].first, t = work[w].second;
            const Solid& s = *solids[m];
            const Vec3& A = s.points[s.triangles[t][0]];
            const Vec3& B = s.points[s.triangles[t][1]];
            const Vec3& C = s.points[s.triangles[t][2]];
            Vec3 lo, hi;
            for (size_t a = 0; a < 3; ++a) {
                lo[a] = std::min({A[a], B[a], C[a]});
                hi[a] = std::max({A[a], B[a], C[a]});
            }
            // Voxels touching the bounds; one more where a bound is within
            // rounding of a voxel boundary, so voxel_of's division cannot
            // drop the voxel a boundary-aligned face belongs to.
            std::array<uint32_t, 3> v0 = g.voxel_of(lo), v1 = g.voxel_of(hi);
            for (size_t a = 0; a < 3; ++a) {
                const double fl = (lo[a] - g.origin[a]) / g.voxel_size, fh = (hi[a] - g.origin[a]) / g.voxel_size;
                // The division's rounding grows with the distance from the
                // origin in voxels; so does the tolerance.
                const double tol = 1e-9 + 1e-14 * (std::fabs(lo[a]) + std::fabs(hi[a]) + std::fabs(g.origin[a])) / g.voxel_size;
                if (v0[a] > 0 && fl - std::floor(fl) < tol) --v0[a];
                if (v1[a] + 1 < g.dims[a] && std::ceil(fh) - fh < tol) ++v1[a];
            }
            const uint64_t component = (uint64_t(m) << 32) | vertex_component[m][s.triangles[t][0]];
            for (uint32_t k = v0[2]; k <= v1[2]; ++k)
                for (uint32_t j = v0[1]; j <= v1[1]; ++j)
                    for (uint32_t i = v0[0]; i <= v1[0]; ++i) {
                        Box3 box;
                        box.lo = {g.origin[0] + i * g.voxel_size, g.origin[1] + j * g.voxel_size, g.origin[2] + k * g.voxel_size};
                        // The upper bounds as the next voxel's lower ones, by the
                        // same expression: lo + voxel_size can round an ulp away
                        // from it, and a face on the shared boundary then fell
                        // outside both voxels (whole faces of a cube had no cells
                        // at N = 31 and 107).
                        box.hi = {g.origin[0] + (i + 1) * g.voxel_size, g.origin[1] + (j + 1) * g.voxel_size,
                                  g.origin[2] + (k + 1) * g.voxel_size};
                        // Voxels are half-open, [lo, hi): a triangle that meets a
                        // voxel only on its upper faces (it lies wholly at or
                        // above hi on some axis) belongs to the voxel above.
                        // Grid-aligned faces would otherwise make cells in two layers.
                        if (lo[0] >= box.hi[0] || lo[1] >= box.hi[1] || lo[2] >= box.hi[2]) continue;
                        if (!triangle_overlaps_box(A, B, C, box)) continue;
                        // The same rule for slanted triangles that only touch an
                        // upper edge or corner: their part in the box lies in an
                        // upper face plane. (An empty part is a touch that
                        // clipping rounded away: no area either.)
                        const std::vector<Vec3> part = clip_triangle_to_box(A, B, C, box);
                        bool upper_only = part.empty();
                        for (size_t a = 0; a < 3 && !upper_only; ++a) {
                            bool all_upper = true;
                            for (const Vec3& q : part) all_upper = all_upper && q[a] >= box.hi[a];
                            upper_only = all_upper;
                        }
                        if (upper_only) continue;
                        const Vec3 p = polygon_point(part, box);
                        const Vec3 centre = g.centre(i, j, k);
                        // The distance in voxel units, rounded to 2^-24 voxel^2:
                        // points that tie (a face on a voxel boundary offers
                        // several equally near points) then tie at every scale
                        // and position, and the (solid, triangle) order picks
                        // the same one; unrounded, the last bits of a scaled
                        // mesh's coordinates picked among them.
                        const double d2 = std::floor(voxel_distance_squared(p, centre, g.voxel_size) * 16777216.0 + 0.5);
                        const size_t id = g.index(i, j, k);
                        offer(local, id, p, d2, uint32_t(m), uint32_t(t), {component});
                    }
        }
    });
    CandidateMap found;
    for (CandidateMap& local : partial)
        for (auto& [id, cand] : local) offer(found, id, cand.point, cand.d2, cand.solid, cand.triangle, cand.components);
    for (auto& entry : found) std::sort(entry.second.components.begin(), entry.second.components.end());

    // Number the cells along the Hilbert curve (ties impossible: one cell per voxel).
    const int bits = hilbert_bits_for(std::max({g.dims[0], g.dims[1], g.dims[2]}));
    std::vector<std::pair<uint64_t, size_t>> order;
    order.reserve(found.size());
    for (const auto& [id, cand] : found) {
        const uint32_t i = uint32_t(id % g.dims[0]), j = uint32_t((id / g.dims[0]) % g.dims[1]), k = uint32_t(id / stride[2]);
        order.emplace_back(hilbert_index(i, j, k, bits), id);
    }
    std::sort(order.begin(), order.end());
    std::unordered_map<uint64_t, std::vector<uint32_t>> cells_of_component;
    out.cells.reserve(order.size());
    for (const auto& [key, id] : order) {
        const Candidate& cand = found.at(id);
        Cell c;
        c.voxel = {uint32_t(id % g.dims[0]), uint32_t((id / g.dims[0]) % g.dims[1]), uint32_t(id / stride[2])};
        c.point = cand.point;
        c.centre = g.centre(c.voxel[0], c.voxel[1], c.voxel[2]);
        const uint32_t cell_id = uint32_t(out.cells.size());
        out.cell_of_voxel.emplace(id, cell_id);
        for (uint64_t comp : cand.components) cells_of_component[comp].push_back(cell_id);
        out.cells.push_back(c);
    }

    // Vertices: a cell holding the vertex's own surface component, nearest first.
    out.vertex_cell.resize(solids.size());
    for (size_t m = 0; m < solids.size(); ++m) {
        const Solid& s = *solids[m];
        out.vertex_cell[m].resize(s.sources.size());
        for (size_t k = 0; k < s.sources.size(); ++k) {
            const auto& welded = s.sources[k].welded;
            std::vector<uint32_t>& result = out.vertex_cell[m][k];
            result.assign(welded.size(), no_cell);
            out.vertices += welded.size();
            // Each vertex only reads shared state and writes its own slot.
            tbb::parallel_for(size_t(0), welded.size(), [&](size_t v) {
                const uint32_t w = welded[v];
                const uint64_t comp = (uint64_t(m) << 32) | vertex_component[m][w];
                auto list = cells_of_component.find(comp);
                if (list == cells_of_component.end()) return;  // a hidden surface
                const Vec3& p = s.points[w];
                const std::array<uint32_t, 3> home = g.voxel_of(p);
                uint32_t best = no_cell;
                double best_d2 = 0.0;
                auto consider = [&](uint32_t id) {
                    const Candidate& cand = found.at(g.index(out.cells[id].voxel[0], out.cells[id].voxel[1], out.cells[id].voxel[2]));
                    if (std::find(cand.components.begin(), cand.components.end(), comp) == cand.components.end()) return;
                    const double d2 = distance_squared(p, out.cells[id].point);
                    if (best == no_cell || d2 < best_d2 || (d2 == best_d2 && id < best)) { best = id; best_d2 = d2; }
                };
                const uint32_t own = out.cell_at(home);
                if (own != no_cell) consider(own);
                // Neighbours out to two voxels (vertices on voxel boundaries,
                // surfaces that leave the vertex's own voxel), then every cell
                // of the component.
                // Both rings are searched whole: the nearest cell within two
                // voxels wins, not the first ring that has one.
                const bool search_rings = best == no_cell;
                for (int r = 1; r <= 2 && search_rings; ++r)
                    for (int dz = -r; dz <= r; ++dz)
                        for (int dy = -r; dy <= r; ++dy)
                            for (int dx = -r; dx <= r; ++dx) {
                                if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != r) continue;
                                const int64_t x = int64_t(home[0]) + dx, y = int64_t(home[1]) + dy, z = int64_t(home[2]) + dz;
                                if (x < 0 || y < 0 || z < 0 || x >= g.dims[0] || y >= g.dims[1] || z >= g.dims[2]) continue;
                                const uint32_t id = out.cell_at({uint32_t(x), uint32_t(y), uint32_t(z)});
                                if (id != no_cell) consider(id);
                            }
                if (best == no_cell)
                    for (uint32_t id : list->second) consider(id);
                result[v] = best;
            });
            for (uint32_t c : result) out.vertices_mapped += c != no_cell;
        }
    }

    // A cell whose voxel holds vertices of visible triangles mapped to it
    // takes the one nearest its point as its point. Per-vertex shading reads
    // the table at exactly those vertices, so their own chords are then
    // exact at the exit (or entry) end instead of off by up to half a voxel.
    // Deterministic: the nearest by distance in voxel units rounded to 2^-24,
    // ties to the first in (solid, source, vertex) order.
    if (points == CellPoints::vertex) {
        std::vector<double> best(out.cells.size(), std::numeric_limits<double>::infinity());
        std::vector<Vec3> chosen(out.cells.size());
        for (size_t m = 0; m < solids.size(); ++m) {
            const Solid& s = *solids[m];
            std::vector<char> on_visible(s.points.size(), 0);
            for (size_t t = 0; t < s.triangles.size(); ++t)
                if (visible[m][t])
                    for (uint32_t v : s.triangles[t]) on_visible[v] = 1;
            for (size_t k = 0; k < s.sources.size(); ++k)
                for (size_t v = 0; v < s.sources[k].welded.size(); ++v) {
                    const uint32_t id = out.vertex_cell[m][k][v], w = s.sources[k].welded[v];
                    if (id == no_cell || !on_visible[w]) continue;
                    const Vec3& p = s.points[w];
                    // Only vertices in the cell's own voxel (by voxel_of, as the
                    // vertex map found them); a vertex that rounding puts an ulp
                    // past the voxel's bound moves by at most 1/65536 voxel when
                    // the format stores the point.
                    if (g.voxel_of(p) != out.cells[id].voxel) continue;  // mapped from a neighbouring voxel
                    const double d2 = std::floor(voxel_distance_squared(p, out.cells[id].point, g.voxel_size) * 16777216.0 + 0.5);
                    if (d2 < best[id]) {
                        best[id] = d2;
                        chosen[id] = p;
                    }
                }
        }
        for (size_t id = 0; id < out.cells.size(); ++id)
            if (best[id] < std::numeric_limits<double>::infinity()) out.cells[id].point = chosen[id];
    }
    return out;
}

}  // namespace lucent
