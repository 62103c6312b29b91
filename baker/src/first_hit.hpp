// Internal: where a ray first meets a triangle soup (CGAL's AABB tree),
// for the metric's light entry points (accuracy.cpp) and the exact render
// (render.cpp).
#pragma once

#include "lucent/baker/scene.hpp"
#include "lucent/baker/solids.hpp"

#include <memory>

namespace lucent::detail {

class FirstHit {
public:
    FirstHit();
    ~FirstHit();
    FirstHit(FirstHit&&) noexcept;
    FirstHit& operator=(FirstHit&&) noexcept;

    void add(const Vec3& a, const Vec3& b, const Vec3& c);
    // Builds the tree; call once after the last add(), before any query.
    void build();
    bool empty() const;
    // The first point where the ray from `from` through `towards` meets a
    // triangle; false when it meets none (or only along an edge-on face).
    // Thread-safe after build().
    bool cast(const Vec3& from, const Vec3& towards, Vec3& hit) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// A built FirstHit over every triangle of `solids`, and the diagonal of
// their points' bounds (what the light rays start beyond). Empty (and
// diagonal 0) when the solids hold no triangle.
FirstHit first_hit_of(const std::vector<Solid>& solids, double& diagonal);

}  // namespace lucent::detail
