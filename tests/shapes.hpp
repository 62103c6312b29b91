// Meshes the tests build by hand.
#pragma once

#include "lucent/baker/scene.hpp"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace lucent::test {

// A closed axis-aligned box as 12 outward (or, flipped, inward) triangles.
inline void add_box(Primitive& p, const Vec3& lo, const Vec3& hi, bool inward) {
    const uint32_t b = uint32_t(p.positions.size());
    for (int c = 0; c < 8; ++c) p.positions.push_back({c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]});
    const uint32_t f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                               {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    for (const auto& t : f) {
        p.indices.push_back(b + t[0]);
        p.indices.push_back(b + (inward ? t[2] : t[1]));
        p.indices.push_back(b + (inward ? t[1] : t[2]));
    }
}

// `scene` with every position p of its first mesh moved to p * scale + shift
// * scale on each axis.
inline Scene scaled_copy(Scene scene, double scale, double shift) {
    for (Primitive& p : scene.meshes[0].primitives)
        for (Vec3& v : p.positions)
            for (size_t a = 0; a < 3; ++a) v[a] = v[a] * scale + shift * scale;
    return scene;
}

// A scene of one mesh ("test") holding `primitives` at the origin: one
// translucent material ("m") for all of them, or with medium_per_primitive
// one each ("m0", "m1", ...: separate media). translucent = false gives
// materials without KHR_materials_volume, which nothing bakes.
inline Scene scene_of(std::vector<Primitive> primitives, bool medium_per_primitive = false, bool translucent = true) {
    Scene s;
    Mesh mesh;
    mesh.name = "test";
    for (size_t k = 0; k < primitives.size(); ++k) {
        if (k == 0 || medium_per_primitive) {
            Material m;
            m.name = medium_per_primitive ? "m" + std::to_string(k) : "m";
            m.has_volume = translucent;
            s.materials.push_back(m);
        }
        primitives[k].material = int(s.materials.size()) - 1;
        primitives[k].source_index = int(k);
        mesh.primitives.push_back(std::move(primitives[k]));
    }
    s.meshes.push_back(std::move(mesh));
    s.instances.push_back(Instance{});
    return s;
}

}  // namespace lucent::test
