// Solids: welding and the per-medium check on small meshes whose answers are
// known exactly.
#include <catch2/catch.hpp>

#include "lucent/baker/check.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/solids.hpp"

#include <cmath>

using namespace lucent;

namespace {

// A tetrahedron with outward-facing triangles; volume 1/6.
Primitive tetra(double dx = 0.0) {
    Primitive p;
    p.material = 0;
    p.positions = {{dx, 0, 0}, {dx + 1, 0, 0}, {dx, 1, 0}, {dx, 0, 1}};
    p.indices = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
    return p;
}

Scene scene_of(std::vector<Primitive> prims) {
    Scene s;
    Material m;
    m.name = "m";
    m.has_volume = true;
    s.materials.push_back(m);
    Mesh mesh;
    mesh.name = "t";
    mesh.primitives = std::move(prims);
    s.meshes.push_back(mesh);
    s.instances.push_back(Instance{});
    return s;
}

SolidCheck check_one(const Scene& s) {
    const std::vector<Solid> solids = build_solids(s);
    REQUIRE(solids.size() == 1);
    return check_solid(solids[0]);
}

}  // namespace

TEST_CASE("a closed tetrahedron", "[solids]") {
    const SolidCheck c = check_one(scene_of({tetra()}));
    CHECK(c.closed());
    CHECK(c.edge_manifold());
    CHECK(c.oriented());
    CHECK_FALSE(c.self_intersecting());
    CHECK(c.degenerate_triangles == 0);
    CHECK(c.components == 1);
    CHECK(c.signed_volume == Approx(1.0 / 6.0).epsilon(1e-14));
    CHECK(c.bounds[0] == Vec3{0, 0, 0});
    CHECK(c.bounds[1] == Vec3{1, 1, 1});
}

TEST_CASE("defects are counted", "[solids][extremes]") {
    SECTION("inside out: negative volume, still oriented") {
        Primitive p = tetra();
        for (size_t t = 0; t < p.indices.size(); t += 3) std::swap(p.indices[t + 1], p.indices[t + 2]);
        const SolidCheck c = check_one(scene_of({p}));
        CHECK(c.oriented());
        CHECK(c.signed_volume == Approx(-1.0 / 6.0));
        const CheckReport r = check_scene(scene_of({p}));
        CHECK_FALSE(r.bakeable());
    }
    SECTION("a missing face leaves three boundary edges") {
        Primitive p = tetra();
        p.indices.resize(9);
        const SolidCheck c = check_one(scene_of({p}));
        CHECK(c.boundary_edges == 3);
        CHECK_FALSE(c.closed());
    }
    SECTION("one flipped face makes its three edges misoriented") {
        Primitive p = tetra();
        std::swap(p.indices[1], p.indices[2]);
        CHECK(check_one(scene_of({p})).misoriented_edges == 3);
    }
    SECTION("a fin on an edge is non-manifold") {
        Primitive p = tetra();
        p.positions.push_back({0.5, -1, 0.5});
        p.indices.insert(p.indices.end(), {0, 1, 4});
        const SolidCheck c = check_one(scene_of({p}));
        CHECK(c.nonmanifold_edges == 1);
        CHECK(c.boundary_edges == 2);
    }
    SECTION("two interpenetrating tetrahedra intersect; two apart do not") {
        const SolidCheck overlap = check_one(scene_of({tetra(0.0), tetra(0.25)}));
        CHECK(overlap.self_intersecting());
        CHECK(overlap.components == 2);
        const SolidCheck apart = check_one(scene_of({tetra(0.0), tetra(3.0)}));
        CHECK_FALSE(apart.self_intersecting());
        CHECK(apart.signed_volume == Approx(2.0 / 6.0));
    }
    SECTION("tetrahedra touching at one vertex share it without intersecting") {
        Primitive a = tetra(0.0), b = tetra(0.0);
        for (Vec3& v : b.positions) v = {-v[0], -v[1], -v[2]};
        for (size_t t = 0; t < b.indices.size(); t += 3) std::swap(b.indices[t + 1], b.indices[t + 2]);
        const SolidCheck c = check_one(scene_of({a, b}));
        CHECK_FALSE(c.self_intersecting());
        CHECK(c.components == 1);  // vertex-connected through the welded origin
    }
    SECTION("a triangle folded back onto its neighbour overlaps it") {
        Primitive p;
        p.material = 0;
        p.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.5, 0.5, 0}};
        p.indices = {0, 1, 2, 1, 0, 3};  // coplanar, third vertices on the same side of edge 0-1
        CHECK(check_one(scene_of({p})).self_intersecting());
        p.positions[3] = {0.5, -0.5, 0};  // the other side: a flat, valid fold-out
        CHECK_FALSE(check_one(scene_of({p})).self_intersecting());
    }
    SECTION("degenerate triangles: repeated vertex and collinear") {
        Primitive p = tetra();
        p.positions.push_back({2, 0, 0});
        p.indices.insert(p.indices.end(), {0, 1, 4, 0, 0, 1});
        CHECK(check_one(scene_of({p})).degenerate_triangles == 2);
    }
}

TEST_CASE("welding joins split seams exactly and keeps the original vertex map", "[solids]") {
    Primitive p = tetra();
    // Split vertex 0 into four copies, one per triangle using it, as a
    // flat-shaded export does; one copy spells its zeros as -0.0.
    p.positions.push_back({0, 0, 0});
    p.positions.push_back({-0.0, 0, -0.0});
    p.indices = {0, 2, 1, 4, 1, 3, 5, 3, 2, 1, 2, 3};
    const std::vector<Solid> solids = build_solids(scene_of({p}));
    REQUIRE(solids.size() == 1);
    const Solid& s = solids[0];
    CHECK(s.points.size() == 4);
    CHECK(s.original_vertices == 6);
    REQUIRE(s.sources.size() == 1);
    CHECK(s.sources[0].welded[4] == s.sources[0].welded[0]);
    CHECK(s.sources[0].welded[5] == s.sources[0].welded[0]);
    CHECK(check_solid(s).closed());
    // A vertex 1 ulp away is a different vertex: welding never uses a tolerance.
    p.positions[5] = {std::nextafter(0.0, 1.0), 0, 0};
    CHECK_FALSE(check_solid(build_solids(scene_of({p}))[0]).closed());
}

TEST_CASE("media are grouped by material, and only translucent ones are baked", "[solids][extremes]") {
    Scene s = scene_of({tetra(0.0), tetra(3.0)});
    Material opaque;
    opaque.name = "opaque";
    s.materials.push_back(opaque);
    s.meshes[0].primitives[1].material = 1;
    const CheckReport r = check_scene(s);
    REQUIRE(r.media.size() == 2);
    CHECK(r.media[0].baked);
    CHECK_FALSE(r.media[1].baked);
    CHECK(r.bakeable());
    // Naming the opaque material bakes it instead.
    CheckSceneOptions o;
    o.materials = {"opaque"};
    const CheckReport named = check_scene(s, o);
    CHECK_FALSE(named.media[0].baked);
    CHECK(named.media[1].baked);
    o.materials = {"nope"};
    CHECK_THROWS_AS(check_scene(s, o), Error);
    // No translucent material at all: not bakeable, with the reason.
    s.materials[0].has_volume = false;
    const CheckReport none = check_scene(s);
    CHECK_FALSE(none.bakeable());
    REQUIRE(none.reasons.size() == 1);
    CHECK(none.reasons[0].find("no translucent material") != std::string::npos);
}
