// Geometry of the procedural samples (samples.hpp): counts, bounds, closed and
// consistently oriented media, volumes against the analytic shapes, the
// bottle's coincident liquid/glass faces, and determinism.
//
// Welding and the closedness check are written here on purpose rather than
// taken from solids.hpp: the test is an independent check of what the baker's
// own welding will see (bitwise-equal positions are one vertex).
#include <catch2/catch.hpp>

#include "lucent/baker/error.hpp"
#include "lucent/baker/samples.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace {

using lucent::Primitive;
using lucent::Scene;
using lucent::Vec3;

constexpr double pi = 3.14159265358979323846;

using Key = std::array<uint64_t, 3>;

Key key_of(const Vec3& p) {
    Key k;
    for (size_t i = 0; i < 3; ++i) std::memcpy(&k[i], &p[i], sizeof(double));
    return k;
}

// Welded vertex id of every position: equal ids exactly when the positions
// are bitwise equal.
std::vector<uint32_t> weld(const Primitive& prim) {
    std::map<Key, uint32_t> ids;
    std::vector<uint32_t> out;
    out.reserve(prim.positions.size());
    for (const Vec3& p : prim.positions) {
        const auto it = ids.emplace(key_of(p), static_cast<uint32_t>(ids.size())).first;
        out.push_back(it->second);
    }
    return out;
}

// Empty when, after welding, no triangle repeats a vertex and every edge has
// exactly two incident triangles that use it in opposite directions (closed,
// manifold along edges, consistently oriented). Otherwise the first problem.
std::string closure_problem(const Primitive& prim) {
    const std::vector<uint32_t> w = weld(prim);
    std::map<std::pair<uint32_t, uint32_t>, int> directed;
    for (size_t t = 0; t < prim.triangle_count(); ++t) {
        const uint32_t v[3] = {w[prim.indices[3 * t]], w[prim.indices[3 * t + 1]],
                               w[prim.indices[3 * t + 2]]};
        if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0])
            return "triangle " + std::to_string(t) + " is degenerate after welding";
        for (int e = 0; e < 3; ++e) ++directed[{v[e], v[(e + 1) % 3]}];
    }
    for (const auto& entry : directed) {
        if (entry.second != 1)
            return "directed edge used " + std::to_string(entry.second) + " times";
        const auto reverse = directed.find({entry.first.second, entry.first.first});
        if (reverse == directed.end()) return "boundary edge (no opposite half-edge)";
    }
    return "";
}

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

double signed_volume(const Primitive& prim) {
    double v = 0.0;
    for (size_t t = 0; t < prim.triangle_count(); ++t) {
        const Vec3& p0 = prim.positions[prim.indices[3 * t]];
        const Vec3& p1 = prim.positions[prim.indices[3 * t + 1]];
        const Vec3& p2 = prim.positions[prim.indices[3 * t + 2]];
        v += dot(p0, cross(p1, p2)) / 6.0;
    }
    return v;
}

struct Box {
    Vec3 lo{1e300, 1e300, 1e300};
    Vec3 hi{-1e300, -1e300, -1e300};
};

Box bounds(const Scene& scene) {
    Box b;
    for (const auto& mesh : scene.meshes)
        for (const auto& prim : mesh.primitives)
            for (const Vec3& p : prim.positions)
                for (size_t i = 0; i < 3; ++i) {
                    b.lo[i] = std::min(b.lo[i], p[i]);
                    b.hi[i] = std::max(b.hi[i], p[i]);
                }
    return b;
}

size_t vertices(const Scene& scene) {
    size_t n = 0;
    for (const auto& mesh : scene.meshes)
        for (const auto& prim : mesh.primitives) n += prim.positions.size();
    return n;
}

size_t triangles(const Scene& scene) {
    size_t n = 0;
    for (const auto& mesh : scene.meshes)
        for (const auto& prim : mesh.primitives) n += prim.triangle_count();
    return n;
}

// Checks shared by every sample: scene bookkeeping, index ranges, unit
// normals on the triangle's right-hand side, no -0.0, closed media.
void check_common(const Scene& scene, const std::string& name) {
    CHECK(scene.format == "sample");
    CHECK(scene.source_path == "sample:" + name);
    REQUIRE(scene.meshes.size() == 1);
    CHECK(scene.meshes[0].name == name);
    REQUIRE(scene.instances.size() == 1);
    CHECK(scene.instances[0].mesh == 0);
    CHECK(scene.instances[0].node == 0);
    CHECK(scene.instances[0].node_name == name);
    CHECK(scene.instances[0].world == lucent::identity_matrix());
    for (const auto& material : scene.materials) {
        CHECK(material.has_volume);
        CHECK(material.has_transmission);
        CHECK(material.transmission_factor == 1.0);
    }
    for (const auto& prim : scene.meshes[0].primitives) {
        INFO("primitive with material " << prim.material);
        REQUIRE(prim.material >= 0);
        REQUIRE(static_cast<size_t>(prim.material) < scene.materials.size());
        REQUIRE(prim.indices.size() % 3 == 0);
        REQUIRE(prim.normals.size() == prim.positions.size());
        bool indices_in_range = true;
        for (uint32_t i : prim.indices) indices_in_range &= i < prim.positions.size();
        REQUIRE(indices_in_range);

        int negative_zeros = 0;
        for (const Vec3& p : prim.positions)
            for (double c : p) negative_zeros += (c == 0.0 && std::signbit(c)) ? 1 : 0;
        CHECK(negative_zeros == 0);

        double worst_length = 0.0;
        for (const auto& n : prim.normals) {
            const double len = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] +
                                         double(n[2]) * n[2]);
            worst_length = std::max(worst_length, std::fabs(len - 1.0));
        }
        CHECK(worst_length < 1e-6);

        // Each vertex normal lies on the side of the face normal (right-hand
        // rule): the winding and the normals agree on which side is outside.
        size_t disagreeing = 0;
        size_t tiny = 0;
        for (size_t t = 0; t < prim.triangle_count(); ++t) {
            const uint32_t* idx = &prim.indices[3 * t];
            const Vec3 face = cross(sub(prim.positions[idx[1]], prim.positions[idx[0]]),
                                    sub(prim.positions[idx[2]], prim.positions[idx[0]]));
            const double len = std::sqrt(dot(face, face));
            if (len < 1e-12) ++tiny;
            for (int k = 0; k < 3; ++k) {
                const auto& n = prim.normals[idx[k]];
                if (dot(face, {n[0], n[1], n[2]}) <= 0.1 * len) ++disagreeing;
            }
        }
        CHECK(tiny == 0);
        CHECK(disagreeing == 0);
        CHECK(closure_problem(prim).empty());
    }
}

}  // namespace

TEST_CASE("samples: names are stable", "[samples]") {
    CHECK(lucent::sample_names() == std::vector<std::string>{"cube-cavity", "torus", "bottle"});
}

TEST_CASE("samples: unknown name is a usage error", "[samples]") {
    CHECK_THROWS_AS(lucent::make_sample("teapot"), lucent::Error);
    try {
        lucent::make_sample("teapot");
        FAIL("no exception");
    } catch (const lucent::Error& e) {
        CHECK(e.status() == lucent::Status::usage);
        CHECK(std::string(e.what()) ==
              "unknown sample 'teapot' (known: cube-cavity, torus, bottle)");
    }
}

TEST_CASE("samples: cube-cavity", "[samples]") {
    const Scene scene = lucent::make_sample("cube-cavity");
    check_common(scene, "cube-cavity");
    REQUIRE(scene.meshes[0].primitives.size() == 1);
    REQUIRE(scene.materials.size() == 1);
    const auto& m = scene.materials[0];
    CHECK(m.name == "cube-material");
    CHECK(m.attenuation_color == std::array<double, 3>{0.9, 0.55, 0.35});
    CHECK(m.attenuation_distance == 0.5);
    CHECK(m.thickness_factor == 1.0);

    const size_t n = vertices(scene);
    CHECK(n >= 1800);
    CHECK(n <= 2300);

    const Box b = bounds(scene);
    for (size_t i = 0; i < 3; ++i) {
        CHECK(b.lo[i] == -0.5);
        CHECK(b.hi[i] == 0.5);
    }

    // The cavity's triangles face its centre: the medium's volume is the
    // cube's minus the sphere's.
    const double expected = 1.0 - 4.0 / 3.0 * pi * 0.3 * 0.3 * 0.3;
    const double volume = signed_volume(scene.meshes[0].primitives[0]);
    CHECK(std::fabs(volume - expected) < 0.01 * expected);

    // The sphere's vertices sit on radius 0.3 (the cube's are farther out).
    size_t on_sphere = 0;
    for (const Vec3& p : scene.meshes[0].primitives[0].positions) {
        const double r = std::sqrt(dot(p, p));
        if (r < 0.45) {
            CHECK(std::fabs(r - 0.3) < 1e-12);
            ++on_sphere;
        }
    }
    CHECK(on_sphere > 0);
}

TEST_CASE("samples: torus", "[samples]") {
    const Scene scene = lucent::make_sample("torus");
    check_common(scene, "torus");
    REQUIRE(scene.meshes[0].primitives.size() == 1);
    REQUIRE(scene.materials.size() == 1);
    const auto& m = scene.materials[0];
    CHECK(m.name == "torus-material");
    CHECK(m.attenuation_color == std::array<double, 3>{0.4, 0.8, 0.5});
    CHECK(m.attenuation_distance == 0.6);
    CHECK(m.thickness_factor == 0.8);

    CHECK(vertices(scene) == 9216);
    CHECK(triangles(scene) == 18432);

    const Box b = bounds(scene);
    constexpr double eps = 1e-12;
    CHECK(b.lo[0] >= -1.4 - eps);
    CHECK(b.hi[0] <= 1.4 + eps);
    CHECK(b.lo[1] >= -1.4 - eps);
    CHECK(b.hi[1] <= 1.4 + eps);
    CHECK(b.lo[2] >= -0.4 - eps);
    CHECK(b.hi[2] <= 0.4 + eps);
    // The extremes are reached (quarter turns are exact), not just bounded.
    CHECK(b.hi[0] > 1.4 - eps);
    CHECK(b.hi[2] > 0.4 - eps);

    const double expected = 2.0 * pi * pi * 1.0 * 0.4 * 0.4;
    const double volume = signed_volume(scene.meshes[0].primitives[0]);
    CHECK(std::fabs(volume - expected) < 0.01 * expected);
}

TEST_CASE("samples: bottle", "[samples]") {
    const Scene scene = lucent::make_sample("bottle");
    check_common(scene, "bottle");
    REQUIRE(scene.meshes[0].primitives.size() == 2);
    REQUIRE(scene.materials.size() == 2);
    const Primitive& glass = scene.meshes[0].primitives[0];
    const Primitive& liquid = scene.meshes[0].primitives[1];
    CHECK(glass.material == 0);
    CHECK(liquid.material == 1);
    CHECK(scene.materials[0].name == "glass");
    CHECK(scene.materials[0].ior == 1.5);
    CHECK(scene.materials[0].attenuation_distance == 2.0);
    CHECK(scene.materials[0].thickness_factor == 0.03);
    CHECK(scene.materials[1].name == "liquid");
    CHECK(scene.materials[1].ior == 1.33);
    CHECK(scene.materials[1].attenuation_distance == 0.25);
    CHECK(scene.materials[1].thickness_factor == 0.5);

    const size_t n = vertices(scene);
    CHECK(n >= 13000);
    CHECK(n <= 17000);

    const Box b = bounds(scene);
    CHECK(b.lo[1] == 0.0);
    CHECK(b.hi[1] == 1.0);
    for (size_t i : {size_t(0), size_t(2)}) {
        CHECK(b.lo[i] == -0.3);
        CHECK(b.hi[i] == 0.3);
    }

    const double glass_volume = signed_volume(glass);
    const double liquid_volume = signed_volume(liquid);
    CHECK(glass_volume > 0.0);
    CHECK(liquid_volume > 0.0);
    // The liquid is a cylinder of the inner body radius from the inner bottom
    // to the level.
    const double liquid_expected = pi * 0.27 * 0.27 * (0.5 - 0.03);
    CHECK(std::fabs(liquid_volume - liquid_expected) < 0.01 * liquid_expected);
    // The glass is a thin shell of thickness 0.03 between its outer and inner
    // surfaces, so its volume is close to 0.03 times their mean area (the
    // glass primitive's area is the sum of both).
    double glass_area = 0.0;
    for (size_t t = 0; t < glass.triangle_count(); ++t) {
        const uint32_t* i = &glass.indices[3 * t];
        const Vec3 c = cross(sub(glass.positions[i[1]], glass.positions[i[0]]),
                             sub(glass.positions[i[2]], glass.positions[i[0]]));
        glass_area += 0.5 * std::sqrt(dot(c, c));
    }
    const double shell_expected = 0.03 * glass_area / 2.0;
    CHECK(std::fabs(glass_volume - shell_expected) < 0.02 * shell_expected);

    // Every liquid triangle below the surface is a glass inner-wall triangle
    // with the same positions and the opposite winding (coincident faces).
    using Tri = std::array<Key, 3>;
    auto canonical = [](Key k0, Key k1, Key k2) {
        Tri t = {k0, k1, k2};
        while (!(t[0] <= t[1] && t[0] <= t[2])) t = {t[1], t[2], t[0]};
        return t;
    };
    std::set<Tri> glass_tris;
    for (size_t t = 0; t < glass.triangle_count(); ++t) {
        const uint32_t* i = &glass.indices[3 * t];
        glass_tris.insert(canonical(key_of(glass.positions[i[0]]), key_of(glass.positions[i[1]]),
                                    key_of(glass.positions[i[2]])));
    }
    size_t surface = 0;
    size_t shared = 0;
    size_t unmatched = 0;
    for (size_t t = 0; t < liquid.triangle_count(); ++t) {
        const uint32_t* i = &liquid.indices[3 * t];
        const Vec3& p0 = liquid.positions[i[0]];
        const Vec3& p1 = liquid.positions[i[1]];
        const Vec3& p2 = liquid.positions[i[2]];
        if (p0[1] == 0.5 && p1[1] == 0.5 && p2[1] == 0.5) {
            ++surface;
            continue;
        }
        ++shared;
        if (glass_tris.count(canonical(key_of(p0), key_of(p2), key_of(p1))) == 0) ++unmatched;
    }
    CHECK(surface > 0);
    CHECK(shared > 0);
    CHECK(unmatched == 0);

    // The liquid surface faces up and stays inside the inner wall.
    for (const Vec3& p : liquid.positions) {
        CHECK(p[1] >= 0.03 - 1e-12);
        CHECK(p[1] <= 0.5);
        CHECK(std::sqrt(p[0] * p[0] + p[2] * p[2]) <= 0.27 + 1e-12);
    }
}

TEST_CASE("samples: make_sample is deterministic", "[samples]") {
    for (const std::string& name : lucent::sample_names()) {
        INFO(name);
        const Scene a = lucent::make_sample(name);
        const Scene b = lucent::make_sample(name);
        REQUIRE(a.meshes[0].primitives.size() == b.meshes[0].primitives.size());
        for (size_t p = 0; p < a.meshes[0].primitives.size(); ++p) {
            const Primitive& pa = a.meshes[0].primitives[p];
            const Primitive& pb = b.meshes[0].primitives[p];
            REQUIRE(pa.positions.size() == pb.positions.size());
            CHECK(std::memcmp(pa.positions.data(), pb.positions.data(),
                              pa.positions.size() * sizeof(Vec3)) == 0);
            CHECK(pa.indices == pb.indices);
            CHECK(pa.normals == pb.normals);
        }
    }
}
