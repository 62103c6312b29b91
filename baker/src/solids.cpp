// Welding and checking the per-medium triangle sets.
#include "lucent/baker/solids.hpp"

#include "union_find.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <cstring>
#include <unordered_map>

namespace lucent {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using KPoint = Kernel::Point_3;
using KTriangle = Kernel::Triangle_3;
using KSegment = Kernel::Segment_3;

struct PositionKey {
    uint64_t bits[3];
    bool operator==(const PositionKey& o) const { return std::memcmp(bits, o.bits, sizeof bits) == 0; }
};
struct PositionHash {
    size_t operator()(const PositionKey& k) const {
        uint64_t h = 1469598103934665603ull;
        for (uint64_t b : k.bits) h = (h ^ b) * 1099511628211ull + (b >> 29);
        return size_t(h);
    }
};
PositionKey key_of(const Vec3& p) {
    PositionKey k;
    for (int c = 0; c < 3; ++c) {
        const double v = p[size_t(c)] == 0.0 ? 0.0 : p[size_t(c)];  // -0 welds with +0
        std::memcpy(&k.bits[c], &v, 8);
    }
    return k;
}

KPoint kp(const Vec3& p) { return KPoint(p[0], p[1], p[2]); }

struct StopSearch {};

}  // namespace

std::vector<Solid> build_solids(const Scene& scene) {
    std::vector<Solid> solids;
    for (size_t m = 0; m < scene.meshes.size(); ++m) {
        const Mesh& mesh = scene.meshes[m];
        std::vector<int> materials;
        for (const Primitive& p : mesh.primitives)
            if (std::find(materials.begin(), materials.end(), p.material) == materials.end()) materials.push_back(p.material);
        for (int material : materials) {
            Solid s;
            s.mesh = int(m);
            s.material = material;
            const std::string mesh_name = mesh.name.empty() ? "mesh " + std::to_string(m) : mesh.name;
            const std::string mat_name = material < 0 ? "default"
                : scene.materials[size_t(material)].name.empty() ? "material " + std::to_string(material)
                : scene.materials[size_t(material)].name;
            s.name = mesh_name + "/" + mat_name;
            std::unordered_map<PositionKey, uint32_t, PositionHash> index;
            for (size_t p = 0; p < mesh.primitives.size(); ++p) {
                const Primitive& prim = mesh.primitives[p];
                if (prim.material != material) continue;
                Solid::Source src;
                src.primitive = int(p);
                src.welded.resize(prim.positions.size());
                for (size_t v = 0; v < prim.positions.size(); ++v) {
                    auto [it, inserted] = index.emplace(key_of(prim.positions[v]), uint32_t(s.points.size()));
                    if (inserted) s.points.push_back(prim.positions[v]);
                    src.welded[v] = it->second;
                }
                for (size_t t = 0; t + 2 < prim.indices.size(); t += 3) {
                    const std::array<uint32_t, 3> tri{src.welded[prim.indices[t]], src.welded[prim.indices[t + 1]],
                                                      src.welded[prim.indices[t + 2]]};
                    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) ++s.dropped_triangles;
                    else s.triangles.push_back(tri);
                }
                s.original_vertices += prim.positions.size();
                s.sources.push_back(std::move(src));
            }
            solids.push_back(std::move(s));
        }
    }
    return solids;
}

SolidCheck check_solid(const Solid& solid, const CheckOptions& options) {
    SolidCheck r;
    const auto& T = solid.triangles;
    const auto& P = solid.points;

    // Edges: sort (lo, hi, direction) records; equal (lo, hi) runs are one edge.
    struct EdgeUse { uint32_t lo, hi; int8_t forward; };
    std::vector<EdgeUse> uses;
    uses.reserve(T.size() * 3);
    std::vector<char> degenerate(T.size(), 0);
    r.degenerate_triangles = solid.dropped_triangles;
    for (size_t t = 0; t < T.size(); ++t) {
        const auto& tri = T[t];
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] ||
            CGAL::collinear(kp(P[tri[0]]), kp(P[tri[1]]), kp(P[tri[2]]))) {
            degenerate[t] = 1;
            ++r.degenerate_triangles;
        }
        for (int e = 0; e < 3; ++e) {
            const uint32_t a = tri[size_t(e)], b = tri[size_t((e + 1) % 3)];
            if (a == b) continue;
            uses.push_back({std::min(a, b), std::max(a, b), int8_t(a < b ? 1 : -1)});
        }
    }
    std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
        return x.lo != y.lo ? x.lo < y.lo : x.hi < y.hi;
    });
    for (size_t i = 0; i < uses.size();) {
        size_t j = i;
        int sum = 0;
        while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) sum += uses[j++].forward;
        const size_t n = j - i;
        if (n == 1) ++r.boundary_edges;
        else if (n > 2) ++r.nonmanifold_edges;
        else if (sum != 0) ++r.misoriented_edges;
        i = j;
    }

    // Components and bounds over the vertices that triangles use.
    UnionFind uf(P.size());
    std::vector<char> used(P.size(), 0);
    for (const auto& tri : T) {
        uf.unite(tri[0], tri[1]);
        uf.unite(tri[1], tri[2]);
        used[tri[0]] = used[tri[1]] = used[tri[2]] = 1;
    }
    bool first = true;
    for (uint32_t v = 0; v < P.size(); ++v) {
        if (!used[v]) continue;
        if (uf.find(v) == v) ++r.components;
        for (size_t c = 0; c < 3; ++c) {
            if (first || P[v][c] < r.bounds[0][c]) r.bounds[0][c] = P[v][c];
            if (first || P[v][c] > r.bounds[1][c]) r.bounds[1][c] = P[v][c];
        }
        first = false;
    }

    // Signed volume about the bounds' centre, which keeps the terms small
    // for meshes far from the origin.
    Vec3 c;
    for (size_t k = 0; k < 3; ++k) c[k] = 0.5 * (r.bounds[0][k] + r.bounds[1][k]);
    double vol = 0.0, comp = 0.0;  // Kahan-compensated sum
    for (const auto& tri : T) {
        const Vec3 a{P[tri[0]][0] - c[0], P[tri[0]][1] - c[1], P[tri[0]][2] - c[2]};
        const Vec3 b{P[tri[1]][0] - c[0], P[tri[1]][1] - c[1], P[tri[1]][2] - c[2]};
        const Vec3 d{P[tri[2]][0] - c[0], P[tri[2]][1] - c[1], P[tri[2]][2] - c[2]};
        const double term = (a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) +
                             a[2] * (b[0] * d[1] - b[1] * d[0])) / 6.0;
        const double y = term - comp;
        const double t = vol + y;
        comp = (t - vol) - y;
        vol = t;
    }
    r.signed_volume = vol;

    if (!options.self_intersections) return r;

    // Self-intersections: candidate pairs from overlapping boxes, then an
    // exact test that ignores what adjacent triangles legitimately share.
    using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, uint32_t>;
    std::vector<Box> boxes;
    boxes.reserve(T.size());
    for (size_t t = 0; t < T.size(); ++t) {
        if (degenerate[t]) continue;
        CGAL::Bbox_3 bb = kp(P[T[t][0]]).bbox() + kp(P[T[t][1]]).bbox() + kp(P[T[t][2]]).bbox();
        boxes.emplace_back(bb, uint32_t(t));
    }
    auto intersects = [&](uint32_t i, uint32_t j) {
        const auto& a = T[i];
        const auto& b = T[j];
        int shared = 0, ai[3], bi[3];
        for (int x = 0; x < 3; ++x)
            for (int y = 0; y < 3; ++y)
                if (a[size_t(x)] == b[size_t(y)]) { ai[shared] = x; bi[shared] = y; ++shared; }
        if (shared == 3) return true;  // the same triangle twice
        const KTriangle ta(kp(P[a[0]]), kp(P[a[1]]), kp(P[a[2]]));
        const KTriangle tb(kp(P[b[0]]), kp(P[b[1]]), kp(P[b[2]]));
        if (shared == 0) return CGAL::do_intersect(ta, tb);
        if (shared == 1) {
            // Beyond the shared vertex, two triangles meet only where the edge
            // opposite it in one crosses the other.
            const KSegment oa(kp(P[a[size_t((ai[0] + 1) % 3)]]), kp(P[a[size_t((ai[0] + 2) % 3)]]));
            const KSegment ob(kp(P[b[size_t((bi[0] + 1) % 3)]]), kp(P[b[size_t((bi[0] + 2) % 3)]]));
            return CGAL::do_intersect(oa, tb) || CGAL::do_intersect(ob, ta);
        }
        // Sharing an edge: they overlap only when folded onto each other
        // (coplanar, third vertices on the same side of the edge).
        const uint32_t u = a[size_t(ai[0])], w = a[size_t(ai[1])];
        const uint32_t pa = a[size_t(3 - ai[0] - ai[1])], pb = b[size_t(3 - bi[0] - bi[1])];
        if (!CGAL::coplanar(kp(P[u]), kp(P[w]), kp(P[pa]), kp(P[pb]))) return false;
        return CGAL::coplanar_orientation(kp(P[u]), kp(P[w]), kp(P[pa]), kp(P[pb])) == CGAL::POSITIVE;
    };
    try {
        CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), [&](const Box& x, const Box& y) {
            if (intersects(x.info(), y.info())) {
                if (++r.self_intersections >= options.max_self_intersections) {
                    r.self_intersections_capped = true;
                    throw StopSearch{};
                }
            }
        });
    } catch (const StopSearch&) {
    }
    return r;
}

}  // namespace lucent
