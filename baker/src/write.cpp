// Scene writers: glTF through tinygltf, the simple mesh formats by hand.
#include "lucent/baker/write.hpp"

#include "lucent/baker/load.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/vec3.hpp"
#include "lucent/version.hpp"

#include <tiny_gltf.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>

namespace lucent {
namespace {

template <typename T>
void append(std::vector<unsigned char>& buf, const T& v) {
    const auto* p = reinterpret_cast<const unsigned char*>(&v);
    buf.insert(buf.end(), p, p + sizeof(T));
}

void pad4(std::vector<unsigned char>& buf) {
    while (buf.size() % 4) buf.push_back(0);
}

using Obj = tinygltf::Value::Object;
tinygltf::Value num(double v) { return tinygltf::Value(v); }
tinygltf::Value arr3(const std::array<double, 3>& v) {
    return tinygltf::Value(tinygltf::Value::Array{num(v[0]), num(v[1]), num(v[2])});
}

int add_view(tinygltf::Model& model, std::vector<unsigned char>& buf, size_t start, int target) {
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = start;
    view.byteLength = buf.size() - start;
    view.target = target;
    model.bufferViews.push_back(view);
    pad4(buf);
    return int(model.bufferViews.size() - 1);
}

tinygltf::Model to_gltf_model(const Scene& scene) {
    tinygltf::Model model;
    model.asset.version = "2.0";
    model.asset.generator = "lucent " LUCENT_VERSION_STRING;
    std::vector<unsigned char> buf;
    bool used_volume = false, used_transmission = false, used_ior = false;
    for (const Material& m : scene.materials) {
        tinygltf::Material gm;
        gm.name = m.name;
        gm.pbrMetallicRoughness.baseColorFactor = {m.base_color[0], m.base_color[1], m.base_color[2], m.base_color[3]};
        gm.pbrMetallicRoughness.metallicFactor = 0.0;
        gm.pbrMetallicRoughness.roughnessFactor = 0.1;
        if (m.has_volume) {
            Obj v;
            v["thicknessFactor"] = num(m.thickness_factor);
            if (std::isfinite(m.attenuation_distance)) v["attenuationDistance"] = num(m.attenuation_distance);
            v["attenuationColor"] = arr3(m.attenuation_color);
            gm.extensions["KHR_materials_volume"] = tinygltf::Value(v);
            used_volume = true;
        }
        if (m.has_transmission) {
            Obj t;
            t["transmissionFactor"] = num(m.transmission_factor);
            gm.extensions["KHR_materials_transmission"] = tinygltf::Value(t);
            used_transmission = true;
        }
        if (m.ior != 1.5) {
            Obj i;
            i["ior"] = num(m.ior);
            gm.extensions["KHR_materials_ior"] = tinygltf::Value(i);
            used_ior = true;
        }
        model.materials.push_back(gm);
    }
    for (const Mesh& mesh : scene.meshes) {
        tinygltf::Mesh gmesh;
        gmesh.name = mesh.name;
        for (const Primitive& prim : mesh.primitives) {
            tinygltf::Primitive gp;
            gp.mode = TINYGLTF_MODE_TRIANGLES;
            gp.material = prim.material;
            // POSITION with the min/max glTF requires.
            size_t start = buf.size();
            std::vector<double> lo(3, 0.0), hi(3, 0.0);
            for (size_t v = 0; v < prim.positions.size(); ++v)
                for (size_t c = 0; c < 3; ++c) {
                    const float f = float(prim.positions[v][c]);
                    append(buf, f);
                    if (v == 0 || f < lo[c]) lo[c] = f;
                    if (v == 0 || f > hi[c]) hi[c] = f;
                }
            tinygltf::Accessor pos;
            pos.bufferView = add_view(model, buf, start, TINYGLTF_TARGET_ARRAY_BUFFER);
            pos.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
            pos.type = TINYGLTF_TYPE_VEC3;
            pos.count = prim.positions.size();
            pos.minValues = lo;
            pos.maxValues = hi;
            model.accessors.push_back(pos);
            gp.attributes["POSITION"] = int(model.accessors.size() - 1);
            if (!prim.normals.empty()) {
                start = buf.size();
                for (const auto& n : prim.normals)
                    for (float c : n) append(buf, c);
                tinygltf::Accessor nrm;
                nrm.bufferView = add_view(model, buf, start, TINYGLTF_TARGET_ARRAY_BUFFER);
                nrm.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
                nrm.type = TINYGLTF_TYPE_VEC3;
                nrm.count = prim.normals.size();
                model.accessors.push_back(nrm);
                gp.attributes["NORMAL"] = int(model.accessors.size() - 1);
            }
            start = buf.size();
            const bool small = prim.positions.size() <= 65535;
            for (uint32_t i : prim.indices) {
                if (small) append(buf, uint16_t(i)); else append(buf, i);
            }
            tinygltf::Accessor idx;
            idx.bufferView = add_view(model, buf, start, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
            idx.componentType = small ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT : TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
            idx.type = TINYGLTF_TYPE_SCALAR;
            idx.count = prim.indices.size();
            model.accessors.push_back(idx);
            gp.indices = int(model.accessors.size() - 1);
            gmesh.primitives.push_back(gp);
        }
        model.meshes.push_back(gmesh);
    }
    tinygltf::Scene gscene;
    for (const Instance& inst : scene.instances) {
        tinygltf::Node node;
        node.name = inst.node_name;
        node.mesh = inst.mesh;
        if (inst.world != identity_matrix()) node.matrix.assign(inst.world.begin(), inst.world.end());
        model.nodes.push_back(node);
        gscene.nodes.push_back(int(model.nodes.size() - 1));
    }
    model.scenes.push_back(gscene);
    model.defaultScene = 0;
    tinygltf::Buffer buffer;
    buffer.data = std::move(buf);
    model.buffers.push_back(std::move(buffer));
    if (used_volume) model.extensionsUsed.push_back("KHR_materials_volume");
    if (used_transmission) model.extensionsUsed.push_back("KHR_materials_transmission");
    if (used_ior) model.extensionsUsed.push_back("KHR_materials_ior");
    return model;
}

// Every primitive's triangles with positions, for the geometry-only formats.
struct Flat {
    std::vector<Vec3> points;
    std::vector<uint32_t> indices;
};
Flat flatten(const Scene& scene) {
    Flat f;
    for (const Mesh& mesh : scene.meshes)
        for (const Primitive& prim : mesh.primitives) {
            const uint32_t base = uint32_t(f.points.size());
            f.points.insert(f.points.end(), prim.positions.begin(), prim.positions.end());
            for (uint32_t i : prim.indices) f.indices.push_back(base + i);
        }
    return f;
}

struct File {
    std::FILE* f;
    std::string path;
    explicit File(const std::string& p) : f(std::fopen(p.c_str(), "wb")), path(p) {
        if (!f) throw Error(Status::io, "cannot write '" + p + "'");
    }
    ~File() { if (f) std::fclose(f); }
    void close() {
        const bool bad = std::ferror(f) != 0;
        const int rc = std::fclose(f);
        f = nullptr;
        if (bad || rc != 0) throw Error(Status::io, "error writing '" + path + "'");
    }
};

Vec3 face_normal(const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 n = cross(sub(b, a), sub(c, a));
    const double len = length(n);
    return len > 0 ? mul(n, 1.0 / len) : n;
}

void write_text_mesh(const Scene& scene, const std::string& path, const std::string& ext, const WriteOptions& opt) {
    const Flat flat = flatten(scene);
    File file(path);
    std::FILE* f = file.f;
    const size_t nt = flat.indices.size() / 3;
    if (ext == "obj") {
        std::fprintf(f, "# lucent %s\n", LUCENT_VERSION_STRING);
        for (const Vec3& p : flat.points) std::fprintf(f, "v %.17g %.17g %.17g\n", p[0], p[1], p[2]);
        for (size_t t = 0; t < nt; ++t)
            std::fprintf(f, "f %u %u %u\n", flat.indices[3 * t] + 1, flat.indices[3 * t + 1] + 1, flat.indices[3 * t + 2] + 1);
    } else if (ext == "off") {
        std::fprintf(f, "OFF\n%zu %zu 0\n", flat.points.size(), nt);
        for (const Vec3& p : flat.points) std::fprintf(f, "%.17g %.17g %.17g\n", p[0], p[1], p[2]);
        for (size_t t = 0; t < nt; ++t)
            std::fprintf(f, "3 %u %u %u\n", flat.indices[3 * t], flat.indices[3 * t + 1], flat.indices[3 * t + 2]);
    } else if (ext == "ply") {
        std::fprintf(f, "ply\nformat %s 1.0\ncomment lucent %s\nelement vertex %zu\n",
                     opt.ascii ? "ascii" : "binary_little_endian", LUCENT_VERSION_STRING, flat.points.size());
        std::fprintf(f, "property %s x\nproperty %s y\nproperty %s z\nelement face %zu\n"
                        "property list uchar uint vertex_indices\nend_header\n",
                     opt.ascii ? "double" : "float", opt.ascii ? "double" : "float", opt.ascii ? "double" : "float", nt);
        if (opt.ascii) {
            for (const Vec3& p : flat.points) std::fprintf(f, "%.17g %.17g %.17g\n", p[0], p[1], p[2]);
            for (size_t t = 0; t < nt; ++t)
                std::fprintf(f, "3 %u %u %u\n", flat.indices[3 * t], flat.indices[3 * t + 1], flat.indices[3 * t + 2]);
        } else {
            std::vector<unsigned char> b;
            for (const Vec3& p : flat.points)
                for (double c : p) append(b, float(c));
            for (size_t t = 0; t < nt; ++t) {
                b.push_back(3);
                for (int k = 0; k < 3; ++k) append(b, flat.indices[3 * t + size_t(k)]);
            }
            std::fwrite(b.data(), 1, b.size(), f);
        }
    } else if (ext == "stl") {
        if (opt.ascii) {
            std::fprintf(f, "solid lucent\n");
            for (size_t t = 0; t < nt; ++t) {
                const Vec3& a = flat.points[flat.indices[3 * t]];
                const Vec3& b = flat.points[flat.indices[3 * t + 1]];
                const Vec3& c = flat.points[flat.indices[3 * t + 2]];
                const Vec3 n = face_normal(a, b, c);
                std::fprintf(f, "facet normal %.9g %.9g %.9g\n outer loop\n", n[0], n[1], n[2]);
                for (const Vec3* p : {&a, &b, &c}) std::fprintf(f, "  vertex %.17g %.17g %.17g\n", (*p)[0], (*p)[1], (*p)[2]);
                std::fprintf(f, " endloop\nendfacet\n");
            }
            std::fprintf(f, "endsolid lucent\n");
        } else {
            std::vector<unsigned char> b(80, 0);
            const char* header = "lucent binary STL";
            std::memcpy(b.data(), header, std::strlen(header));
            append(b, uint32_t(nt));
            for (size_t t = 0; t < nt; ++t) {
                const Vec3& p0 = flat.points[flat.indices[3 * t]];
                const Vec3& p1 = flat.points[flat.indices[3 * t + 1]];
                const Vec3& p2 = flat.points[flat.indices[3 * t + 2]];
                for (double c : face_normal(p0, p1, p2)) append(b, float(c));
                for (const Vec3* p : {&p0, &p1, &p2})
                    for (double c : *p) append(b, float(c));
                append(b, uint16_t(0));
            }
            std::fwrite(b.data(), 1, b.size(), f);
        }
    }
    file.close();
}

}  // namespace

std::vector<uint8_t> scene_to_glb(const Scene& scene) {
    tinygltf::Model model = to_gltf_model(scene);
    std::ostringstream stream;
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&model, stream, /*prettyPrint=*/false, /*writeBinary=*/true))
        throw Error(Status::runtime, "tinygltf could not serialize the scene");
    const std::string bytes = stream.str();
    return std::vector<uint8_t>(bytes.begin(), bytes.end());
}

void write_scene(const Scene& scene, const std::string& path, const WriteOptions& options) {
    const std::string ext = file_extension(path);
    if (ext == "glb" || ext == "gltf") {
        tinygltf::Model model = to_gltf_model(scene);
        const bool binary = ext == "glb";
        if (!binary) {
            // External buffer beside the .gltf, named after it.
            const size_t slash = path.find_last_of('/');
            const std::string stem = path.substr(slash == std::string::npos ? 0 : slash + 1);
            model.buffers[0].uri = stem.substr(0, stem.size() - 5) + ".bin";
        }
        // tinygltf reports success even when its stream fails to open, so
        // prove the path writable first and the result non-empty after.
        File(path).close();
        tinygltf::TinyGLTF writer;
        if (!writer.WriteGltfSceneToFile(&model, path, /*embedImages=*/true, /*embedBuffers=*/binary,
                                         /*prettyPrint=*/!binary, /*writeBinary=*/binary))
            throw Error(Status::io, "cannot write '" + path + "'");
        std::FILE* check = std::fopen(path.c_str(), "rb");
        const bool empty = !check || std::fgetc(check) == EOF;
        if (check) std::fclose(check);
        if (empty) throw Error(Status::io, "cannot write '" + path + "'");
        return;
    }
    if (ext == "obj" || ext == "off" || ext == "ply" || ext == "stl") {
        write_text_mesh(scene, path, ext, options);
        return;
    }
    throw Error(Status::unsupported, "cannot write '" + path + "': unknown output format (use .glb, .gltf, .obj, .off, .ply or .stl)");
}

}  // namespace lucent
