// The same sample loaded from every format gives the same triangles.
//
// Each sample (cube-cavity, torus, bottle) is written by write_scene() to
// .glb, .gltf (+.bin), .obj, .off, .ply (binary and ASCII) and .stl (binary
// and ASCII), and read back by load_scene(). The test-local writers below add
// the glTF variants lucent's writer does not produce: a .gltf with its buffer
// in a data: URI, KHR_draco_mesh_compression (Draco, lossless and 16-bit
// quantized; indexed as the extension specifies, and non-indexed) and
// KHR_mesh_quantization (int16 positions dequantized by the node's
// translation and scale). Further cases: one mesh instanced by two nodes,
// parent * child node composition, the check report of the torus in every
// exact format, and double precision in the text formats.
//
// Canonical comparison: every triangle of every primitive as a triple of world
// positions (each mesh placed by its first instance, through transform_point),
// converted to float (glTF stores float32, and so does what lucent writes),
// rotated to the smallest of its three cyclic rotations (the winding is kept),
// and the list of triangles sorted. For the exact formats these multisets are
// bitwise equal to the .glb's, which is bitwise equal to the sample's own. STL
// has no shared vertices, but its triangles are the same.
//
// Tolerances (stated where they are used):
//   exact formats           bitwise (float32), no tolerance
//   Draco, no quantization  bitwise (Draco stores the float32 values as is)
//   Draco, 16-bit           0.51 quantization steps + 8 float32 ulps of the
//                           largest coordinate, per coordinate (see below)
//   KHR_mesh_quantization   half a quantization step (+1e-12 relative slack
//                           for the double arithmetic), per coordinate
//   volumes                 1e-9 relative between exact formats
#include <catch2/catch.hpp>

#include "lucent/baker/check.hpp"
#include "lucent/baker/error.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/samples.hpp"
#include "lucent/baker/scene.hpp"
#include "lucent/baker/write.hpp"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace {

namespace fs = std::filesystem;
using lucent::Instance;
using lucent::Mat4;
using lucent::Mesh;
using lucent::Primitive;
using lucent::Scene;
using lucent::Vec3;

const std::vector<std::string> kSamples = {"cube-cavity", "torus", "bottle"};

// A fresh, empty folder for one test under the build tree's scratch folder.
std::string work_dir(const std::string& name) {
    const fs::path dir = fs::path(LUCENT_TEST_WORK_DIR) / "formats" / name;
    std::error_code ec;
    fs::remove_all(dir, ec);
    fs::create_directories(dir);
    return dir.string();
}

std::string read_text(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// ---- Canonical triangles ----------------------------------------------------

using FVec = std::array<float, 3>;
using Tri = std::array<FVec, 3>;

uint32_t bits(float f) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
}

// Lexicographic by value; bit patterns break ties (-0.0 against +0.0) so the
// order is total and deterministic.
bool vec_less(const FVec& a, const FVec& b) {
    for (size_t i = 0; i < 3; ++i) {
        if (a[i] < b[i]) return true;
        if (b[i] < a[i]) return false;
        if (bits(a[i]) != bits(b[i])) return bits(a[i]) < bits(b[i]);
    }
    return false;
}

bool tri_less(const Tri& a, const Tri& b) {
    for (size_t v = 0; v < 3; ++v) {
        if (vec_less(a[v], b[v])) return true;
        if (vec_less(b[v], a[v])) return false;
    }
    return false;
}

bool tri_bits_equal(const Tri& a, const Tri& b) {
    for (size_t v = 0; v < 3; ++v)
        for (size_t c = 0; c < 3; ++c)
            if (bits(a[v][c]) != bits(b[v][c])) return false;
    return true;
}

Tri rotated(const Tri& t, size_t r) { return {t[r % 3], t[(r + 1) % 3], t[(r + 2) % 3]}; }

// The smallest of the three cyclic rotations: the lexicographically smallest
// vertex first (the whole rotation decides ties), winding kept.
Tri canonical(const Tri& t) {
    Tri best = t;
    for (size_t r = 1; r < 3; ++r) {
        const Tri c = rotated(t, r);
        if (tri_less(c, best)) best = c;
    }
    return best;
}

FVec to_float(const Vec3& p) { return {float(p[0]), float(p[1]), float(p[2])}; }

// The scene with every position rounded to float32, as a .glb stores it.
Scene float_rounded(Scene scene) {
    for (Mesh& mesh : scene.meshes)
        for (Primitive& prim : mesh.primitives)
            for (Vec3& p : prim.positions)
                for (double& c : p) c = double(float(c));
    return scene;
}

const Instance* first_instance(const Scene& scene, size_t mesh) {
    for (const Instance& inst : scene.instances)
        if (inst.mesh == int(mesh)) return &inst;
    return nullptr;
}

// World-space triangles of one primitive (positions: transform_point, then float).
std::vector<Tri> primitive_triangles(const Primitive& prim, const Mat4& world) {
    std::vector<Tri> out;
    out.reserve(prim.triangle_count());
    for (size_t t = 0; t < prim.triangle_count(); ++t) {
        Tri tri;
        for (size_t k = 0; k < 3; ++k)
            tri[k] = to_float(lucent::transform_point(world, prim.positions[prim.indices[3 * t + k]]));
        out.push_back(tri);
    }
    return out;
}

// Every triangle of every mesh, each mesh placed by its first instance, in
// file order (not canonical).
std::vector<Tri> scene_triangles(const Scene& scene) {
    std::vector<Tri> out;
    for (size_t m = 0; m < scene.meshes.size(); ++m) {
        const Instance* inst = first_instance(scene, m);
        const Mat4 world = inst ? inst->world : lucent::identity_matrix();
        for (const Primitive& prim : scene.meshes[m].primitives) {
            const std::vector<Tri> t = primitive_triangles(prim, world);
            out.insert(out.end(), t.begin(), t.end());
        }
    }
    return out;
}

std::vector<Tri> canonical_set(std::vector<Tri> tris) {
    for (Tri& t : tris) t = canonical(t);
    std::sort(tris.begin(), tris.end(), tri_less);
    return tris;
}

std::vector<Tri> canonical_triangles(const Scene& scene) { return canonical_set(scene_triangles(scene)); }

std::string describe(const Tri& t) {
    std::ostringstream s;
    s.precision(9);
    for (size_t v = 0; v < 3; ++v) s << (v ? " " : "") << "(" << t[v][0] << ", " << t[v][1] << ", " << t[v][2] << ")";
    return s.str();
}

// Empty when the sorted canonical lists are bitwise equal; otherwise how they differ.
std::string multiset_difference(const std::vector<Tri>& expected, const std::vector<Tri>& actual) {
    if (expected.size() == actual.size()) {
        bool same = true;
        for (size_t i = 0; i < expected.size() && same; ++i) same = tri_bits_equal(expected[i], actual[i]);
        if (same) return "";
    }
    std::vector<Tri> missing, extra;
    std::set_difference(expected.begin(), expected.end(), actual.begin(), actual.end(), std::back_inserter(missing), tri_less);
    std::set_difference(actual.begin(), actual.end(), expected.begin(), expected.end(), std::back_inserter(extra), tri_less);
    std::ostringstream s;
    s << expected.size() << " triangles expected, " << actual.size() << " loaded; " << missing.size()
      << " expected triangle(s) missing, " << extra.size() << " unexpected";
    if (!missing.empty()) s << "; first missing: " << describe(missing.front());
    if (!extra.empty()) s << "; first unexpected: " << describe(extra.front());
    if (missing.empty() && extra.empty()) s << " (values equal, bit patterns differ)";
    return s.str();
}

// ---- Tolerant matching (Draco with quantization) ------------------------------

struct MatchResult {
    size_t unmatched = 0;
    double max_error = 0.0;   // largest coordinate difference over matched pairs
    std::string first_unmatched;
};

double tri_distance(const Tri& a, const Tri& b) {
    double d = 0.0;
    for (size_t v = 0; v < 3; ++v)
        for (size_t c = 0; c < 3; ++c) d = std::max(d, std::fabs(double(a[v][c]) - double(b[v][c])));
    return d;
}

// Matches every actual triangle to a distinct expected triangle whose vertices
// lie within tol per coordinate under one of its three cyclic rotations (the
// winding must be kept). Candidates are found through a hash grid of the
// triangles' centroids with cells of 4 tol: a centroid moves by at most tol,
// so the true partner is in the same or a neighbouring cell. Among the
// candidates the closest unused one is taken.
MatchResult match_with_tolerance(const std::vector<Tri>& expected, const std::vector<Tri>& actual, double tol) {
    const double cell = 4.0 * tol;
    using Key = std::array<int64_t, 3>;
    struct KeyHash {
        size_t operator()(const Key& k) const {
            return std::hash<int64_t>()(k[0] * 73856093LL ^ k[1] * 19349663LL ^ k[2] * 83492791LL);
        }
    };
    auto centroid = [](const Tri& t) {
        std::array<double, 3> c{};
        for (size_t v = 0; v < 3; ++v)
            for (size_t i = 0; i < 3; ++i) c[i] += double(t[v][i]) / 3.0;
        return c;
    };
    auto key_of = [&](const std::array<double, 3>& c) {
        return Key{int64_t(std::floor(c[0] / cell)), int64_t(std::floor(c[1] / cell)), int64_t(std::floor(c[2] / cell))};
    };
    std::unordered_map<Key, std::vector<size_t>, KeyHash> grid;
    for (size_t i = 0; i < expected.size(); ++i) grid[key_of(centroid(expected[i]))].push_back(i);
    std::vector<char> used(expected.size(), 0);
    MatchResult r;
    for (const Tri& a : actual) {
        const Key k = key_of(centroid(a));
        size_t best = expected.size();
        double best_d = std::numeric_limits<double>::infinity();
        for (int64_t dx = -1; dx <= 1; ++dx)
            for (int64_t dy = -1; dy <= 1; ++dy)
                for (int64_t dz = -1; dz <= 1; ++dz) {
                    auto it = grid.find(Key{k[0] + dx, k[1] + dy, k[2] + dz});
                    if (it == grid.end()) continue;
                    for (size_t e : it->second) {
                        if (used[e]) continue;
                        for (size_t rot = 0; rot < 3; ++rot) {
                            const double d = tri_distance(rotated(expected[e], rot), a);
                            if (d <= tol && d < best_d) { best_d = d; best = e; }
                        }
                    }
                }
        if (best == expected.size()) {
            if (r.unmatched++ == 0) r.first_unmatched = describe(a);
            continue;
        }
        used[best] = 1;
        r.max_error = std::max(r.max_error, best_d);
    }
    return r;
}

// ---- Writing every format ----------------------------------------------------

struct Written {
    std::string label;
    std::string path;
};

bool load_glb_with_tinygltf(const std::string& path, tinygltf::Model& model) {
    tinygltf::TinyGLTF loader;
    std::string err, warn;
    const bool ok = loader.LoadBinaryFromFile(&model, &err, &warn, path);
    INFO("tinygltf: " << err << warn);
    CHECK(ok);
    return ok;
}

bool write_with_tinygltf(const tinygltf::Model& model, const std::string& path, bool binary, bool embed_buffers) {
    tinygltf::TinyGLTF writer;
    return writer.WriteGltfSceneToFile(&model, path, /*embedImages=*/true, /*embedBuffers=*/embed_buffers,
                                       /*prettyPrint=*/!binary, /*writeBinary=*/binary);
}

// The .gltf variant with the buffer embedded as a base64 data: URI, made from
// the .glb lucent wrote (same accessors, same bytes).
std::string write_data_uri_gltf(const std::string& glb, const std::string& out) {
    tinygltf::Model model;
    if (!load_glb_with_tinygltf(glb, model)) return "";
    for (tinygltf::Buffer& b : model.buffers) b.uri.clear();
    REQUIRE(write_with_tinygltf(model, out, /*binary=*/false, /*embed_buffers=*/true));
    return out;
}

// Every format lucent writes, plus the data: URI .gltf.
std::vector<Written> write_all_formats(const Scene& scene, const std::string& dir, const std::string& stem) {
    std::vector<Written> out;
    lucent::WriteOptions ascii;
    ascii.ascii = true;
    const std::string base = dir + "/" + stem;
    lucent::write_scene(scene, base + ".glb");
    out.push_back({"glb", base + ".glb"});
    lucent::write_scene(scene, base + ".gltf");
    out.push_back({"gltf", base + ".gltf"});
    write_data_uri_gltf(base + ".glb", base + "-datauri.gltf");
    out.push_back({"gltf (data: URI)", base + "-datauri.gltf"});
    lucent::write_scene(scene, base + ".obj");
    out.push_back({"obj", base + ".obj"});
    lucent::write_scene(scene, base + ".off");
    out.push_back({"off", base + ".off"});
    lucent::write_scene(scene, base + ".ply");
    out.push_back({"ply (binary)", base + ".ply"});
    lucent::write_scene(scene, base + "-ascii.ply", ascii);
    out.push_back({"ply (ascii)", base + "-ascii.ply"});
    lucent::write_scene(scene, base + ".stl");
    out.push_back({"stl (binary)", base + ".stl"});
    lucent::write_scene(scene, base + "-ascii.stl", ascii);
    out.push_back({"stl (ascii)", base + "-ascii.stl"});
    return out;
}

Scene load_or_fail(const std::string& path) {
    try {
        return lucent::load_scene(path);
    } catch (const lucent::Error& e) {
        FAIL("load_scene('" << path << "') threw: " << e.what());
    }
    return Scene{};
}

// ---- Draco --------------------------------------------------------------------

struct DracoBlob {
    std::vector<unsigned char> bytes;
    int position_unique_id = -1;
    size_t points = 0;  // after decoding (Draco may split or merge points)
    size_t faces = 0;
};

// Encodes one primitive's positions (as float32) and triangles with Draco.
// quantization_bits <= 0: no quantization (Draco keeps the float32 values).
DracoBlob encode_draco(const Primitive& prim, int quantization_bits) {
    draco::Mesh mesh;
    const size_t n = prim.positions.size();
    mesh.set_num_points(uint32_t(n));
    draco::GeometryAttribute ga;
    ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
    const int att_id = mesh.AddAttribute(ga, /*identity_mapping=*/true, uint32_t(n));
    draco::PointAttribute* att = mesh.attribute(att_id);
    for (size_t i = 0; i < n; ++i) {
        const FVec f = to_float(prim.positions[i]);
        att->SetAttributeValue(draco::AttributeValueIndex(uint32_t(i)), f.data());
    }
    for (size_t t = 0; t < prim.triangle_count(); ++t)
        mesh.AddFace({draco::PointIndex(prim.indices[3 * t]), draco::PointIndex(prim.indices[3 * t + 1]),
                      draco::PointIndex(prim.indices[3 * t + 2])});
    draco::Encoder encoder;
    if (quantization_bits > 0) encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, quantization_bits);
    draco::EncoderBuffer buffer;
    const draco::Status status = encoder.EncodeMeshToBuffer(mesh, &buffer);
    INFO("Draco encoder: " << status.error_msg_string());
    REQUIRE(status.ok());
    DracoBlob blob;
    blob.bytes.assign(buffer.data(), buffer.data() + buffer.size());
    blob.position_unique_id = int(att->unique_id());
    // Decode once here for the accessor counts the extension wants.
    draco::DecoderBuffer in;
    in.Init(reinterpret_cast<const char*>(blob.bytes.data()), blob.bytes.size());
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&in);
    REQUIRE(decoded.ok());
    blob.points = decoded.value()->num_points();
    blob.faces = decoded.value()->num_faces();
    return blob;
}

void pad4(std::vector<unsigned char>& buf) {
    while (buf.size() % 4) buf.push_back(0);
}

// The sample as glTF with every primitive Draco-compressed (positions only).
// Materials, nodes and scenes come from the .glb lucent wrote of the same
// scene, so only the geometry encoding differs.
//
// with_indices: the primitive has an "indices" accessor (without bufferView),
// as KHR_draco_mesh_compression specifies for indexed geometry and as every
// Draco encoder (gltf-pipeline, Blender, glTF-Transform) writes it. Without
// it, the primitive is the test-local non-indexed form; the Draco stream
// still carries the faces, which a loader must take from the decoded mesh.
// A model with lucent's .glb's materials and extensions, for a variant that
// re-encodes its geometry; `extension` becomes used and required.
tinygltf::Model variant_of(const std::string& lucent_glb, const char* extension, tinygltf::Model& src) {
    REQUIRE(load_glb_with_tinygltf(lucent_glb, src));
    tinygltf::Model model;
    model.asset.version = "2.0";
    model.asset.generator = std::string("lucent test_formats (") + extension + ")";
    model.materials = src.materials;
    model.extensionsUsed = src.extensionsUsed;
    model.extensionsUsed.push_back(extension);
    model.extensionsRequired.push_back(extension);
    return model;
}

void write_draco_gltf(const Scene& scene, const std::string& lucent_glb, const std::string& out, int quantization_bits,
                      bool with_indices) {
    tinygltf::Model src;
    tinygltf::Model model = variant_of(lucent_glb, "KHR_draco_mesh_compression", src);
    model.nodes = src.nodes;
    model.scenes = src.scenes;
    model.defaultScene = src.defaultScene;
    std::vector<unsigned char> buf;
    for (const Mesh& mesh : scene.meshes) {
        tinygltf::Mesh gm;
        gm.name = mesh.name;
        for (const Primitive& prim : mesh.primitives) {
            const DracoBlob blob = encode_draco(prim, quantization_bits);
            tinygltf::BufferView view;
            view.buffer = 0;
            view.byteOffset = buf.size();
            view.byteLength = blob.bytes.size();
            buf.insert(buf.end(), blob.bytes.begin(), blob.bytes.end());
            pad4(buf);
            model.bufferViews.push_back(view);
            const int view_index = int(model.bufferViews.size() - 1);

            tinygltf::Accessor pos;  // no bufferView: the data is in the Draco stream
            pos.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
            pos.type = TINYGLTF_TYPE_VEC3;
            pos.count = blob.points;
            pos.minValues = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                             std::numeric_limits<double>::infinity()};
            pos.maxValues = {-pos.minValues[0], -pos.minValues[1], -pos.minValues[2]};
            for (const Vec3& p : prim.positions)
                for (size_t c = 0; c < 3; ++c) {
                    pos.minValues[c] = std::min(pos.minValues[c], double(float(p[c])));
                    pos.maxValues[c] = std::max(pos.maxValues[c], double(float(p[c])));
                }
            model.accessors.push_back(pos);
            tinygltf::Primitive gp;
            gp.mode = TINYGLTF_MODE_TRIANGLES;
            gp.material = prim.material;
            gp.attributes["POSITION"] = int(model.accessors.size() - 1);
            if (with_indices) {
                tinygltf::Accessor idx;  // no bufferView either
                idx.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
                idx.type = TINYGLTF_TYPE_SCALAR;
                idx.count = 3 * blob.faces;
                model.accessors.push_back(idx);
                gp.indices = int(model.accessors.size() - 1);
            }
            tinygltf::Value::Object attributes;
            attributes["POSITION"] = tinygltf::Value(blob.position_unique_id);
            tinygltf::Value::Object ext;
            ext["bufferView"] = tinygltf::Value(view_index);
            ext["attributes"] = tinygltf::Value(attributes);
            gp.extensions["KHR_draco_mesh_compression"] = tinygltf::Value(ext);
            gm.primitives.push_back(gp);
        }
        model.meshes.push_back(gm);
    }
    tinygltf::Buffer buffer;
    buffer.data = std::move(buf);
    const bool binary = out.size() > 4 && out.compare(out.size() - 4, 4, ".glb") == 0;
    if (!binary) buffer.uri = fs::path(out).stem().string() + ".bin";
    model.buffers.push_back(std::move(buffer));
    REQUIRE(write_with_tinygltf(model, out, binary, /*embed_buffers=*/binary));
}

// ---- KHR_mesh_quantization ------------------------------------------------------

// Per mesh: the dequantizing transform (world = centre + step * q).
struct Quantization {
    std::array<double, 3> centre{};
    std::array<double, 3> step{};
};

// The sample with every mesh's positions stored as non-normalized SHORT VEC3
// (16 bits, padded to an 8-byte stride as the extension requires), and the
// node of the mesh given translation = centre and scale = step, so that the
// node's transform dequantizes. Indices are UNSIGNED_INT. The steps are
// returned per mesh.
std::vector<Quantization> write_quantized_gltf(const Scene& scene, const std::string& lucent_glb, const std::string& out) {
    tinygltf::Model src;
    tinygltf::Model model = variant_of(lucent_glb, "KHR_mesh_quantization", src);
    std::vector<unsigned char> buf;
    std::vector<Quantization> quant;
    tinygltf::Scene gscene;
    for (size_t m = 0; m < scene.meshes.size(); ++m) {
        const Mesh& mesh = scene.meshes[m];
        // Bounds of the float32 positions over all primitives of the mesh.
        std::array<double, 3> lo{}, hi{};
        lo.fill(std::numeric_limits<double>::infinity());
        hi.fill(-std::numeric_limits<double>::infinity());
        for (const Primitive& prim : mesh.primitives)
            for (const Vec3& p : prim.positions)
                for (size_t c = 0; c < 3; ++c) {
                    lo[c] = std::min(lo[c], double(float(p[c])));
                    hi[c] = std::max(hi[c], double(float(p[c])));
                }
        Quantization q;
        for (size_t c = 0; c < 3; ++c) {
            q.centre[c] = 0.5 * (lo[c] + hi[c]);
            const double half = 0.5 * (hi[c] - lo[c]);
            q.step[c] = half > 0 ? half / 32767.0 : 1.0;
        }
        quant.push_back(q);
        tinygltf::Mesh gm;
        gm.name = mesh.name;
        for (const Primitive& prim : mesh.primitives) {
            // Positions: int16 x, y, z and one int16 of padding.
            size_t start = buf.size();
            std::vector<double> qlo(3, 32767.0), qhi(3, -32767.0);
            for (const Vec3& p : prim.positions) {
                for (size_t c = 0; c < 3; ++c) {
                    const double v = std::nearbyint((double(float(p[c])) - q.centre[c]) / q.step[c]);
                    const int16_t s = int16_t(std::max(-32767.0, std::min(32767.0, v)));
                    qlo[c] = std::min(qlo[c], double(s));
                    qhi[c] = std::max(qhi[c], double(s));
                    const auto* b = reinterpret_cast<const unsigned char*>(&s);
                    buf.insert(buf.end(), b, b + 2);
                }
                buf.push_back(0);
                buf.push_back(0);
            }
            tinygltf::BufferView pv;
            pv.buffer = 0;
            pv.byteOffset = start;
            pv.byteLength = buf.size() - start;
            pv.byteStride = 8;
            pv.target = TINYGLTF_TARGET_ARRAY_BUFFER;
            model.bufferViews.push_back(pv);
            tinygltf::Accessor pos;
            pos.bufferView = int(model.bufferViews.size() - 1);
            pos.componentType = TINYGLTF_COMPONENT_TYPE_SHORT;
            pos.normalized = false;
            pos.type = TINYGLTF_TYPE_VEC3;
            pos.count = prim.positions.size();
            pos.minValues = qlo;
            pos.maxValues = qhi;
            model.accessors.push_back(pos);
            const int pos_index = int(model.accessors.size() - 1);
            start = buf.size();
            for (uint32_t i : prim.indices) {
                const auto* b = reinterpret_cast<const unsigned char*>(&i);
                buf.insert(buf.end(), b, b + 4);
            }
            tinygltf::BufferView iv;
            iv.buffer = 0;
            iv.byteOffset = start;
            iv.byteLength = buf.size() - start;
            iv.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
            model.bufferViews.push_back(iv);
            tinygltf::Accessor idx;
            idx.bufferView = int(model.bufferViews.size() - 1);
            idx.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
            idx.type = TINYGLTF_TYPE_SCALAR;
            idx.count = prim.indices.size();
            model.accessors.push_back(idx);
            tinygltf::Primitive gp;
            gp.mode = TINYGLTF_MODE_TRIANGLES;
            gp.material = prim.material;
            gp.attributes["POSITION"] = pos_index;
            gp.indices = int(model.accessors.size() - 1);
            gm.primitives.push_back(gp);
        }
        model.meshes.push_back(gm);
        tinygltf::Node node;
        node.name = mesh.name + "-dequantize";
        node.mesh = int(m);
        node.translation = {q.centre[0], q.centre[1], q.centre[2]};
        node.scale = {q.step[0], q.step[1], q.step[2]};
        model.nodes.push_back(node);
        gscene.nodes.push_back(int(model.nodes.size() - 1));
    }
    model.scenes.push_back(gscene);
    model.defaultScene = 0;
    tinygltf::Buffer buffer;
    buffer.data = std::move(buf);
    const bool binary = out.size() > 4 && out.compare(out.size() - 4, 4, ".glb") == 0;
    if (!binary) buffer.uri = fs::path(out).stem().string() + ".bin";
    model.buffers.push_back(std::move(buffer));
    REQUIRE(write_with_tinygltf(model, out, binary, /*embed_buffers=*/binary));
    return quant;
}

// ---- Matrices (test-local, independent of lucent's) ----------------------------

Mat4 mat_mul(const Mat4& a, const Mat4& b) {
    Mat4 r{};
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            double s = 0;
            for (int k = 0; k < 4; ++k) s += a[size_t(k * 4 + i)] * b[size_t(j * 4 + k)];
            r[size_t(j * 4 + i)] = s;
        }
    return r;
}

// T * R * S from glTF's translation, rotation (x, y, z, w) and scale.
Mat4 trs(const std::array<double, 3>& t, const std::array<double, 4>& q, const std::array<double, 3>& s) {
    const double x = q[0], y = q[1], z = q[2], w = q[3];
    // Rotation matrix rows (r[row][col]) of the unit quaternion.
    const double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
                            {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
                            {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}};
    Mat4 m{};
    for (size_t col = 0; col < 3; ++col)
        for (size_t row = 0; row < 3; ++row) m[col * 4 + row] = r[row][col] * s[col];
    m[12] = t[0];
    m[13] = t[1];
    m[14] = t[2];
    m[15] = 1;
    return m;
}

// Applies scale, then the quaternion's rotation (v' = v + 2w(u x v) + 2 u x (u x v)),
// then translation: the TRS of a node acting on a point, without matrices.
Vec3 apply_trs(const std::array<double, 3>& t, const std::array<double, 4>& q, const std::array<double, 3>& s, const Vec3& p) {
    const Vec3 v = {p[0] * s[0], p[1] * s[1], p[2] * s[2]};
    const Vec3 u = {q[0], q[1], q[2]};
    auto cross = [](const Vec3& a, const Vec3& b) {
        return Vec3{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    };
    const Vec3 uv = cross(u, v), uuv = cross(u, uv);
    return {v[0] + 2 * (q[3] * uv[0] + uuv[0]) + t[0], v[1] + 2 * (q[3] * uv[1] + uuv[1]) + t[1],
            v[2] + 2 * (q[3] * uv[2] + uuv[2]) + t[2]};
}

double max_abs_diff(const Mat4& a, const Mat4& b) {
    double d = 0;
    for (size_t i = 0; i < 16; ++i) d = std::max(d, std::fabs(a[i] - b[i]));
    return d;
}

}  // namespace

// ---------------------------------------------------------------------------------

TEST_CASE("the same sample loaded from every format gives the same triangles", "[formats]") {
    for (const std::string& name : kSamples) {
        DYNAMIC_SECTION("sample " << name) {
            const Scene sample = lucent::make_sample(name);
            const std::string dir = work_dir("every-format-" + name);
            const std::vector<Written> files = write_all_formats(sample, dir, name);
            // The sample itself, as float32: what glTF stores.
            const std::vector<Tri> reference = canonical_triangles(sample);
            REQUIRE(reference.size() == sample.triangle_count());
            const Scene glb = load_or_fail(files.front().path);
            const std::vector<Tri> glb_tris = canonical_triangles(glb);
            {
                INFO("glb against the sample (float32): " << multiset_difference(reference, glb_tris));
                CHECK(multiset_difference(reference, glb_tris).empty());
            }
            for (const Written& w : files) {
                INFO("format " << w.label << " (" << w.path << ")");
                Scene s;
                try {
                    s = lucent::load_scene(w.path);
                } catch (const lucent::Error& e) {
                    FAIL_CHECK("load_scene threw: " << e.what());
                    continue;
                }
                CHECK(s.triangle_count() == sample.triangle_count());
                const std::string diff = multiset_difference(glb_tris, canonical_triangles(s));
                INFO("against the .glb: " << diff);
                CHECK(diff.empty());
            }
        }
    }
}

TEST_CASE("glTF keeps meshes, primitives, materials and vertex lists as written", "[formats]") {
    for (const std::string& name : kSamples) {
        DYNAMIC_SECTION("sample " << name) {
            const Scene sample = lucent::make_sample(name);
            const std::string dir = work_dir("gltf-structure-" + name);
            const std::vector<Written> files = write_all_formats(sample, dir, name);
            for (const Written& w : files) {
                if (w.label.rfind("gltf", 0) != 0 && w.label != "glb") continue;
                INFO("format " << w.label);
                const Scene s = load_or_fail(w.path);
                REQUIRE(s.meshes.size() == sample.meshes.size());
                REQUIRE(s.materials.size() == sample.materials.size());
                for (size_t i = 0; i < s.materials.size(); ++i) {
                    CHECK(s.materials[i].name == sample.materials[i].name);
                    CHECK(s.materials[i].translucent() == sample.materials[i].translucent());
                }
                REQUIRE(s.instances.size() == sample.instances.size());
                for (size_t m = 0; m < s.meshes.size(); ++m) {
                    REQUIRE(s.meshes[m].primitives.size() == sample.meshes[m].primitives.size());
                    for (size_t p = 0; p < s.meshes[m].primitives.size(); ++p) {
                        INFO("mesh " << m << " primitive " << p);
                        const Primitive& a = sample.meshes[m].primitives[p];
                        const Primitive& b = s.meshes[m].primitives[p];
                        CHECK(b.material == a.material);
                        CHECK(b.indices == a.indices);
                        REQUIRE(b.positions.size() == a.positions.size());
                        size_t differing = 0;
                        for (size_t v = 0; v < a.positions.size(); ++v)
                            for (size_t c = 0; c < 3; ++c)
                                differing += bits(float(a.positions[v][c])) != bits(float(b.positions[v][c])) ||
                                             double(float(b.positions[v][c])) != b.positions[v][c];
                        CHECK(differing == 0);
                    }
                }
            }
        }
    }
}

TEST_CASE("OBJ, OFF and PLY keep the flattened vertex list and indices in file order", "[formats]") {
    for (const std::string& name : kSamples) {
        DYNAMIC_SECTION("sample " << name) {
            const Scene sample = lucent::make_sample(name);
            std::vector<Vec3> points;
            std::vector<uint32_t> indices;
            for (const Mesh& mesh : sample.meshes)
                for (const Primitive& prim : mesh.primitives) {
                    const uint32_t base = uint32_t(points.size());
                    points.insert(points.end(), prim.positions.begin(), prim.positions.end());
                    for (uint32_t i : prim.indices) indices.push_back(base + i);
                }
            const std::string dir = work_dir("vertex-lists-" + name);
            const std::vector<Written> files = write_all_formats(sample, dir, name);
            for (const Written& w : files) {
                if (w.label.rfind("obj", 0) != 0 && w.label.rfind("off", 0) != 0 && w.label.rfind("ply", 0) != 0) continue;
                INFO("format " << w.label);
                const Scene s = load_or_fail(w.path);
                REQUIRE(s.meshes.size() == 1);
                REQUIRE(s.meshes[0].primitives.size() == 1);
                REQUIRE(s.instances.size() == 1);
                CHECK(s.instances[0].world == lucent::identity_matrix());
                const Primitive& p = s.meshes[0].primitives[0];
                CHECK(p.material == -1);
                CHECK(p.indices == indices);
                REQUIRE(p.positions.size() == points.size());
                size_t differing = 0;
                for (size_t v = 0; v < points.size(); ++v)
                    for (size_t c = 0; c < 3; ++c) differing += bits(float(points[v][c])) != bits(float(p.positions[v][c]));
                CHECK(differing == 0);
            }
        }
    }
}

TEST_CASE("a .gltf with its buffer in a data: URI gives bitwise-equal triangles", "[formats]") {
    for (const std::string& name : kSamples) {
        DYNAMIC_SECTION("sample " << name) {
            const Scene sample = lucent::make_sample(name);
            const std::string dir = work_dir("data-uri-" + name);
            lucent::write_scene(sample, dir + "/" + name + ".glb");
            const std::string path = write_data_uri_gltf(dir + "/" + name + ".glb", dir + "/embedded.gltf");
            REQUIRE(!path.empty());
            const std::string text = read_text(path);
            REQUIRE(text.find("\"uri\": \"data:application/octet-stream;base64,") != std::string::npos);
            // No external file beside it.
            size_t files_in_dir = 0;
            for (const auto& e : fs::directory_iterator(dir)) files_in_dir += e.is_regular_file();
            CHECK(files_in_dir == 2);  // the .glb and the .gltf
            const std::vector<Tri> expected = canonical_triangles(lucent::load_scene(dir + "/" + name + ".glb"));
            const Scene from_file = load_or_fail(path);
            CHECK(multiset_difference(expected, canonical_triangles(from_file)).empty());
            // From memory with no folder at all: a data: URI needs none.
            const Scene from_memory = lucent::load_scene_from_memory(reinterpret_cast<const uint8_t*>(text.data()),
                                                                     text.size(), "gltf", "");
            CHECK(multiset_difference(expected, canonical_triangles(from_memory)).empty());
        }
    }
}

namespace {

// Every sample, Draco-compressed with the given POSITION quantization, in the
// indexed (specified) and non-indexed forms, as .glb and .gltf: one Catch2
// section each, so that one failing variant does not hide the others.
template <typename Check>
void for_each_draco_variant(const std::string& tag, int quantization_bits, Check check) {
    for (const std::string& name : kSamples)
        for (const bool with_indices : {true, false})
            for (const char* ext : {".glb", ".gltf"})
                DYNAMIC_SECTION("sample " << name << ", " << (with_indices ? "indexed" : "non-indexed") << ", " << ext) {
                    const Scene sample = lucent::make_sample(name);
                    const std::string dir = work_dir(tag + "-" + name);
                    const std::string glb = dir + "/" + name + ".glb";
                    lucent::write_scene(sample, glb);
                    const std::string path = dir + "/draco-" + (with_indices ? "indexed" : "nonindexed") + ext;
                    write_draco_gltf(sample, glb, path, quantization_bits, with_indices);
                    const Scene s = load_or_fail(path);
                    REQUIRE(s.meshes.size() == sample.meshes.size());
                    CHECK(s.triangle_count() == sample.triangle_count());
                    for (size_t m = 0; m < s.meshes.size(); ++m) {
                        REQUIRE(first_instance(s, m));
                        REQUIRE(s.meshes[m].primitives.size() == sample.meshes[m].primitives.size());
                        for (size_t p = 0; p < s.meshes[m].primitives.size(); ++p) {
                            INFO("mesh " << m << " primitive " << p);
                            const Primitive& a = sample.meshes[m].primitives[p];
                            const Primitive& b = s.meshes[m].primitives[p];
                            CHECK(b.material == a.material);
                            REQUIRE(b.triangle_count() == a.triangle_count());
                            check(a, b, first_instance(s, m)->world);
                        }
                    }
                }
}

}  // namespace

TEST_CASE("KHR_draco_mesh_compression without quantization gives bitwise-equal triangles", "[formats]") {
    // Without quantization Draco stores the float32 values as they are; only
    // the order of vertices and triangles (and the first corner of a
    // triangle) may change, which the canonical multiset ignores.
    for_each_draco_variant("draco-lossless", /*quantization_bits=*/0, [](const Primitive& a, const Primitive& b, const Mat4& world) {
        const std::vector<Tri> want = canonical_set(primitive_triangles(a, lucent::identity_matrix()));
        const std::vector<Tri> got = canonical_set(primitive_triangles(b, world));
        const std::string diff = multiset_difference(want, got);
        INFO(diff);
        CHECK(diff.empty());
    });
}

TEST_CASE("KHR_draco_mesh_compression with 16-bit positions matches within the quantization", "[formats]") {
    // Draco quantizes all three coordinates of an attribute in one cube whose
    // side is the largest extent of the positions: step = extent / (2^16 - 1).
    // Rounding to the nearest grid point errs by at most step / 2; Draco does
    // the quantization and dequantization in float32, which adds at most
    // 2^16 * 2^-24 = 1/256 of a step to the rounding (hence 0.51 steps) and a
    // few float32 ulps of the coordinate (8 ulps of the largest coordinate).
    // Triangles are matched one to one (winding kept) within that tolerance.
    constexpr int bits16 = 16;
    for_each_draco_variant("draco-16bit", bits16, [](const Primitive& a, const Primitive& b, const Mat4& world) {
        double extent = 0.0, largest = 0.0;
        for (size_t c = 0; c < 3; ++c) {
            double lo = INFINITY, hi = -INFINITY;
            for (const Vec3& v : a.positions) {
                lo = std::min(lo, double(float(v[c])));
                hi = std::max(hi, double(float(v[c])));
            }
            extent = std::max(extent, hi - lo);
            largest = std::max({largest, std::fabs(lo), std::fabs(hi)});
        }
        const double step = extent / double((1u << bits16) - 1);
        const double tol = 0.51 * step + 8.0 * double(FLT_EPSILON) * largest;
        INFO("step " << step << ", tolerance " << tol);
        const std::vector<Tri> want = primitive_triangles(a, lucent::identity_matrix());
        const std::vector<Tri> got = primitive_triangles(b, world);
        const MatchResult r = match_with_tolerance(want, got, tol);
        INFO("largest matched error " << r.max_error << "; first unmatched " << r.first_unmatched);
        CHECK(r.unmatched == 0);
        CHECK(r.max_error <= tol);
        // Quantized, not lossless: some coordinate moved (else the tolerance
        // would not be exercised at all).
        CHECK(r.max_error > 0.0);
    });
}

TEST_CASE("KHR_mesh_quantization positions dequantized by the node match within half a step", "[formats]") {
    // Positions are int16 q = round((p - centre) / step) per axis with
    // step = half extent / 32767; the node's translation (centre) and scale
    // (step) map q back, so |world - p| <= step / 2 per axis. The slack of
    // 1e-12 times the coordinate covers the double arithmetic of T * S * q.
    // Quantization keeps vertex and triangle order, so triangles are compared
    // one by one in file order (stronger than the multiset).
    for (const std::string& name : kSamples) {
        DYNAMIC_SECTION("sample " << name) {
            const Scene sample = lucent::make_sample(name);
            const std::string dir = work_dir("quantized-" + name);
            const std::string glb = dir + "/" + name + ".glb";
            lucent::write_scene(sample, glb);
            for (const char* ext : {".glb", ".gltf"}) {
                const std::string path = dir + "/quantized" + ext;
                const std::vector<Quantization> quant = write_quantized_gltf(sample, glb, path);
                INFO("quantized " << ext);
                const Scene s = load_or_fail(path);
                REQUIRE(s.meshes.size() == sample.meshes.size());
                REQUIRE(s.instances.size() == sample.meshes.size());
                for (size_t m = 0; m < s.meshes.size(); ++m) {
                    const Instance* inst = first_instance(s, m);
                    REQUIRE(inst);
                    // The loaded node transform is exactly translation * scale.
                    for (size_t c = 0; c < 3; ++c) {
                        CHECK(inst->world[c * 5] == quant[m].step[c]);
                        CHECK(inst->world[12 + c] == quant[m].centre[c]);
                    }
                    REQUIRE(s.meshes[m].primitives.size() == sample.meshes[m].primitives.size());
                    for (size_t p = 0; p < s.meshes[m].primitives.size(); ++p) {
                        INFO("mesh " << m << " primitive " << p);
                        const Primitive& a = sample.meshes[m].primitives[p];
                        const Primitive& b = s.meshes[m].primitives[p];
                        REQUIRE(b.triangle_count() == a.triangle_count());
                        REQUIRE(b.positions.size() == a.positions.size());
                        CHECK(b.indices == a.indices);
                        CHECK(b.material == a.material);
                        // Loaded positions are the raw int16 values (mesh space).
                        size_t non_integer = 0;
                        for (const Vec3& v : b.positions)
                            for (double c : v) non_integer += c != std::nearbyint(c) || std::fabs(c) > 32767;
                        CHECK(non_integer == 0);
                        double worst = 0.0;  // in steps
                        size_t outside = 0;
                        for (size_t v = 0; v < a.positions.size(); ++v) {
                            const Vec3 w = lucent::transform_point(inst->world, b.positions[v]);
                            for (size_t c = 0; c < 3; ++c) {
                                const double orig = double(float(a.positions[v][c]));
                                const double err = std::fabs(w[c] - orig);
                                const double tol = 0.5 * quant[m].step[c] + 1e-12 * std::fabs(orig);
                                worst = std::max(worst, err / quant[m].step[c]);
                                outside += err > tol;
                            }
                        }
                        INFO("largest error " << worst << " steps");
                        CHECK(outside == 0);
                        // Triangles in order, within the same tolerance.
                        const std::vector<Tri> want = primitive_triangles(a, lucent::identity_matrix());
                        const std::vector<Tri> got = primitive_triangles(b, inst->world);
                        REQUIRE(got.size() == want.size());
                        const double step_max = std::max({quant[m].step[0], quant[m].step[1], quant[m].step[2]});
                        double largest = 0.0;
                        for (const Tri& t : want)
                            for (const FVec& v : t)
                                for (float c : v) largest = std::max(largest, std::fabs(double(c)));
                        size_t far = 0;
                        for (size_t t = 0; t < want.size(); ++t)
                            // Rounding the world position to float adds at most half a float32 ulp.
                            far += tri_distance(want[t], got[t]) > 0.5 * step_max + double(FLT_EPSILON) * largest;
                        CHECK(far == 0);
                    }
                }
            }
        }
    }
}

TEST_CASE("a mesh instanced by two nodes loads as one mesh with two instances", "[formats]") {
    Scene scene = lucent::make_sample("torus");
    REQUIRE(scene.meshes.size() == 1);
    REQUIRE(scene.instances.size() == 1);
    // Second placement: rotation by 90 degrees about z, uniform scale 2, and a
    // translation; every entry is exactly representable.
    Instance second = scene.instances[0];
    second.node_name = "torus-copy";
    second.node = 1;
    second.world = {0, 2, 0, 0, -2, 0, 0, 0, 0, 0, 2, 0, 3.5, -1.25, 0.75, 1};
    scene.instances[0].world = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -4, 0, 0.5, 1};
    scene.instances.push_back(second);
    const std::string dir = work_dir("two-instances");
    for (const char* ext : {".glb", ".gltf"}) {
        INFO("format " << ext);
        const std::string path = dir + "/torus-twice" + ext;
        lucent::write_scene(scene, path);
        const Scene s = load_or_fail(path);
        REQUIRE(s.meshes.size() == 1);
        CHECK(s.triangle_count() == scene.meshes[0].primitives[0].triangle_count());
        CHECK(s.vertex_count() == scene.meshes[0].primitives[0].positions.size());
        REQUIRE(s.instances.size() == 2);
        for (size_t i = 0; i < 2; ++i) {
            INFO("instance " << i);
            CHECK(s.instances[i].mesh == 0);
            CHECK(s.instances[i].world == scene.instances[i].world);
            CHECK(s.instances[i].node_name == scene.instances[i].node_name);
            // World-space triangles of the instance, against the sample (as
            // float32, what the file holds) placed by the written matrix.
            Scene one = float_rounded(scene);
            one.instances = {scene.instances[i]};
            Scene loaded_one = s;
            loaded_one.instances = {s.instances[i]};
            CHECK(multiset_difference(canonical_triangles(one), canonical_triangles(loaded_one)).empty());
        }
        CHECK(s.instances[0].node != s.instances[1].node);
    }
}

TEST_CASE("node transforms compose parent * child", "[formats]") {
    // A tetrahedron, placed by a hierarchy written with tinygltf:
    //   node 0 "parent"     translation + rotation + scale, no mesh
    //   node 1 "child"      TRS, mesh 0            (world = P * C)
    //   node 2 "grandchild" matrix, mesh 0         (world = P * C * G)
    //   node 3 "root"       no transform, mesh 0   (world = I)
    // The rotation quaternions are normalized 90-degree rotations.
    const std::vector<std::array<float, 3>> tet = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const std::vector<uint32_t> tet_idx = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
    const double h = std::sqrt(0.5);
    const std::array<double, 3> pt = {1.0, -2.0, 3.0}, ps = {2.0, 2.0, 2.0};
    const std::array<double, 4> pq = {h, 0.0, 0.0, h};  // 90 degrees about x
    const std::array<double, 3> ct = {0.25, 0.5, -0.75}, cs = {1.0, 3.0, 0.5};
    const std::array<double, 4> cq = {0.0, 0.0, h, h};  // 90 degrees about z
    const Mat4 g = {0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0.5, 0, -1, 2, 0.125, 1};

    tinygltf::Model model;
    model.asset.version = "2.0";
    std::vector<unsigned char> buf;
    for (const auto& p : tet)
        for (float c : p) {
            const auto* b = reinterpret_cast<const unsigned char*>(&c);
            buf.insert(buf.end(), b, b + 4);
        }
    const size_t index_offset = buf.size();
    for (uint32_t i : tet_idx) {
        const auto* b = reinterpret_cast<const unsigned char*>(&i);
        buf.insert(buf.end(), b, b + 4);
    }
    tinygltf::BufferView pv;
    pv.buffer = 0;
    pv.byteOffset = 0;
    pv.byteLength = index_offset;
    pv.target = TINYGLTF_TARGET_ARRAY_BUFFER;
    tinygltf::BufferView iv;
    iv.buffer = 0;
    iv.byteOffset = index_offset;
    iv.byteLength = buf.size() - index_offset;
    iv.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
    model.bufferViews = {pv, iv};
    tinygltf::Accessor pos;
    pos.bufferView = 0;
    pos.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    pos.type = TINYGLTF_TYPE_VEC3;
    pos.count = tet.size();
    pos.minValues = {0, 0, 0};
    pos.maxValues = {1, 1, 1};
    tinygltf::Accessor idx;
    idx.bufferView = 1;
    idx.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    idx.type = TINYGLTF_TYPE_SCALAR;
    idx.count = tet_idx.size();
    model.accessors = {pos, idx};
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.attributes["POSITION"] = 0;
    prim.indices = 1;
    tinygltf::Mesh mesh;
    mesh.name = "tetrahedron";
    mesh.primitives = {prim};
    model.meshes = {mesh};
    tinygltf::Node parent, child, grandchild, root;
    parent.name = "parent";
    parent.translation = {pt[0], pt[1], pt[2]};
    parent.rotation = {pq[0], pq[1], pq[2], pq[3]};
    parent.scale = {ps[0], ps[1], ps[2]};
    parent.children = {1};
    child.name = "child";
    child.mesh = 0;
    child.translation = {ct[0], ct[1], ct[2]};
    child.rotation = {cq[0], cq[1], cq[2], cq[3]};
    child.scale = {cs[0], cs[1], cs[2]};
    child.children = {2};
    grandchild.name = "grandchild";
    grandchild.mesh = 0;
    grandchild.matrix.assign(g.begin(), g.end());
    root.name = "root";
    root.mesh = 0;
    model.nodes = {parent, child, grandchild, root};
    tinygltf::Scene gscene;
    gscene.nodes = {0, 3};
    model.scenes = {gscene};
    model.defaultScene = 0;
    tinygltf::Buffer buffer;
    buffer.data = buf;
    model.buffers = {buffer};

    const Mat4 P = trs(pt, pq, ps), C = trs(ct, cq, cs);
    const Mat4 PC = mat_mul(P, C), PCG = mat_mul(PC, g);
    const std::string dir = work_dir("hierarchy");
    for (const char* ext : {".glb", ".gltf"}) {
        INFO("format " << ext);
        const std::string path = dir + "/hierarchy" + ext;
        tinygltf::Model m = model;
        const bool binary = std::string(ext) == ".glb";
        if (!binary) m.buffers[0].uri = "hierarchy.bin";
        REQUIRE(write_with_tinygltf(m, path, binary, binary));
        const Scene s = load_or_fail(path);
        REQUIRE(s.meshes.size() == 1);
        CHECK(s.triangle_count() == 4);
        REQUIRE(s.instances.size() == 3);
        std::map<std::string, const Instance*> by_name;
        for (const Instance& inst : s.instances) {
            CHECK(inst.mesh == 0);
            by_name[inst.node_name] = &inst;
        }
        REQUIRE(by_name.count("child"));
        REQUIRE(by_name.count("grandchild"));
        REQUIRE(by_name.count("root"));
        CHECK(by_name["child"]->node == 1);
        CHECK(by_name["grandchild"]->node == 2);
        CHECK(by_name["root"]->node == 3);
        // The matrices, against the test's own composition.
        CHECK(max_abs_diff(by_name["child"]->world, PC) <= 1e-12);
        CHECK(max_abs_diff(by_name["grandchild"]->world, PCG) <= 1e-12);
        CHECK(by_name["root"]->world == lucent::identity_matrix());
        // Not child * parent: the order matters for these transforms.
        CHECK(max_abs_diff(mat_mul(C, P), PC) > 0.1);
        // Points: child's world = parent(child(p)), applied as TRS steps
        // without matrices; the grandchild applies g first.
        for (const auto& f : tet) {
            const Vec3 p = {f[0], f[1], f[2]};
            const Vec3 want_child = apply_trs(pt, pq, ps, apply_trs(ct, cq, cs, p));
            const Vec3 gp = {g[0] * p[0] + g[12], g[5] * p[1] + g[13], g[10] * p[2] + g[14]};
            const Vec3 want_grand = apply_trs(pt, pq, ps, apply_trs(ct, cq, cs, gp));
            const Vec3 got_child = lucent::transform_point(by_name["child"]->world, p);
            const Vec3 got_grand = lucent::transform_point(by_name["grandchild"]->world, p);
            for (size_t c = 0; c < 3; ++c) {
                CHECK(got_child[c] == Approx(want_child[c]).margin(1e-12));
                CHECK(got_grand[c] == Approx(want_grand[c]).margin(1e-12));
            }
        }
        // Hand-checked example: the child's origin lands at P * ct.
        const Vec3 o = lucent::transform_point(by_name["child"]->world, {0, 0, 0});
        // R_x(90) maps (x, y, z) to (x, -z, y); scaled by 2, then translated.
        CHECK(o[0] == Approx(1.0 + 2 * 0.25).margin(1e-12));
        CHECK(o[1] == Approx(-2.0 - 2 * -0.75).margin(1e-12));
        CHECK(o[2] == Approx(3.0 + 2 * 0.5).margin(1e-12));
    }
}

TEST_CASE("the torus checks closed, manifold and oriented with one volume in every exact format", "[formats]") {
    const Scene sample = lucent::make_sample("torus");
    const std::string dir = work_dir("torus-check");
    const std::vector<Written> files = write_all_formats(sample, dir, "torus");
    double reference_volume = 0.0;
    for (const Written& w : files) {
        INFO("format " << w.label);
        const Scene s = load_or_fail(w.path);
        const lucent::CheckReport report = lucent::check_scene(s);
        CHECK(report.bakeable());
        size_t baked = 0;
        const lucent::MediumReport* medium = nullptr;
        for (const lucent::MediumReport& m : report.media)
            if (m.baked) {
                ++baked;
                medium = &m;
            }
        REQUIRE(baked == 1);
        CHECK(medium->check.closed());
        CHECK(medium->check.edge_manifold());
        CHECK(medium->check.oriented());
        CHECK(!medium->check.self_intersecting());
        CHECK(medium->triangles == sample.triangle_count());
        CHECK(medium->welded_vertices == 96 * 96);
        const double volume = medium->check.signed_volume;
        CHECK(volume > 0.0);
        if (&w == &files.front()) reference_volume = volume;
        INFO("volume " << std::setprecision(17) << volume << " against the .glb's " << reference_volume
                       << " (relative difference " << std::fabs(volume - reference_volume) / reference_volume << ")");
        CHECK(std::fabs(volume - reference_volume) <= 1e-9 * std::fabs(reference_volume));

        // The JSON report says the same.
        const nlohmann::json j = nlohmann::json::parse(lucent::check_report_json(report));
        CHECK(j["bakeable"] == true);
        CHECK(j["triangles"].get<size_t>() == sample.triangle_count());
        const nlohmann::json* jm = nullptr;
        for (const auto& m : j["media"])
            if (m["baked"] == true) jm = &m;
        REQUIRE(jm);
        CHECK((*jm)["closed"] == true);
        CHECK((*jm)["edge_manifold"] == true);
        CHECK((*jm)["oriented"] == true);
        CHECK((*jm)["self_intersecting"] == false);
        CHECK((*jm)["boundary_edges"].get<size_t>() == 0);
        CHECK((*jm)["nonmanifold_edges"].get<size_t>() == 0);
        CHECK((*jm)["misoriented_edges"].get<size_t>() == 0);
        CHECK((*jm)["components"].get<size_t>() == 1);
        CHECK((*jm)["volume"].get<double>() == volume);
        CHECK(std::fabs((*jm)["volume"].get<double>() - reference_volume) <= 1e-9 * std::fabs(reference_volume));
    }
}

TEST_CASE("text formats give back the float32 rounding of the coordinates they hold", "[formats]") {
    // The writers print 17 significant digits of each double; OpenMesh's
    // readers parse coordinates into float32 (load.hpp states it). So OBJ,
    // OFF and ASCII PLY must load exactly float(written), never anything
    // else: not the double, not a twice-rounded value.
    const Scene sample = lucent::make_sample("torus");
    const Primitive& want = sample.meshes[0].primitives[0];
    size_t not_float = 0;  // the sample really needs double precision
    for (const Vec3& p : want.positions)
        for (double c : p) not_float += double(float(c)) != c;
    REQUIRE(not_float > 0);
    const std::string dir = work_dir("text-precision");
    lucent::WriteOptions ascii;
    ascii.ascii = true;
    for (const char* file : {"torus.obj", "torus.off", "torus-ascii.ply"}) {
        DYNAMIC_SECTION(file) {
            const std::string path = dir + "/" + file;
            lucent::write_scene(sample, path, ascii);
            const Scene s = load_or_fail(path);
            REQUIRE(s.meshes.size() == 1);
            REQUIRE(s.meshes[0].primitives.size() == 1);
            const Primitive& got = s.meshes[0].primitives[0];
            REQUIRE(got.positions.size() == want.positions.size());
            size_t differing = 0;
            size_t first = want.positions.size();
            for (size_t v = 0; v < want.positions.size(); ++v)
                if (got.positions[v] != Vec3{double(float(want.positions[v][0])), double(float(want.positions[v][1])),
                                             double(float(want.positions[v][2]))}) {
                    if (differing++ == 0) first = v;
                }
            std::ostringstream detail;
            detail << differing << " of " << want.positions.size() << " vertices differ";
            if (first < want.positions.size())
                detail << "; first: vertex " << first << " written " << std::setprecision(17) << want.positions[first][0]
                       << " " << want.positions[first][1] << " " << want.positions[first][2] << ", loaded "
                       << got.positions[first][0] << " " << got.positions[first][1] << " " << got.positions[first][2];
            INFO(detail.str());
            CHECK(differing == 0);
        }
    }
}
