// The reference chords engine on CGAL (see chords.hpp). Written for being
// obviously right rather than fast; tests and the benchmark compare the
// exact engine against it.
#include "lucent/baker/chords.hpp"

#include "lucent/baker/vec3.hpp"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

namespace lucent {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using FacePrimitive = CGAL::AABB_face_graph_triangle_primitive<Mesh>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, FacePrimitive>>;
using Side = CGAL::Side_of_triangle_mesh<Mesh, K>;

struct Medium {
    Mesh mesh;
    std::unique_ptr<Tree> tree;
    std::unique_ptr<Side> side;
};

Point to_point(const Vec3& v) { return Point(v[0], v[1], v[2]); }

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
            const double mid = 0.5 * (a + b);
            const Point x(p[0] + mid * d[0], p[1] + mid * d[1], p[2] + mid * d[2]);
            if ((*med.side)(x) != CGAL::ON_UNBOUNDED_SIDE) out.emplace_back(a, b);
        }
        // Pieces lying in a face (within the tolerance of both endpoints).
        const double tol2 = tolerance * tolerance;
        if (med.tree->squared_distance(to_point(p)) > tol2 || med.tree->squared_distance(to_point(q)) > tol2) return;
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
    }
};

ReferenceChordTracer::ReferenceChordTracer(const std::vector<const Solid*>& solids, double surface_tolerance)
    : impl_(new Impl) {
    impl_->tolerance = surface_tolerance;
    impl_->media.resize(solids.size());
    for (size_t m = 0; m < solids.size(); ++m) {
        Medium& med = impl_->media[m];
        std::vector<CGAL::SM_Vertex_index> vs;
        for (const Vec3& v : solids[m]->points) vs.push_back(med.mesh.add_vertex(to_point(v)));
        for (const auto& t : solids[m]->triangles) {
            // Surface_mesh refuses faces that break its manifold rules; the
            // baked solids are closed and oriented (the check refuses others),
            // but degenerate faces are skipped so the tree never holds them.
            if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) continue;
            med.mesh.add_face(vs[t[0]], vs[t[1]], vs[t[2]]);
        }
        med.tree = std::make_unique<Tree>(faces(med.mesh).first, faces(med.mesh).second, med.mesh);
        med.tree->accelerate_distance_queries();
        med.side = std::make_unique<Side>(*med.tree);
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
