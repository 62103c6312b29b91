// The reference chords engine on CGAL (see chords.hpp). Written for being
// obviously right rather than fast; tests and the benchmark compare the
// exact engine against it.
#include "lucent/baker/chords.hpp"

#include "lucent/baker/vec3.hpp"

#include "union_find.hpp"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <optional>

namespace lucent {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using FacePrimitive = CGAL::AABB_face_graph_triangle_primitive<Mesh>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, FacePrimitive>>;
using Side = CGAL::Side_of_triangle_mesh<Mesh, K>;

// One connected surface of a medium, closed and (the check asks for it)
// without self-intersections, so CGAL's parity test answers for it alone.
struct Shell {
    Mesh mesh;
    std::unique_ptr<Tree> tree;
    std::unique_ptr<Side> side;
    int sign = 1;  // +1 outward (material inside), -1 inward (a cavity)
};

struct Medium {
    Mesh mesh;  // all of its triangles: the crossings and the pieces in faces
    std::unique_ptr<Tree> tree;
    std::vector<Shell> shells;
};

Point to_point(const Vec3& v) { return Point(v[0], v[1], v[2]); }

// Adds the non-degenerate triangles `which` of solid s to mesh, each with
// vertices of its own: the trees and the parity test read only the faces'
// points, and a soup never meets Surface_mesh's manifold rules, which refuse
// a face at a vertex where two shells touch (its missing faces lost
// crossings; fuzz_chords found it).
void add_triangles(Mesh& mesh, const Solid& s, const std::vector<uint32_t>& which) {
    for (uint32_t k : which) {
        const auto& t = s.triangles[k];
        if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) continue;
        mesh.add_face(mesh.add_vertex(to_point(s.points[t[0]])), mesh.add_vertex(to_point(s.points[t[1]])),
                      mesh.add_vertex(to_point(s.points[t[2]])));
    }
}

// The solid's shells: its triangles grouped by shared edges (two shells
// that touch at a vertex stay apart), each group's triangle indices.
std::vector<std::vector<uint32_t>> shells_of(const Solid& s) {
    UnionFind triangles(s.triangles.size());
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> first_of_edge;
    for (uint32_t k = 0; k < s.triangles.size(); ++k)
        for (size_t e = 0; e < 3; ++e) {
            const uint32_t a = s.triangles[k][e], b = s.triangles[k][(e + 1) % 3];
            const auto [it, added] = first_of_edge.emplace(std::minmax(a, b), k);
            if (!added) triangles.unite(k, it->second);
        }
    std::map<uint32_t, std::vector<uint32_t>> groups;
    for (uint32_t k = 0; k < s.triangles.size(); ++k) groups[triangles.find(k)].push_back(k);
    std::vector<std::vector<uint32_t>> out;
    for (auto& [root, members] : groups) out.push_back(std::move(members));
    return out;
}

// +1 when the triangles enclose a positive volume (outward), else -1: the
// divergence theorem about their first vertex.
int orientation_of(const Solid& s, const std::vector<uint32_t>& which) {
    const Vec3 o = s.points[s.triangles[which[0]][0]];
    double volume = 0.0;
    for (uint32_t k : which) {
        const Vec3 a = sub(s.points[s.triangles[k][0]], o), b = sub(s.points[s.triangles[k][1]], o),
                   c = sub(s.points[s.triangles[k][2]], o);
        volume += dot(a, cross(b, c));
    }
    return volume > 0.0 ? 1 : -1;
}

// Parameter of x along p + t (q - p).
double parameter(const Point& x, const Vec3& p, const Vec3& d, double dd) {
    return ((x.x() - p[0]) * d[0] + (x.y() - p[1]) * d[1] + (x.z() - p[2]) * d[2]) / dd;
}

}  // namespace

struct ReferenceChordTracer::Impl {
    std::vector<Medium> media;
    double tolerance = 0.0;

    // Closed-inside intervals of [0, 1] along p -> q in medium m.
    void intervals(size_t m, const Vec3& p, const Vec3& q, std::vector<std::pair<double, double>>& out) const {
        const Medium& med = media[m];
        const Vec3 d = sub(q, p);
        const double dd = dot(d, d);
        if (!(dd > 0.0) || med.mesh.number_of_faces() == 0) return;
        const K::Segment_3 segment(to_point(p), to_point(q));
        // Pieces lying in a face: of the triangles near the chord, those
        // whose plane holds both endpoints (within the tolerance). The
        // endpoints need not be near this medium's surface: a chord in the
        // plane of a face of two stacked media runs over both from a point
        // on either (until the twelfth session this pass was skipped when an
        // endpoint was farther than the tolerance from the medium's surface,
        // which lost such pieces: fuzz_chords found it).
        const double tol2 = tolerance * tolerance;
        std::vector<K::Triangle_3> planar;  // the triangles whose plane holds the chord
        CGAL::Bbox_3 box = segment.bbox();
        box = CGAL::Bbox_3(box.xmin() - tolerance, box.ymin() - tolerance, box.zmin() - tolerance,
                           box.xmax() + tolerance, box.ymax() + tolerance, box.zmax() + tolerance);
        std::vector<Tree::Primitive_id> near;
        med.tree->all_intersected_primitives(box, std::back_inserter(near));
        for (const auto face : near) {
            const auto h = med.mesh.halfedge(face);
            const K::Triangle_3 tri(med.mesh.point(med.mesh.source(h)), med.mesh.point(med.mesh.target(h)),
                                    med.mesh.point(med.mesh.target(med.mesh.next(h))));
            if (tri.is_degenerate()) continue;
            const K::Plane_3 plane = tri.supporting_plane();
            if (CGAL::squared_distance(plane, segment.source()) > tol2 ||
                CGAL::squared_distance(plane, segment.target()) > tol2)
                continue;
            planar.push_back(tri);
            // In the plane: the projected segment against the triangle, in
            // the coordinate plane the normal is most nearly perpendicular to.
            const K::Vector_3 n = plane.orthogonal_vector();
            const double an[3] = {std::fabs(n.x()), std::fabs(n.y()), std::fabs(n.z())};
            const int drop = an[0] >= an[1] && an[0] >= an[2] ? 0 : (an[1] >= an[2] ? 1 : 2);
            auto flat = [drop](const Point& x) {
                return drop == 0 ? K::Point_2(x.y(), x.z()) : drop == 1 ? K::Point_2(x.z(), x.x()) : K::Point_2(x.x(), x.y());
            };
            const K::Point_2 p2 = flat(plane.projection(segment.source())), q2 = flat(plane.projection(segment.target()));
            if (p2 == q2) continue;
            const K::Triangle_2 t2(flat(tri.vertex(0)), flat(tri.vertex(1)), flat(tri.vertex(2)));
            const auto overlap = CGAL::intersection(K::Segment_2(p2, q2), t2);
            if (!overlap) continue;
            if (const K::Segment_2* o = boost::get<K::Segment_2>(&*overlap)) {
                const K::Vector_2 e = q2 - p2;
                const double ee = e.squared_length();
                double a = ((o->source() - p2) * e) / ee, b = ((o->target() - p2) * e) / ee;
                if (a > b) std::swap(a, b);
                out.emplace_back(std::clamp(a, 0.0, 1.0), std::clamp(b, 0.0, 1.0));
            }
        }
        // The crossings, and the pieces between them.
        std::vector<double> ts = {0.0, 1.0};
        std::vector<Tree::Intersection_and_primitive_id<K::Segment_3>::Type> hits;
        med.tree->all_intersections(segment, std::back_inserter(hits));
        for (const auto& hit : hits) {
            if (const Point* x = boost::get<Point>(&hit.first)) {
                ts.push_back(parameter(*x, p, d, dd));
            } else if (const K::Segment_3* sgm = boost::get<K::Segment_3>(&hit.first)) {
                ts.push_back(parameter(sgm->source(), p, d, dd));
                ts.push_back(parameter(sgm->target(), p, d, dd));
            }
        }
        for (double& t : ts) t = std::clamp(t, 0.0, 1.0);
        std::sort(ts.begin(), ts.end());
        for (size_t k = 0; k + 1 < ts.size(); ++k) {
            const double a = ts[k], b = ts[k + 1];
            if (!(b > a)) continue;
            // Inside where the winding number is not zero: each shell's
            // parity times its orientation, so a solid nested in another of
            // the same medium, both outward, is inside (2), as the exact
            // engine and the voxelization count it (the medium's parity as a
            // whole made it a hollow). Taken at points of the piece off the
            // boundary. A piece between consecutive crossings is inside,
            // outside, or in a face, and then all of it is on the boundary,
            // or within the tolerance of a triangle whose plane holds the
            // chord: it is left to the pieces in faces above. (fuzz_chords,
            // twelfth session: counting a midpoint on the boundary as inside,
            // as before, made all of a chord inside that lies within the
            // tolerance of a face's plane but not in it, when its midpoint
            // rounded onto the face: no crossing splits such a chord where it
            // leaves the face; and a chord can touch the surface, or another
            // shell's edge, at its midpoint, the touch not among the
            // crossings.)
            // -1 on the boundary, else whether the winding number is not 0.
            auto inside_at = [&](double f) {
                const double t = a + f * (b - a);
                const Point x(p[0] + t * d[0], p[1] + t * d[1], p[2] + t * d[2]);
                if (std::any_of(planar.begin(), planar.end(),
                                [&](const K::Triangle_3& tri) { return CGAL::squared_distance(tri, x) <= tol2; }))
                    return -1;
                int winding = 0;
                for (const Shell& shell : med.shells) {
                    const CGAL::Bounded_side side = (*shell.side)(x);
                    if (side == CGAL::ON_BOUNDARY) return -1;
                    if (side == CGAL::ON_BOUNDED_SIDE) winding += shell.sign;
                }
                return winding != 0 ? 1 : 0;
            };
            // Two points that agree decide; else the majority of five (a
            // chord touching the surface at its midpoint, the touch not
            // among the crossings, can round inside there).
            const int first = inside_at(0.5), second = inside_at(0.381966);
            bool inside = first == 1 && second == 1;
            if (first != second || first == -1) {
                int votes_in = 0, votes = 0;
                for (double f : {0.5, 0.381966, 0.618034, 0.236068, 0.763932}) {
                    const int v = f == 0.5 ? first : f == 0.381966 ? second : inside_at(f);
                    votes += v != -1;
                    votes_in += v == 1;
                }
                inside = 2 * votes_in > votes;
            }
            if (inside) out.emplace_back(a, b);
        }
    }
};

ReferenceChordTracer::ReferenceChordTracer(const std::vector<const Solid*>& solids, double surface_tolerance)
    : impl_(new Impl) {
    impl_->tolerance = surface_tolerance;
    impl_->media.resize(solids.size());
    for (size_t m = 0; m < solids.size(); ++m) {
        Medium& med = impl_->media[m];
        const Solid& s = *solids[m];
        std::vector<uint32_t> all(s.triangles.size());
        std::iota(all.begin(), all.end(), 0u);
        add_triangles(med.mesh, s, all);
        med.tree = std::make_unique<Tree>(faces(med.mesh).first, faces(med.mesh).second, med.mesh);
        for (const std::vector<uint32_t>& triangles : shells_of(s)) {
            Shell shell;
            add_triangles(shell.mesh, s, triangles);
            if (shell.mesh.number_of_faces() == 0) continue;  // only degenerate triangles
            shell.sign = orientation_of(s, triangles);
            med.shells.push_back(std::move(shell));
        }
        // The shells' trees, built once they no longer move.
        for (Shell& shell : med.shells) {
            shell.tree = std::make_unique<Tree>(faces(shell.mesh).first, faces(shell.mesh).second, shell.mesh);
            shell.side = std::make_unique<Side>(*shell.tree);
        }
    }
}

ReferenceChordTracer::~ReferenceChordTracer() = default;

namespace {

// The total length of a union of intervals.
double union_length(std::vector<std::pair<double, double>>& intervals) {
    std::sort(intervals.begin(), intervals.end());
    double sum = 0.0, a = -1.0, b = -1.0;
    for (const auto& [x, y] : intervals) {
        if (x > b) {
            if (b > a) sum += b - a;
            a = x;
            b = y;
        } else {
            b = std::max(b, y);
        }
    }
    if (b > a) sum += b - a;
    return sum;
}

}  // namespace

void ReferenceChordTracer::thickness(const Vec3& p, const Vec3& q, bool merged, double* out) const {
    const double len = length(sub(q, p));
    std::vector<std::pair<double, double>> all;
    for (size_t m = 0; m < impl_->media.size(); ++m) {
        std::vector<std::pair<double, double>> iv;
        impl_->intervals(m, p, q, iv);
        if (merged) {
            all.insert(all.end(), iv.begin(), iv.end());
        } else {
            out[m] = union_length(iv) * len;
        }
    }
    if (merged) out[0] = union_length(all) * len;
}

}  // namespace lucent
