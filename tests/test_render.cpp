// Rendering (render.hpp): the GL shaders against the CPU reference, the
// light pass against ray casting, and what the methods must show.
#include "bake.hpp"
#include "shapes.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/gltf_bake.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/render.hpp"
#include "lucent/baker/vec3.hpp"
#include "lucent/baker/write.hpp"
#include "lucent/lut.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <string>

using namespace lucent;

namespace {

const std::string source_dir = LUCENT_SOURCE_DIR;

// Each sample baked once at a small resolution, as a .glb in the work dir.
const std::string& baked_sample(const std::string& name) {
    static std::map<std::string, std::string> paths;
    auto it = paths.find(name);
    if (it != paths.end()) return it->second;
    const Scene scene = load_scene(source_dir + "/samples/" + name + ".glb");
    const std::string out = std::string(LUCENT_TEST_WORK_DIR) + "/render-" + name + ".glb";
    write_baked_gltf(scene, {test::bake(scene, 24)}, out);
    return paths[name] = out;
}

struct Agreement {
    double within = 0.0;  // fraction of pixels with every channel within 2/255
    int max_diff = 0;     // in 1/255
};

Agreement compare(const Image& a, const Image& b) {
    REQUIRE(a.width == b.width);
    REQUIRE(a.height == b.height);
    size_t good = 0;
    Agreement r;
    for (size_t p = 0; p < size_t(a.width) * a.height; ++p) {
        int worst = 0;
        for (size_t c = 0; c < 3; ++c) {
            const long qa = std::lround(std::clamp(a.rgb[p * 3 + c], 0.0f, 1.0f) * 255.0f);
            const long qb = std::lround(std::clamp(b.rgb[p * 3 + c], 0.0f, 1.0f) * 255.0f);
            worst = std::max(worst, int(std::labs(qa - qb)));
        }
        good += worst <= 2;
        r.max_diff = std::max(r.max_diff, worst);
    }
    r.within = double(good) / double(size_t(a.width) * a.height);
    return r;
}

RenderView small_view() {
    RenderView v;
    v.width = v.height = 160;
    v.light_size = 512;
    return v;
}

}  // namespace

TEST_CASE("the GL shaders and the CPU reference give the same images of every sample", "[render]") {
    for (const char* name : {"cube-cavity", "torus", "bottle"}) {
        const auto asset = load_render_asset(baked_sample(name));
        for (RenderMethod method : {RenderMethod::lut, RenderMethod::lut_fragment, RenderMethod::tsm, RenderMethod::lambert}) {
            INFO(name << " method " << int(method));
            const Image gl = render(*asset, small_view(), method, RenderBackend::gl);
            const Image cpu = render(*asset, small_view(), method, RenderBackend::cpu);
            const Agreement a = compare(gl, cpu);
            INFO("within 2/255: " << a.within << ", max difference " << a.max_diff << "/255");
            CHECK(a.within >= 0.995);
            // Both draw the object lit through it: not two empty images
            // agreeing (lambert is dark where the light is behind).
            size_t lit = 0;
            for (float v : cpu.rgb) lit += v > 0.0f;
            if (method != RenderMethod::lambert) CHECK(lit > cpu.rgb.size() / 10);
        }
    }
}

TEST_CASE("the light pass's entry cells are the cells of the light rays' first hits", "[render]") {
    using K = CGAL::Exact_predicates_inexact_constructions_kernel;
    using Triangles = std::vector<K::Triangle_3>;
    using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, CGAL::AABB_triangle_primitive<K, Triangles::const_iterator>>>;
    for (const char* name : {"cube-cavity", "bottle"}) {
        INFO(name);
        const std::string path = baked_sample(name);
        const auto asset = load_render_asset(path);
        // An independent path: the table from the file, the triangles from the loader.
        const BakedAsset baked = read_baked_gltf(path);
        Lut lut;
        REQUIRE(lut_load(baked.tables[0].tlut.data(), baked.tables[0].tlut.size(), lut) == LutResult::ok);
        const Scene scene = load_scene(path);
        Triangles triangles;  // the samples place their mesh once, untransformed
        for (const BakedPrimitive& p : baked.tables[0].primitives)
            for (const Primitive& q : scene.meshes[size_t(p.mesh)].primitives) {
                if (q.source_index != p.primitive) continue;
                auto pt = [&](uint32_t v) { return K::Point_3(q.positions[v][0], q.positions[v][1], q.positions[v][2]); };
                for (size_t t = 0; t + 2 < q.indices.size(); t += 3)
                    triangles.emplace_back(pt(q.indices[t]), pt(q.indices[t + 1]), pt(q.indices[t + 2]));
            }
        const Tree tree(triangles.begin(), triangles.end());
        RenderView view = small_view();
        view.light_size = 256;
        for (RenderBackend backend : {RenderBackend::gl, RenderBackend::cpu}) {
            const LightPass pass = light_pass(*asset, view, backend);
            size_t hits = 0, same = 0;
            for (uint32_t y = 0; y < pass.size; ++y)
                for (uint32_t x = 0; x < pass.size; ++x) {
                    Vec3 o, d;
                    light_texel_ray(*asset, view, x, y, o, d);
                    const auto first = tree.first_intersection(K::Ray_3(K::Point_3(o[0], o[1], o[2]), K::Vector_3(d[0], d[1], d[2])));
                    const uint32_t got = pass.cell_plus_one[size_t(y) * pass.size + x];
                    if (!first) {
                        CHECK(got == 0);
                        continue;
                    }
                    const K::Point_3* p = boost::get<K::Point_3>(&first->first);
                    if (!p) continue;
                    ++hits;
                    same += got != 0 && got - 1 == lut.cell_of(std::array<double, 3>{p->x(), p->y(), p->z()});
                }
            INFO("backend " << int(backend) << ": " << same << " of " << hits << " texels");
            REQUIRE(hits > 1000);
            CHECK(double(same) >= 0.99 * double(hits));
        }
    }
}

TEST_CASE("against the exact image the LUT beats translucent shadow maps on the cavity scenes", "[render]") {
    for (const char* name : {"cube-cavity", "bottle"}) {
        INFO(name);
        const auto asset = load_render_asset(baked_sample(name));
        const RenderView view = small_view();
        const Image exact = render(*asset, view, RenderMethod::exact, RenderBackend::cpu);
        const Image lut = render(*asset, view, RenderMethod::lut, RenderBackend::cpu);
        const Image fragment = render(*asset, view, RenderMethod::lut_fragment, RenderBackend::cpu);
        const Image tsm = render(*asset, view, RenderMethod::tsm, RenderBackend::cpu);
        for (const Image* im : {&exact, &lut, &fragment, &tsm})
            for (float v : im->rgb) REQUIRE((std::isfinite(v) && v >= 0.0f && v <= 1.0f));
        const double lut_error = image_rmse(lut, exact), fragment_error = image_rmse(fragment, exact), tsm_error = image_rmse(tsm, exact);
        INFO("RMSE against exact: lut " << lut_error << ", lut-fragment " << fragment_error << ", tsm " << tsm_error);
        // Both scenes put a cavity in the light's path, which TSM counts as
        // material.
        CHECK(fragment_error < tsm_error);
        CHECK(lut_error < tsm_error);
    }
    CHECK_THROWS_AS(render(*load_render_asset(baked_sample("torus")), small_view(), RenderMethod::exact, RenderBackend::gl), Error);
}

TEST_CASE("extreme attenuation renders finite images that agree between GL and CPU", "[render][extremes]") {
    // sigma = +inf (attenuation colour 0), huge sigma * d, sigma = 0.
    Scene scene = load_scene(source_dir + "/samples/cube-cavity.glb");
    REQUIRE(scene.materials.size() == 1);
    scene.materials[0].attenuation_color = {0.0, 1.0, 1e-30};
    scene.materials[0].attenuation_distance = 1e-6;
    const std::string input = std::string(LUCENT_TEST_WORK_DIR) + "/render-extreme-input.glb";
    const std::string out = std::string(LUCENT_TEST_WORK_DIR) + "/render-extreme.glb";
    write_scene(scene, input);
    const Scene extreme = load_scene(input);
    write_baked_gltf(extreme, {test::bake(extreme, 12)}, out);
    const auto asset = load_render_asset(out);
    for (RenderMethod method : {RenderMethod::lut, RenderMethod::lut_fragment, RenderMethod::tsm}) {
        INFO("method " << int(method));
        const Image gl = render(*asset, small_view(), method, RenderBackend::gl);
        const Image cpu = render(*asset, small_view(), method, RenderBackend::cpu);
        size_t green = 0, red = 0;
        for (size_t i = 0; i < gl.rgb.size(); ++i) {
            REQUIRE(std::isfinite(gl.rgb[i]));
            REQUIRE((gl.rgb[i] >= 0.0f && gl.rgb[i] <= 1.0f));
            if (i % 3 == 1) green += gl.rgb[i] == 1.0f;  // sigma 0: no attenuation at all
            // sigma inf: 0 or 1 per fragment (per vertex, interpolation blends them).
            if (i % 3 == 0) red += gl.rgb[i] > 0.0f && gl.rgb[i] < 1.0f;
        }
        CHECK(green > 1000);
        if (method == RenderMethod::lut_fragment) CHECK(red == 0);
        CHECK(compare(gl, cpu).within >= 0.995);
    }
}

TEST_CASE("five media take two RGBA texel groups in the GL table and still match the CPU", "[render][media]") {
    Scene scene;
    Mesh mesh;
    mesh.name = "five";
    for (int k = 0; k < 5; ++k) {
        Material m;
        m.name = "medium" + std::to_string(k);
        m.has_volume = true;
        m.has_transmission = true;
        m.attenuation_color = {1.0 - 0.15 * k, 0.5 + 0.1 * k, 0.9};
        m.attenuation_distance = 0.3 + 0.2 * k;
        scene.materials.push_back(m);
        Primitive p;
        test::add_box(p, {-1.0 + 0.4 * k, -0.5, -0.5}, {-0.65 + 0.4 * k, 0.5, 0.5}, false);
        p.material = k;
        p.source_index = k;
        mesh.primitives.push_back(p);
    }
    scene.meshes.push_back(mesh);
    scene.instances.push_back(Instance{});
    const std::string input = std::string(LUCENT_TEST_WORK_DIR) + "/render-five-input.glb";
    const std::string out = std::string(LUCENT_TEST_WORK_DIR) + "/render-five.glb";
    write_scene(scene, input);
    const Scene loaded = load_scene(input);
    const BakedTable table = test::bake(loaded, 20);
    REQUIRE(table.channels.size() == 5);
    write_baked_gltf(loaded, {table}, out);
    const auto asset = load_render_asset(out);
    RenderView view = small_view();
    view.light_dir = {1.0, 0.2, -0.3};  // along the row of boxes: light crosses several media
    view.view_dir = {-0.2, 0.1, 1.0};
    for (RenderMethod method : {RenderMethod::lut, RenderMethod::lut_fragment}) {
        const Image gl = render(*asset, view, method, RenderBackend::gl);
        const Image cpu = render(*asset, view, method, RenderBackend::cpu);
        const Agreement a = compare(gl, cpu);
        INFO("method " << int(method) << ": within 2/255 " << a.within << ", max " << a.max_diff);
        CHECK(a.within >= 0.995);
        size_t attenuated = 0;
        for (float v : cpu.rgb) attenuated += v > 0.0f && v < 0.9f;
        CHECK(attenuated > 1000);
    }
}

TEST_CASE("an instanced mesh is lit per instance, with its node's scale, the same on GL and CPU", "[render]") {
    // The fixture's glass box is placed twice: at the origin, and at x = -2
    // scaled by 2 (its thickness doubles in world units).
    const Scene scene = load_scene(source_dir + "/tests/data/gltf/preserve/scene.gltf");
    const std::string out = std::string(LUCENT_TEST_WORK_DIR) + "/render-instanced.glb";
    write_baked_gltf(scene, {test::bake(scene, 16)}, out);
    const auto asset = load_render_asset(out);
    RenderView view = small_view();
    view.width = 240;
    for (RenderMethod method : {RenderMethod::lut, RenderMethod::lut_fragment, RenderMethod::tsm}) {
        INFO("method " << int(method));
        const Image gl = render(*asset, view, method, RenderBackend::gl);
        const Image cpu = render(*asset, view, method, RenderBackend::cpu);
        CHECK(compare(gl, cpu).within >= 0.995);
    }
    const Image exact = render(*asset, view, RenderMethod::exact, RenderBackend::cpu);
    const Image fragment = render(*asset, view, RenderMethod::lut_fragment, RenderBackend::cpu);
    // Both instances show; the table follows the exact image on each.
    size_t left = 0, right = 0;
    for (uint32_t y = 0; y < exact.height; ++y)
        for (uint32_t x = 0; x < exact.width; ++x)
            (x < exact.width / 2 ? left : right) += exact.rgb[(size_t(y) * exact.width + x) * 3] > 0.0f;
    CHECK(left > 500);
    CHECK(right > 200);
    INFO("RMSE lut-fragment against exact: " << image_rmse(fragment, exact));
    CHECK(image_rmse(fragment, exact) < 0.05);
}
