// lucent baker, stage 2: Solids, the per-medium triangle sets, and their check.
//
// A medium is the set of a mesh's primitives that share one material. Its
// Solid welds vertices with bitwise-equal positions (seams split by UVs or
// normals join again) for topology, while remembering, for every original
// vertex, which welded vertex it became: later stages give each original
// vertex a cell through that map.
//
// Welding is exact on purpose: a tolerance would merge distinct vertices of
// thin walls and change the solid. -0.0 and +0.0 weld together.
#pragma once

#include "lucent/baker/scene.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lucent {

struct Solid {
    int mesh = 0;
    int material = -1;  // -1: no material (formats without materials)
    std::string name;   // "<mesh name>/<material name>" for messages
    std::vector<Vec3> points;                       // welded vertices
    std::vector<std::array<uint32_t, 3>> triangles;  // into points
    // For each primitive of the mesh in this medium: its index in the mesh and
    // the welded vertex of each of its original vertices.
    struct Source {
        int primitive = 0;
        std::vector<uint32_t> welded;
    };
    std::vector<Source> sources;
    size_t original_vertices = 0;
    // Triangles left out because two of their corners weld to one point
    // (a repeated index, or two vertices at the same position): an edge
    // walked there and back, with no area and no orientation, that seals
    // no crack. Kept, they would make that edge look non-manifold. Zero-area
    // triangles with three distinct corners stay: they can seal a T-junction.
    size_t dropped_triangles = 0;
};

// Groups every mesh's primitives by material and welds each group.
// Solids come out ordered by (mesh, first appearance of the material).
std::vector<Solid> build_solids(const Scene& scene);

struct SolidCheck {
    size_t boundary_edges = 0;      // edges with one incident triangle
    size_t nonmanifold_edges = 0;   // edges with more than two
    size_t misoriented_edges = 0;   // two-triangle edges traversed the same way by both
    size_t degenerate_triangles = 0;  // repeated vertex (Solid::dropped_triangles) or zero area (exact test)
    size_t self_intersections = 0;  // intersecting triangle pairs found (capped)
    bool self_intersections_capped = false;
    size_t components = 0;          // vertex-connected components
    double signed_volume = 0.0;     // divergence theorem; meaningful when closed and oriented
    std::array<Vec3, 2> bounds{};   // min and max corner

    bool closed() const { return boundary_edges == 0; }
    bool edge_manifold() const { return nonmanifold_edges == 0; }
    bool oriented() const { return misoriented_edges == 0; }
    bool self_intersecting() const { return self_intersections > 0; }
};

struct CheckOptions {
    bool self_intersections = true;
    // Stop counting intersecting pairs after this many (the answer "yes" is
    // already known; counting all of a badly broken mesh can be quadratic).
    size_t max_self_intersections = 10000;
};

// Topology, geometry and self-intersection of one solid. Exact predicates
// (CGAL Epick) decide degeneracy and intersection.
SolidCheck check_solid(const Solid& solid, const CheckOptions& options = {});

}  // namespace lucent
