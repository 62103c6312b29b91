#include "first_hit.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace lucent::detail {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Triangles = std::vector<K::Triangle_3>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, CGAL::AABB_triangle_primitive<K, Triangles::const_iterator>>>;

K::Point_3 point(const Vec3& p) { return K::Point_3(p[0], p[1], p[2]); }

}  // namespace

struct FirstHit::Impl {
    Triangles triangles;
    std::unique_ptr<Tree> tree;
};

FirstHit::FirstHit() : impl_(std::make_unique<Impl>()) {}
FirstHit::~FirstHit() = default;
FirstHit::FirstHit(FirstHit&&) noexcept = default;
FirstHit& FirstHit::operator=(FirstHit&&) noexcept = default;

void FirstHit::add(const Vec3& a, const Vec3& b, const Vec3& c) { impl_->triangles.emplace_back(point(a), point(b), point(c)); }

void FirstHit::build() { impl_->tree = std::make_unique<Tree>(impl_->triangles.begin(), impl_->triangles.end()); }

bool FirstHit::empty() const { return impl_->triangles.empty(); }

bool FirstHit::cast(const Vec3& from, const Vec3& towards, Vec3& hit) const {
    if (!impl_->tree || impl_->triangles.empty()) return false;
    const auto first = impl_->tree->first_intersection(K::Ray_3(point(from), point(towards)));
    if (!first) return false;
    const K::Point_3* p = boost::get<K::Point_3>(&first->first);
    if (!p) return false;
    hit = {p->x(), p->y(), p->z()};
    return true;
}

FirstHit first_hit_of(const std::vector<Solid>& solids, double& diagonal) {
    FirstHit surface;
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (const Solid& s : solids) {
        for (const auto& t : s.triangles) surface.add(s.points[t[0]], s.points[t[1]], s.points[t[2]]);
        for (const Vec3& p : s.points)
            for (size_t a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], p[a]);
                hi[a] = std::max(hi[a], p[a]);
            }
    }
    diagonal = 0.0;
    if (surface.empty()) return surface;
    surface.build();
    for (size_t a = 0; a < 3; ++a) diagonal += (hi[a] - lo[a]) * (hi[a] - lo[a]);
    diagonal = std::sqrt(diagonal);
    return surface;
}

}  // namespace lucent::detail
