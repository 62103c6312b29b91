// lucent baker, stage 1 of the pipeline: the Scene.
//
// A Scene is what the loaders (load.hpp) produce from any input format: the
// meshes with their original vertex lists (nothing welded, nothing dropped),
// the materials with the translucency extensions lucent reads, and the node
// instances with their world transforms. Later stages (solids.hpp) build the
// per-medium triangle sets from it; writers (gltf_write.hpp, mesh_write.hpp)
// serialize it.
//
// Units: positions are in mesh space, as the reader delivers them: float32
// values (glTF, and OpenMesh's readers for OBJ/PLY/STL/OFF) widened to double
// without rounding. Node transforms are kept on
// the instances, not applied to the positions: a mesh instanced by several
// nodes is baked once, in mesh space.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace lucent {

using Vec3 = std::array<double, 3>;
// Column-major 4x4 matrix, as glTF stores node.matrix.
using Mat4 = std::array<double, 16>;

constexpr Mat4 identity_matrix() {
    return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
}

struct Material {
    std::string name;
    // Which of the extensions that make a material translucent it carries.
    bool has_volume = false;                // KHR_materials_volume
    bool has_transmission = false;          // KHR_materials_transmission
    bool has_diffuse_transmission = false;  // KHR_materials_diffuse_transmission
    // KHR_materials_volume values (defaults as that extension defines them).
    std::array<double, 3> attenuation_color = {1.0, 1.0, 1.0};
    double attenuation_distance = std::numeric_limits<double>::infinity();
    double thickness_factor = 0.0;
    // Base colour factor, kept so written samples render sensibly.
    std::array<double, 4> base_color = {1.0, 1.0, 1.0, 1.0};
    double transmission_factor = 0.0;
    double ior = 1.5;

    bool translucent() const {
        return has_volume || has_transmission || has_diffuse_transmission;
    }
};

struct Primitive {
    // Index into Scene::materials, or -1 for glTF's default material.
    int material = -1;
    // This primitive's index in its mesh in the file. Skipped primitives
    // (points, lines) leave gaps, so it can differ from the index here.
    int source_index = 0;
    // The original vertex list, in file order. Seams split by UVs or normals
    // stay split here; solids.hpp welds them for topology only.
    std::vector<Vec3> positions;
    // Optional per-vertex normals (empty, or one per position).
    std::vector<std::array<float, 3>> normals;
    // Triangles as triples of indices into positions. Strips and fans are
    // converted to lists by the loaders; every index is < positions.size().
    std::vector<uint32_t> indices;

    size_t triangle_count() const { return indices.size() / 3; }
};

struct Mesh {
    std::string name;
    std::vector<Primitive> primitives;
};

// One placement of a mesh in the scene: a node that references it.
struct Instance {
    int mesh = 0;
    std::string node_name;
    int node = -1;       // glTF node index, -1 for formats without nodes
    Mat4 world = identity_matrix();
};

struct Scene {
    std::string source_path;
    std::string format;  // "glb", "gltf", "obj", "ply", "stl", "off"
    std::vector<Mesh> meshes;
    std::vector<Material> materials;
    std::vector<Instance> instances;
    // KHR_lights_punctual directional lights placed by the scene's nodes:
    // world space, unit length, towards the light (the node's +Z).
    std::vector<Vec3> directional_lights;
    // Non-fatal findings of the loader (skipped primitives, ignored data).
    std::vector<std::string> warnings;

    size_t vertex_count() const;
    size_t triangle_count() const;
};

// p transformed by the affine matrix m (column-major).
Vec3 transform_point(const Mat4& m, const Vec3& p);
// Determinant of the upper-left 3x3 block: the volume scale of a transform.
double linear_determinant(const Mat4& m);
// a * b for column-major 4x4 matrices.
Mat4 multiply(const Mat4& a, const Mat4& b);
// The inverse of an affine transform (zero linear part when singular).
Mat4 invert_affine(const Mat4& m);

}  // namespace lucent
