// Baked glTF (gltf_bake.hpp): what goes in comes back out, and the input's
// other content survives the bake untouched.
#include "bake.hpp"

#include "lucent/baker/chords.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/gltf_bake.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/pipeline.hpp"
#include "lucent/baker/write.hpp"
#include "lucent/lut.hpp"
#include "lucent/packed.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

using namespace lucent;

namespace {

using Json = nlohmann::json;

const std::string source_dir = LUCENT_SOURCE_DIR;
const std::string preserve_input = source_dir + "/tests/data/gltf/preserve/scene.gltf";

std::string work(const std::string& name) { return std::string(LUCENT_TEST_WORK_DIR) + "/gltf-" + name; }

std::vector<uint8_t> slurp(const std::string& path) { return read_file_bytes(path); }

using test::bake;

// The JSON chunk of a GLB, or the text of a .gltf.
Json document_of(const std::string& path) {
    const std::vector<uint8_t> bytes = slurp(path);
    if (path.size() > 4 && path.compare(path.size() - 4, 4, ".glb") == 0) {
        REQUIRE(bytes.size() >= 20);
        uint32_t len;
        std::memcpy(&len, bytes.data() + 12, 4);
        REQUIRE(20 + size_t(len) <= bytes.size());
        return Json::parse(bytes.begin() + 20, bytes.begin() + 20 + len);
    }
    return Json::parse(bytes.begin(), bytes.end());
}

// The BIN chunk of a GLB.
std::vector<uint8_t> bin_of(const std::vector<uint8_t>& glb) {
    uint32_t json_len, bin_len;
    std::memcpy(&json_len, glb.data() + 12, 4);
    const size_t at = 20 + json_len;
    std::memcpy(&bin_len, glb.data() + at, 4);
    return std::vector<uint8_t>(glb.begin() + long(at + 8), glb.begin() + long(at + 8 + bin_len));
}

std::vector<uint8_t> view_bytes(const Json& doc, const std::vector<uint8_t>& buffer, size_t view) {
    const Json& v = doc["bufferViews"][view];
    const size_t offset = v.value("byteOffset", size_t(0)), length = v["byteLength"];
    REQUIRE(offset + length <= buffer.size());
    return std::vector<uint8_t>(buffer.begin() + long(offset), buffer.begin() + long(offset + length));
}

void check_same_geometry(const Scene& a, const Scene& b) {
    REQUIRE(a.meshes.size() == b.meshes.size());
    for (size_t m = 0; m < a.meshes.size(); ++m) {
        REQUIRE(a.meshes[m].primitives.size() == b.meshes[m].primitives.size());
        for (size_t p = 0; p < a.meshes[m].primitives.size(); ++p) {
            CHECK(a.meshes[m].primitives[p].positions == b.meshes[m].primitives[p].positions);
            CHECK(a.meshes[m].primitives[p].indices == b.meshes[m].primitives[p].indices);
            CHECK(a.meshes[m].primitives[p].material == b.meshes[m].primitives[p].material);
        }
    }
    REQUIRE(a.instances.size() == b.instances.size());
    for (size_t i = 0; i < a.instances.size(); ++i) CHECK(a.instances[i].world == b.instances[i].world);
}

}  // namespace

TEST_CASE("baked glTF gives back its table, its cells and its geometry, for every sample", "[gltf]") {
    for (const char* name : {"cube-cavity", "torus", "bottle"}) {
        INFO(name);
        const Scene scene = load_scene(source_dir + "/samples/" + name + ".glb");
        const BakedTable table = bake(scene, 16);
        REQUIRE(!table.primitives.empty());
        const std::string out = work(std::string(name) + ".glb");
        CHECK(write_baked_gltf(scene, {table}, out).empty());

        const BakedAsset back = read_baked_gltf(out);
        REQUIRE(back.tables.size() == 1);
        const BakedTable& t = back.tables[0];
        CHECK(t.tlut == table.tlut);
        CHECK(t.cell_count == table.cell_count);
        CHECK(t.mesh == table.mesh);
        REQUIRE(t.channels.size() == table.channels.size());
        for (size_t c = 0; c < t.channels.size(); ++c) {
            CHECK(t.channels[c].material == table.channels[c].material);
            CHECK(t.channels[c].media == table.channels[c].media);
        }
        REQUIRE(t.primitives.size() == table.primitives.size());
        for (size_t p = 0; p < t.primitives.size(); ++p) {
            CHECK(t.primitives[p].mesh == table.primitives[p].mesh);
            CHECK(t.primitives[p].primitive == table.primitives[p].primitive);
            CHECK(t.primitives[p].cells == table.primitives[p].cells);
        }
        // The table the runtime decodes from the asset is the one baked.
        Lut lut;
        REQUIRE(lut_load(t.tlut.data(), t.tlut.size(), lut) == LutResult::ok);
        CHECK(lut.cell_count() == table.cell_count);

        check_same_geometry(scene, load_scene(out));

        // Deterministic: the same bake writes the same bytes.
        const std::string again = work(std::string(name) + "-again.glb");
        write_baked_gltf(scene, {table}, again);
        CHECK(slurp(again) == slurp(out));
    }
}

TEST_CASE("baked .gltf with a .tlut sidecar reads back the same as the embedded .glb", "[gltf]") {
    const Scene scene = load_scene(source_dir + "/samples/bottle.glb");
    const BakedTable table = bake(scene, 14, /*merged=*/true);
    REQUIRE(table.channels.size() == 1);
    CHECK(table.channels[0].media.size() == 2);  // glass and liquid merged
    GltfBakeOptions options;
    options.tlut_sidecar = work("sidecar.tlut");
    const std::string out = work("sidecar.gltf");
    write_baked_gltf(scene, {table}, out, options);
    CHECK(slurp(work("sidecar.tlut")) == table.tlut);
    const Json doc = document_of(out);
    const Json& entry = doc["extensions"][thickness_lut_extension]["tables"][0];
    CHECK(entry["uri"] == "gltf-sidecar.tlut");
    CHECK(!entry.contains("bufferView"));
    CHECK(doc["buffers"][0]["uri"] == "gltf-sidecar.bin");
    const BakedAsset back = read_baked_gltf(out);
    REQUIRE(back.tables.size() == 1);
    CHECK(back.tables[0].tlut == table.tlut);
    REQUIRE(back.tables[0].primitives.size() == table.primitives.size());
    CHECK(back.tables[0].primitives[0].cells == table.primitives[0].cells);
    check_same_geometry(scene, load_scene(out));

    options.tlut_sidecar = "/tmp/elsewhere.tlut";
    CHECK_THROWS_AS(write_baked_gltf(scene, {table}, out, options), Error);
    options.tlut_sidecar = work("sidecar.bin");
    CHECK_THROWS_AS(write_baked_gltf(scene, {table}, out, options), Error);
    CHECK_THROWS_AS(write_baked_gltf(scene, {table}, work("sidecar.obj")), Error);
}

TEST_CASE("a bake keeps every part of the input it does not bake", "[gltf]") {
    const Scene scene = load_scene(preserve_input);
    const BakedTable table = bake(scene, 12);
    const std::string out = work("preserve.glb");
    CHECK(write_baked_gltf(scene, {table}, out).empty());
    const Json in = document_of(preserve_input);
    const Json outj = document_of(out);

    for (const char* key : {"asset", "scene", "scenes", "nodes", "materials", "textures", "samplers", "animations"}) {
        INFO(key);
        CHECK(outj[key] == in[key]);
    }
    CHECK(outj["extensions"]["VENDOR_custom_data"] == in["extensions"]["VENDOR_custom_data"]);
    for (const Json& e : in["extensionsUsed"])
        CHECK(std::find(outj["extensionsUsed"].begin(), outj["extensionsUsed"].end(), e) != outj["extensionsUsed"].end());
    CHECK(!outj.contains("extensionsRequired"));
    // The opaque mesh is untouched; the glass box gains only the cell IDs.
    CHECK(outj["meshes"][1] == in["meshes"][1]);
    Json glass = outj["meshes"][0];
    Json& prim = glass["primitives"][0];
    REQUIRE(prim["attributes"].contains("_FEATURE_ID_0"));
    prim["attributes"].erase("_FEATURE_ID_0");
    prim.erase("extensions");
    CHECK(glass == in["meshes"][0]);

    // Every accessor and bufferView of the input is still there, with the
    // same bytes, now in the one merged buffer.
    const std::vector<uint8_t> in_buffer = slurp(source_dir + "/tests/data/gltf/preserve/scene.bin");
    const std::vector<uint8_t> out_buffer = bin_of(slurp(out));
    REQUIRE(outj["buffers"].size() == 1);
    for (size_t a = 0; a < in["accessors"].size(); ++a) CHECK(outj["accessors"][a] == in["accessors"][a]);
    for (size_t v = 0; v < in["bufferViews"].size(); ++v) {
        INFO("bufferView " << v);
        CHECK(view_bytes(outj, out_buffer, v) == view_bytes(in, in_buffer, v));
        CHECK(outj["bufferViews"][v].value("byteStride", 0) == in["bufferViews"][v].value("byteStride", 0));
        CHECK(outj["bufferViews"][v].value("target", 0) == in["bufferViews"][v].value("target", 0));
    }
    // The external image is embedded, byte for byte.
    const Json& image = outj["images"][0];
    CHECK(image["name"] == "checker");
    CHECK(image["mimeType"] == "image/png");
    CHECK(!image.contains("uri"));
    CHECK(view_bytes(outj, out_buffer, image["bufferView"]) == slurp(source_dir + "/tests/data/gltf/preserve/checker.png"));

    // The instanced mesh has one table (mesh space) and its cells are the bake's.
    const BakedAsset back = read_baked_gltf(out);
    REQUIRE(back.tables.size() == 1);
    CHECK(back.tables[0].mesh == 0);
    REQUIRE(back.tables[0].primitives.size() == 1);
    CHECK(back.tables[0].primitives[0].cells == table.primitives[0].cells);
    check_same_geometry(scene, load_scene(out));
}

TEST_CASE("baking a baked asset replaces the earlier bake instead of adding to it", "[gltf]") {
    const Scene scene = load_scene(preserve_input);
    const std::string first = work("rebake-1.glb"), second = work("rebake-2.glb");
    write_baked_gltf(scene, {bake(scene, 10)}, first);
    const Scene baked = load_scene(first);
    const BakedTable table = bake(baked, 12);
    write_baked_gltf(baked, {table}, second);
    const Json doc = document_of(second);
    CHECK(doc["extensions"][thickness_lut_extension]["tables"].size() == 1);
    const Json& prim = doc["meshes"][0]["primitives"][0];
    CHECK(prim["extensions"]["EXT_mesh_features"]["featureIds"].size() == 1);
    CHECK(prim["attributes"].contains("_FEATURE_ID_0"));
    CHECK(!prim["attributes"].contains("_FEATURE_ID_1"));
    size_t used = 0;
    for (const Json& e : doc["extensionsUsed"]) used += e == thickness_lut_extension;
    CHECK(used == 1);
    // The first bake's table and cell IDs are gone, not just unreferenced.
    const Json first_doc = document_of(first);
    CHECK(doc["bufferViews"].size() == first_doc["bufferViews"].size());
    const size_t old_table = first_doc["extensions"][thickness_lut_extension]["tables"][0]["byteLength"].get<size_t>();
    CHECK(slurp(second).size() <= slurp(first).size() - old_table + table.tlut.size() + 4096);
    const BakedAsset back = read_baked_gltf(second);
    CHECK(back.tables[0].tlut == table.tlut);
    CHECK(back.tables[0].primitives[0].cells == table.primitives[0].cells);
}

TEST_CASE("mesh-only input baked to glTF gets a medium material for its channel", "[gltf]") {
    const std::string obj = work("box.obj");
    {
        const Scene box = load_scene(preserve_input);
        Scene only;
        only.format = "glb";
        Mesh m;
        m.primitives.push_back(box.meshes[0].primitives[0]);
        m.primitives[0].material = -1;
        only.meshes.push_back(m);
        only.instances.push_back(Instance{});
        write_scene(only, obj);
    }
    const Scene scene = load_scene(obj);
    const BakedTable table = bake(scene, 10);
    REQUIRE(table.channels[0].material == -1);
    const std::string out = work("box-from-obj.glb");
    write_baked_gltf(scene, {table}, out);
    const Json doc = document_of(out);
    REQUIRE(doc["materials"].size() == 1);
    CHECK(doc["materials"][0]["extensions"].contains("KHR_materials_volume"));
    CHECK(doc["meshes"][0]["primitives"][0]["material"] == 0);
    const BakedAsset back = read_baked_gltf(out);
    CHECK(back.tables[0].channels[0].material == 0);
    CHECK(back.tables[0].primitives[0].cells == table.primitives[0].cells);
}

TEST_CASE("reading a baked asset refuses broken references with invalid_input", "[gltf]") {
    const Scene scene = load_scene(preserve_input);
    const BakedTable table = bake(scene, 10);
    const std::string good = work("broken.gltf");
    write_baked_gltf(scene, {table}, good);
    const Json doc = document_of(good);
    auto expect_invalid = [&](const Json& broken, const char* why) {
        INFO(why);
        const std::string path = work("broken-variant.gltf");
        const std::string text = broken.dump();
        write_file_bytes(path, std::vector<uint8_t>(text.begin(), text.end()));
        try {
            read_baked_gltf(path);
            FAIL("read_baked_gltf accepted it");
        } catch (const Error& e) {
            CHECK(e.status() == Status::invalid_input);
        }
    };
    // The variants name the good file's .bin, which lies beside them.
    Json d = doc;
    d["extensions"].erase(thickness_lut_extension);
    expect_invalid(d, "no extension");
    d = doc;
    d["extensions"][thickness_lut_extension]["tables"][0]["byteLength"] = 96;
    expect_invalid(d, "byteLength differs from the bufferView");
    d = doc;
    d["extensions"][thickness_lut_extension]["tables"][0]["uri"] = "x.tlut";
    expect_invalid(d, "both bufferView and uri");
    d = doc;
    d["extensions"][thickness_lut_extension]["tables"][0]["bufferView"] = 999;
    expect_invalid(d, "missing bufferView");
    d = doc;
    d["extensions"][thickness_lut_extension]["tables"][0]["channels"][0]["material"] = 7;
    expect_invalid(d, "missing material");
    d = doc;
    d["meshes"][0]["primitives"][0]["extensions"][thickness_lut_extension]["featureId"] = 3;
    expect_invalid(d, "featureId out of range");
    d = doc;
    d["meshes"][0]["primitives"][0]["extensions"][thickness_lut_extension]["table"] = 1;
    expect_invalid(d, "table out of range");
    d = doc;
    d["extensions"][thickness_lut_extension]["tables"][0]["cellCount"] = 2;
    expect_invalid(d, "cell IDs beyond cellCount");
    d = doc;
    d["bufferViews"][d["accessors"].back()["bufferView"].get<size_t>()]["byteLength"] = 8;
    expect_invalid(d, "cell IDs do not fit their bufferView");
    d = doc;
    d["accessors"].back()["componentType"] = 5125;
    expect_invalid(d, "UNSIGNED_INT cell IDs");
    d = doc;
    d["meshes"][0]["primitives"][0]["extensions"]["EXT_mesh_features"].erase("featureIds");
    expect_invalid(d, "no featureIds (a missing member, not only a wrong one)");
    d = doc;
    d["extensions"][thickness_lut_extension]["tables"][0]["channels"].push_back({{"material", 0}, {"media", {0}}});
    expect_invalid(d, "more channels declared than the table holds");
    d = doc;
    d["extensions"][thickness_lut_extension]["tables"][0]["name"] = 17;
    expect_invalid(d, "a name that is not a string");
    d = doc;
    d["meshes"][0]["primitives"][0]["extensions"]["EXT_mesh_features"]["featureIds"][0]["attribute"] = "zero";
    expect_invalid(d, "an attribute index that is not a number");
    try {
        read_baked_gltf(work("no-such-file.glb"));
        FAIL("read a missing file");
    } catch (const Error& e) {
        CHECK(e.status() == Status::io);
    }
}

TEST_CASE("Draco output decodes to the same cell IDs and indices and to positions within the quantization step", "[gltf]") {
    const Scene scene = load_scene(preserve_input);
    const BakedTable table = bake(scene, 12);
    GltfBakeOptions options;
    options.draco = true;
    const std::string out = work("draco.glb");
    // The fixture's vendor extension might reference buffer data lucent
    // cannot see, so the uncompressed copies stay, with a warning.
    const std::vector<std::string> warnings = write_baked_gltf(scene, {table}, out, options);
    REQUIRE(warnings.size() == 1);
    CHECK(warnings[0].find("VENDOR_custom_data") != std::string::npos);
    const Json doc = document_of(out);
    const Json& prim = doc["meshes"][0]["primitives"][0];
    REQUIRE(prim["extensions"].contains("KHR_draco_mesh_compression"));
    CHECK(prim["extensions"]["KHR_draco_mesh_compression"]["attributes"].contains("_FEATURE_ID_0"));
    CHECK(prim["extensions"]["KHR_draco_mesh_compression"]["attributes"].contains("TEXCOORD_0"));
    CHECK(doc["extensionsRequired"] == Json::array({"KHR_draco_mesh_compression"}));
    // Only the baked primitive is compressed; the opaque one keeps its data.
    CHECK(doc["meshes"][1] == document_of(preserve_input)["meshes"][1]);

    const BakedAsset back = read_baked_gltf(out);
    REQUIRE(back.tables.size() == 1);
    CHECK(back.tables[0].tlut == table.tlut);
    REQUIRE(back.tables[0].primitives.size() == 1);
    CHECK(back.tables[0].primitives[0].cells == table.primitives[0].cells);

    const Scene decoded = load_scene(out);
    const Primitive& a = scene.meshes[0].primitives[0];
    const Primitive& b = decoded.meshes[0].primitives[0];
    CHECK(b.indices == a.indices);
    REQUIRE(b.positions.size() == a.positions.size());
    const double step = 1.0 / ((1 << 14) - 1);  // the box's extent is 1
    for (size_t v = 0; v < a.positions.size(); ++v)
        for (int k = 0; k < 3; ++k) CHECK(std::fabs(a.positions[v][size_t(k)] - b.positions[v][size_t(k)]) <= step);

    // Without unknown extensions the uncompressed copies are dropped: the
    // bottle's Draco file is smaller by more than its geometry's raw size
    // less the Draco stream.
    const Scene bottle = load_scene(source_dir + "/samples/bottle.glb");
    const BakedTable bottle_table = bake(bottle, 12);
    const std::string small = work("draco-bottle.glb"), plain = work("draco-bottle-plain.glb");
    CHECK(write_baked_gltf(bottle, {bottle_table}, small, options).empty());
    write_baked_gltf(bottle, {bottle_table}, plain);
    const Json small_doc = document_of(small);
    CHECK(slurp(small).size() + 100000 < slurp(plain).size());
    for (const Json& view : small_doc["bufferViews"]) CHECK(view["byteLength"].get<size_t>() > 0);
    CHECK(read_baked_gltf(small).tables[0].primitives[0].cells == bottle_table.primitives[0].cells);
}

TEST_CASE("a Draco input is baked with its stream kept and the cell IDs beside it", "[gltf]") {
    // The Draco bake of the bottle is the Draco input; baking it again must
    // not read the old IDs its stream still holds.
    const Scene bottle = load_scene(source_dir + "/samples/bottle.glb");
    GltfBakeOptions options;
    options.draco = true;
    const std::string input = work("draco-input.glb"), out = work("draco-input-baked.glb");
    write_baked_gltf(bottle, {bake(bottle, 10)}, input, options);
    const Scene scene = load_scene(input);
    const BakedTable table = bake(scene, 12);
    CHECK(write_baked_gltf(scene, {table}, out).empty());
    const Json doc = document_of(out);
    const Json& prim = doc["meshes"][0]["primitives"][0];
    REQUIRE(prim["extensions"].contains("KHR_draco_mesh_compression"));
    CHECK(!prim["extensions"]["KHR_draco_mesh_compression"]["attributes"].contains("_FEATURE_ID_0"));
    CHECK(prim["attributes"].contains("_FEATURE_ID_0"));
    const BakedAsset back = read_baked_gltf(out);
    REQUIRE(back.tables[0].primitives.size() == 1);
    CHECK(back.tables[0].primitives[0].cells == table.primitives[0].cells);
}
