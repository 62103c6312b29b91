// Exact inside/outside along grid lines (see grid.hpp for the method).
#include "lucent/baker/grid.hpp"

#include "lucent/baker/error.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace lucent {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using P2 = Kernel::Point_2;

// Sign of orient2d(a, b, p) for p perturbed to (p.u + e, p.v + e^2), e -> 0.
// Exact: CGAL's filtered predicate decides the unperturbed sign, and the
// perturbation's leading term only compares input coordinates.
int perturbed_orientation(const P2& a, const P2& b, const P2& p) {
    const CGAL::Orientation o = CGAL::orientation(a, b, p);
    if (o != CGAL::COLLINEAR) return o == CGAL::LEFT_TURN ? 1 : -1;
    // orient(a, b, p + (e, e^2)) = orient(a, b, p) - (b.v - a.v) e + (b.u - a.u) e^2
    if (a.y() != b.y()) return a.y() > b.y() ? 1 : -1;
    if (a.x() != b.x()) return b.x() > a.x() ? 1 : -1;
    return 0;  // a == b: a degenerate edge
}

// Where the line (u, v) = (pu, pv) meets the triangle, along the axis: the
// barycentric mix of the vertices' axis coordinates, with weights from the
// projected sub-triangle areas. Unlike solving the plane equation (which
// divides by the normal's axis component, zero in floating point for a
// sliver that is exactly not edge-on), it is always finite and inside the
// triangle's extent.
double crossing_coordinate(const Vec3& A, const Vec3& B, const Vec3& C, size_t axis, size_t u, size_t v, double pu,
                           double pv, int facing, double lo_t, double hi_t) {
    auto area = [&](const Vec3& p, const Vec3& q) {
        return (q[u] - p[u]) * (pv - p[v]) - (q[v] - p[v]) * (pu - p[u]);
    };
    const double wa = std::max(0.0, facing * area(B, C));
    const double wb = std::max(0.0, facing * area(C, A));
    const double wc = std::max(0.0, facing * area(A, B));
    const double sum = wa + wb + wc;
    if (!(sum > 0.0) || !std::isfinite(sum)) return 0.5 * (lo_t + hi_t);
    const double t = (wa * A[axis] + wb * B[axis] + wc * C[axis]) / sum;
    return std::min(hi_t, std::max(lo_t, t));
}

}  // namespace

std::array<uint32_t, 3> Grid::voxel_of(const Vec3& p) const {
    std::array<uint32_t, 3> v{};
    for (size_t a = 0; a < 3; ++a) {
        const double f = std::floor((p[a] - origin[a]) / voxel_size);
        v[a] = f < 0 ? 0u : f >= double(dims[a]) ? dims[a] - 1 : uint32_t(f);
    }
    return v;
}

Grid make_grid(const std::vector<const Solid*>& solids, uint32_t resolution) {
    if (resolution < 4 || resolution > max_resolution)
        throw Error(Status::usage, "resolution " + std::to_string(resolution) + " is outside [4, " +
                                       std::to_string(max_resolution) + "]");
    Vec3 lo{0, 0, 0}, hi{0, 0, 0};
    bool first = true;
    for (const Solid* s : solids)
        for (const auto& tri : s->triangles)
            for (uint32_t v : tri) {
                const Vec3& p = s->points[v];
                for (size_t a = 0; a < 3; ++a) {
                    lo[a] = first ? p[a] : std::min(lo[a], p[a]);
                    hi[a] = first ? p[a] : std::max(hi[a], p[a]);
                }
                first = false;
            }
    const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
    if (first || !(extent > 0.0)) throw Error(Status::invalid_input, "the baked media have no extent");
    Grid g;
    // N voxels span the longest axis plus one voxel of padding each side.
    g.voxel_size = extent / double(resolution - 2);
    for (size_t a = 0; a < 3; ++a) {
        const double span = hi[a] - lo[a];
        const uint32_t n = std::min<uint32_t>(resolution, uint32_t(std::ceil(span / g.voxel_size)) + 2);
        g.dims[a] = std::max<uint32_t>(n, 3);
        // Centred: the padding is split evenly around the bounds.
        g.origin[a] = 0.5 * (lo[a] + hi[a]) - 0.5 * g.dims[a] * g.voxel_size;
    }
    return g;
}

Voxelization voxelize(const std::vector<const Solid*>& solids, const Grid& grid) {
    Voxelization vox;
    vox.grid = grid;
    vox.media = solids.size();
    const double h = grid.voxel_size;
    // The three axes' lines are independent: one task each. Within a line,
    // crossings are sorted afterwards, so the result does not depend on the
    // thread count.
    tbb::parallel_for(0, 3, [&](int axis) {
        const size_t u = size_t((axis + 1) % 3), v = size_t((axis + 2) % 3);
        auto& lines = vox.crossings[size_t(axis)];
        lines.assign(size_t(grid.dims[u]) * grid.dims[v], {});
        for (size_t m = 0; m < solids.size(); ++m) {
            const Solid& s = *solids[m];
            for (size_t t = 0; t < s.triangles.size(); ++t) {
                const Vec3& A = s.points[s.triangles[t][0]];
                const Vec3& B = s.points[s.triangles[t][1]];
                const Vec3& C = s.points[s.triangles[t][2]];
                const P2 a(A[u], A[v]), b(B[u], B[v]), c(C[u], C[v]);
                const CGAL::Orientation facing = CGAL::orientation(a, b, c);
                if (facing == CGAL::COLLINEAR) continue;  // edge-on: the perturbed lines miss it
                const int f = facing == CGAL::LEFT_TURN ? 1 : -1;
                // Candidate lines: those whose centres fall in the projected
                // bounds, widened by a whole line each way, because the division
                // here rounds differently from the centres' own formula (far
                // from the origin a bound equal to a centre could otherwise
                // drop its line). The exact perturbed test below decides.
                auto range = [&](size_t ax, double lo_c, double hi_c, uint32_t& first, uint32_t& last) {
                    const double l = std::ceil((lo_c - grid.origin[ax]) / h - 0.5) - 1.0;
                    const double r = std::floor((hi_c - grid.origin[ax]) / h - 0.5) + 1.0;
                    if (!(l <= r) || r < 0.0 || l > double(grid.dims[ax]) - 1.0) return false;
                    first = uint32_t(std::max(0.0, l));
                    last = uint32_t(std::min(double(grid.dims[ax]) - 1.0, r));
                    return true;
                };
                uint32_t u0, u1, v0, v1;
                if (!range(u, std::min({A[u], B[u], C[u]}), std::max({A[u], B[u], C[u]}), u0, u1) ||
                    !range(v, std::min({A[v], B[v], C[v]}), std::max({A[v], B[v], C[v]}), v0, v1))
                    continue;
                const double lo_t = std::min({A[size_t(axis)], B[size_t(axis)], C[size_t(axis)]});
                const double hi_t = std::max({A[size_t(axis)], B[size_t(axis)], C[size_t(axis)]});
                for (uint32_t jv = v0; jv <= v1; ++jv)
                    for (uint32_t ju = u0; ju <= u1; ++ju) {
                        const double pu = grid.origin[u] + (ju + 0.5) * h, pv = grid.origin[v] + (jv + 0.5) * h;
                        const P2 p(pu, pv);
                        if (perturbed_orientation(a, b, p) != f || perturbed_orientation(b, c, p) != f ||
                            perturbed_orientation(c, a, p) != f)
                            continue;
                        Crossing x;
                        x.t = crossing_coordinate(A, B, C, size_t(axis), u, v, pu, pv, f, lo_t, hi_t);
                        // The triangle's normal along the axis has the sign of
                        // its projected orientation: facing -axis means the line
                        // (going +axis) enters the medium there.
                        x.sign = int8_t(-f);
                        x.medium = uint16_t(m);
                        x.triangle = uint32_t(t);
                        lines[vox.line_index(axis, ju, jv)].push_back(x);
                    }
            }
        }
        const uint32_t n = grid.dims[size_t(axis)];
        for (auto& line : lines) {
            std::sort(line.begin(), line.end(), [](const Crossing& p, const Crossing& q) {
                return p.t != q.t ? p.t < q.t : p.medium != q.medium ? p.medium < q.medium : p.triangle < q.triangle;
            });
            // Sorted, so one sweep over the centres assigns them all.
            uint32_t j = 0;
            for (Crossing& x : line) {
                while (j < n && grid.origin[size_t(axis)] + (j + 0.5) * h < x.t) ++j;
                x.centre = j;
            }
        }
    });
    // Inside: the winding number along x of the crossings before each centre.
    vox.inside.assign(solids.size(), std::vector<uint8_t>(grid.voxel_count(), 0));
    tbb::parallel_for(uint32_t(0), grid.dims[2], [&](uint32_t k) {
        std::vector<int> winding(solids.size());
        for (uint32_t j = 0; j < grid.dims[1]; ++j) {
            const auto& line = vox.crossings[0][vox.line_index(0, j, k)];
            std::fill(winding.begin(), winding.end(), 0);
            size_t next = 0;
            for (uint32_t i = 0; i < grid.dims[0]; ++i) {
                while (next < line.size() && line[next].centre <= i) {
                    winding[line[next].medium] += line[next].sign;
                    ++next;
                }
                for (size_t m = 0; m < solids.size(); ++m)
                    if (winding[m] != 0) vox.inside[m][grid.index(i, j, k)] = 1;
            }
        }
    });
    return vox;
}

}  // namespace lucent
