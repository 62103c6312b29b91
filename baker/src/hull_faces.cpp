#include "hull_faces.hpp"

#include "lattice_plane.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include <algorithm>

namespace lucent {
namespace {

using i128 = __int128;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;

// (b - a) x (c - a) for lattice points: differences below 2^31, products
// below 2^62, their differences below 2^63.
void cross_of(const int64_t a[3], const int64_t b[3], const int64_t c[3], int64_t n[3]) {
    const int64_t u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const int64_t v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    n[0] = u[1] * v[2] - u[2] * v[1];
    n[1] = u[2] * v[0] - u[0] * v[2];
    n[2] = u[0] * v[1] - u[1] * v[0];
}

}  // namespace

HullFaces hull_face_triangles(const std::vector<std::array<std::array<int32_t, 3>, 3>>& corners,
                              const std::vector<std::array<int64_t, 3>>& normals) {
    HullFaces marks;
    marks.sign.assign(corners.size(), 0);
    marks.plane.assign(corners.size(), 0);
    std::vector<std::array<int32_t, 3>> points;
    points.reserve(3 * corners.size());
    for (const auto& t : corners)
        for (const auto& v : t) points.push_back(v);
    std::sort(points.begin(), points.end());
    points.erase(std::unique(points.begin(), points.end()), points.end());
    if (points.size() < 4) return marks;
    // Points that span no volume have no hull faces to speak of (CGAL then
    // returns a polygon): four points not in one plane, or none.
    // points[0] and points[1] differ; a third point off their line, then a
    // fourth off the plane of the three.
    auto at = [&](size_t i, int64_t q[3]) {
        for (size_t a = 0; a < 3; ++a) q[a] = points[i][a];
    };
    int64_t p0[3], p1[3], p2[3], n[3] = {0, 0, 0};
    at(0, p0);
    at(1, p1);
    size_t third = 2;
    for (; third < points.size(); ++third) {
        at(third, p2);
        cross_of(p0, p1, p2, n);
        if (n[0] != 0 || n[1] != 0 || n[2] != 0) break;
    }
    bool solid = false;
    for (size_t i = third + 1; i < points.size() && !solid; ++i)
        solid = i128(n[0]) * (points[i][0] - p0[0]) + i128(n[1]) * (points[i][1] - p0[1]) +
                    i128(n[2]) * (points[i][2] - p0[2]) !=
                0;
    if (!solid) return marks;
    std::vector<Point> cgal_points;
    cgal_points.reserve(points.size());
    for (const auto& p : points) cgal_points.emplace_back(double(p[0]), double(p[1]), double(p[2]));
    CGAL::Surface_mesh<Point> hull;
    CGAL::convex_hull_3(cgal_points.begin(), cgal_points.end(), hull);
    std::vector<LatticePlane> faces;
    faces.reserve(hull.number_of_faces());
    for (const auto f : hull.faces()) {
        int64_t v[3][3];
        size_t k = 0;
        for (const auto vertex : CGAL::vertices_around_face(hull.halfedge(f), hull)) {
            if (k == 3) break;
            const Point& p = hull.point(vertex);
            for (size_t a = 0; a < 3; ++a) v[k][a] = int64_t(p[int(a)]);
            ++k;
        }
        if (k != 3) continue;
        int64_t n[3];
        cross_of(v[0], v[1], v[2], n);
        if (n[0] == 0 && n[1] == 0 && n[2] == 0) continue;
        faces.push_back(lattice_plane(n, v[0]));  // CGAL orients the hull's faces outward
    }
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
    std::vector<uint32_t> number(faces.size(), ~0u);  // the planes marked triangles lie in, numbered as met
    for (size_t t = 0; t < corners.size(); ++t) {
        const int64_t a[3] = {corners[t][0][0], corners[t][0][1], corners[t][0][2]};
        const int64_t* n = normals[t].data();
        if (n[0] == 0 && n[1] == 0 && n[2] == 0) continue;
        for (int sign : {1, -1}) {
            const LatticePlane plane = lattice_plane(n, a, sign);
            const auto it = std::lower_bound(faces.begin(), faces.end(), plane);
            if (it == faces.end() || !(*it == plane)) continue;
            uint32_t& k = number[size_t(it - faces.begin())];
            if (k == ~0u) k = marks.planes++;
            marks.sign[t] = int8_t(sign);
            marks.plane[t] = k;
            break;
        }
    }
    return marks;
}

}  // namespace lucent
