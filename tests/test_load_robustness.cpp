// Loaders on damaged bytes: every truncated prefix and a deterministic set of
// corrupted copies of a valid file, in every format, either load or fail with
// lucent::Error carrying a documented status. Anything else (a crash, another
// exception, a hang caught by CTest's timeout) fails the test.
#include <catch2/catch.hpp>

#include "lucent/baker/error.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/samples.hpp"
#include "lucent/baker/write.hpp"

#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace {

std::vector<uint8_t> sample_bytes(const std::string& test, const std::string& ext, bool ascii) {
    // A small closed mesh keeps the many loads cheap: the cube-cavity sample.
    // One file per test case: CTest runs them in parallel.
    const std::string path = std::string(LUCENT_TEST_WORK_DIR) + "/robust-" + test + "-" + (ascii ? "ascii" : "bin") + "." + ext;
    lucent::WriteOptions o;
    o.ascii = ascii;
    lucent::write_scene(lucent::make_sample("cube-cavity"), path, o);
    std::ifstream in(path, std::ios::binary);
    return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

// Loads; returns the status (ok when it loaded).
lucent::Status try_load(const std::vector<uint8_t>& bytes, size_t size, const std::string& ext) {
    try {
        lucent::load_scene_from_memory(bytes.data(), size, ext);
        return lucent::Status::ok;
    } catch (const lucent::Error& e) {
        return e.status();
    }
}

bool documented(lucent::Status s) {
    return s == lucent::Status::ok || s == lucent::Status::invalid_input || s == lucent::Status::unsupported;
}

struct Format {
    const char* ext;
    bool ascii;
};
const Format formats[] = {{"glb", false}, {"obj", true}, {"off", true}, {"ply", false},
                          {"ply", true},  {"stl", false}, {"stl", true}};

}  // namespace

TEST_CASE("every truncated prefix is handled", "[robustness][extremes]") {
    for (const Format& f : formats) {
        const std::vector<uint8_t> bytes = sample_bytes("prefix", f.ext, f.ascii);
        INFO(f.ext << (f.ascii ? " ascii" : " binary") << ", " << bytes.size() << " bytes");
        REQUIRE(try_load(bytes, bytes.size(), f.ext) == lucent::Status::ok);
        // Every prefix of the first 512 bytes (headers), then 400 cuts spread over the rest.
        std::vector<size_t> cuts;
        for (size_t n = 0; n < std::min<size_t>(512, bytes.size()); ++n) cuts.push_back(n);
        for (size_t k = 0; k < 400; ++k) cuts.push_back(512 + (bytes.size() - 512) * k / 400);
        size_t refused = 0;
        for (size_t n : cuts) {
            INFO("prefix of " << n << " bytes");
            const lucent::Status s = try_load(bytes, n, f.ext);
            REQUIRE(documented(s));
            refused += s != lucent::Status::ok;
        }
        // Binary formats know their size: every proper prefix is refused.
        if (!f.ascii) CHECK(refused == cuts.size());
    }
}

TEST_CASE("corrupted bytes are handled", "[robustness][extremes]") {
    std::mt19937 rng(12345);  // fixed seed: the same corruptions every run
    for (const Format& f : formats) {
        const std::vector<uint8_t> bytes = sample_bytes("corrupt", f.ext, f.ascii);
        INFO(f.ext << (f.ascii ? " ascii" : " binary"));
        for (int trial = 0; trial < 150; ++trial) {
            std::vector<uint8_t> copy = bytes;
            const int flips = 1 + int(rng() % 8);
            // Corrupt mostly the header region, where counts and offsets live.
            for (int k = 0; k < flips; ++k) {
                const size_t at = (rng() % 2) ? rng() % std::min<size_t>(copy.size(), 256) : rng() % copy.size();
                copy[at] = uint8_t(rng());
            }
            INFO("trial " << trial);
            REQUIRE(documented(try_load(copy, copy.size(), f.ext)));
        }
    }
}

namespace {

// A minimal glTF with one triangle and `nodes` as given.
std::string gltf_with_nodes(const std::string& nodes, const std::string& extras = "null") {
    // Three float32 positions (0,0,0) (1,0,0) (0,1,0), base64-encoded.
    return R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,)"
           R"(AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],)"
           R"("bufferViews":[{"buffer":0,"byteLength":36}],)"
           R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],)"
           R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"extras":)" + extras + R"(,"nodes":)" + nodes + "}";
}

lucent::Status load_json(const std::string& json, lucent::Scene* out = nullptr) {
    try {
        lucent::Scene s = lucent::load_scene_from_memory(reinterpret_cast<const uint8_t*>(json.data()), json.size(), "gltf");
        if (out) *out = std::move(s);
        return lucent::Status::ok;
    } catch (const lucent::Error& e) {
        return e.status();
    }
}

}  // namespace

TEST_CASE("deep node hierarchies are walked without recursion", "[robustness]") {
    // 20000 nodes in one chain: recursion would need far more stack than 8 MiB allows in debug builds.
    std::string nodes = "[";
    const int depth = 20000;
    for (int i = 0; i < depth; ++i) {
        if (i) nodes += ",";
        nodes += i + 1 < depth ? "{\"children\":[" + std::to_string(i + 1) + "]}" : "{\"mesh\":0}";
    }
    nodes += "]";
    lucent::Scene scene;
    REQUIRE(load_json(gltf_with_nodes(nodes), &scene) == lucent::Status::ok);
    REQUIRE(scene.instances.size() == 1);
    CHECK(scene.instances[0].node == depth - 1);
}

TEST_CASE("node graphs that are not trees are refused", "[robustness]") {
    CHECK(load_json(gltf_with_nodes(R"([{"children":[1],"mesh":0},{"children":[0]}])")) == lucent::Status::invalid_input);
    CHECK(load_json(gltf_with_nodes(R"([{"children":[1,1]},{"mesh":0}])")) == lucent::Status::invalid_input);
    CHECK(load_json(gltf_with_nodes(R"([{"children":[2]},{"children":[2]},{"mesh":0}])")) == lucent::Status::invalid_input);
    CHECK(load_json(gltf_with_nodes(R"([{"children":[5]}])")) == lucent::Status::invalid_input);
    CHECK(load_json(gltf_with_nodes(R"([{"mesh":0},{"mesh":0}])")) == lucent::Status::ok);
}

TEST_CASE("JSON nested deeper than the limit is refused before tinygltf sees it", "[robustness]") {
    const int depth = 50000;
    const std::string deep = std::string(depth, '[') + std::string(depth, ']');
    CHECK(load_json(gltf_with_nodes(R"([{"mesh":0}])", deep)) == lucent::Status::invalid_input);
    const std::string shallow = std::string(20, '[') + std::string(20, ']');
    CHECK(load_json(gltf_with_nodes(R"([{"mesh":0}])", shallow)) == lucent::Status::ok);
}
