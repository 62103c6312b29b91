// glTF 2.0 reader: tinygltf for the JSON and buffers, Draco for
// KHR_draco_mesh_compression, and our own bounds-checked accessor reads.
//
// tinygltf does not check accessors against their buffers, so every read here
// goes through view_accessor(), which validates offsets, strides and counts
// with overflow-safe arithmetic before a byte is touched.
#include "gltf_container.hpp"
#include "load_internal.hpp"

#include "lucent/baker/error.hpp"

#include <draco/compression/decode.h>
#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <sys/stat.h>

namespace lucent::detail {
namespace {

[[noreturn]] void invalid(const std::string& message) { throw Error(Status::invalid_input, message); }

// tinygltf 2.7 refuses index accessors without a bufferView, which is exactly
// how KHR_draco_mesh_compression primitives declare theirs (the faces come
// from the Draco stream). Drops "indices" from such primitives; returns true
// when it changed the document.
bool drop_draco_indices(nlohmann::json& doc) {
    bool changed = false;
    auto meshes = doc.find("meshes");
    if (meshes == doc.end() || !meshes->is_array()) return false;
    for (auto& mesh : *meshes) {
        if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
        for (auto& prim : mesh["primitives"]) {
            if (!prim.is_object() || !prim.contains("extensions") || !prim["extensions"].is_object()) continue;
            if (prim["extensions"].contains("KHR_draco_mesh_compression") && prim.contains("indices")) {
                prim.erase("indices");
                changed = true;
            }
        }
    }
    return changed;
}

bool file_exists(const std::string& path, void*);

void check_uris(const nlohmann::json& doc, const std::string& base_dir) {
    const bool have_base_dir = !base_dir.empty();
    for (const char* key : {"buffers", "images"}) {
        auto it = doc.find(key);
        if (it == doc.end() || !it->is_array()) continue;
        for (size_t i = 0; i < it->size(); ++i) {
            const nlohmann::json& item = (*it)[i];
            if (!item.is_object()) continue;
            auto uri = item.find("uri");
            if (uri == item.end() || !uri->is_string()) continue;
            const std::string what = std::string(key).substr(0, std::strlen(key) - 1) + " " + std::to_string(i);
            const std::string u = uri->get<std::string>();
            check_uri(u, what, have_base_dir);
            // A missing buffer is an I/O error (exit 2); tinygltf's own
            // message would not tell it from a malformed asset. Images are
            // never needed for a bake.
            if (std::strcmp(key, "buffers") == 0 && u.rfind("data:", 0) != 0) {
                const std::string path = uri_file_path(base_dir, u);
                if (!file_exists(path, nullptr)) throw Error(Status::io, what + " file '" + u + "' not found beside the asset");
            }
        }
    }
}

// Geometry-changing extensions lucent reads; and families known not to change
// geometry. A required extension outside both is refused (Status::unsupported).
bool extension_is_safe(const std::string& name) {
    static const std::set<std::string> handled = {"KHR_draco_mesh_compression", "KHR_mesh_quantization",
                                                  "KHR_lights_punctual", "KHR_materials_variants"};
    return handled.count(name) || name.rfind("KHR_materials_", 0) == 0 ||
           name.rfind("KHR_texture_", 0) == 0 || name.rfind("EXT_texture_", 0) == 0;
}

// ---- tinygltf callbacks -----------------------------------------------------

struct FsContext {
    uint64_t max_bytes;
};

bool no_image_decode(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
    return true;  // lucent never needs pixels; keep the bytes undecoded
}

bool file_exists(const std::string& path, void*) {
    struct stat st {};
    return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

// tinygltf's default expands paths with wordexp(), which runs shell
// substitutions; an asset's URI must never do that.
std::string expand_nothing(const std::string& path, void*) { return path; }

bool read_whole_file(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
    const auto* ctx = static_cast<const FsContext*>(user);
    try {
        *out = read_file(path, ctx->max_bytes);
        return true;
    } catch (const Error& e) {
        if (err) *err += e.what();
        return false;
    }
}

bool write_nothing(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) *err += "the loader never writes files";
    return false;
}

// ---- Accessors --------------------------------------------------------------

size_t component_size(int type) {
    switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
    }
}

double read_component(const uint8_t* p, int type, bool normalized) {
    switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); return f; }
    case TINYGLTF_COMPONENT_TYPE_BYTE: { int8_t v; std::memcpy(&v, p, 1); return normalized ? std::max(v / 127.0, -1.0) : v; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: { uint8_t v = *p; return normalized ? v / 255.0 : v; }
    case TINYGLTF_COMPONENT_TYPE_SHORT: { int16_t v; std::memcpy(&v, p, 2); return normalized ? std::max(v / 32767.0, -1.0) : v; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t v; std::memcpy(&v, p, 2); return normalized ? v / 65535.0 : v; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t v; std::memcpy(&v, p, 4); return normalized ? v / 4294967295.0 : v; }
    default: return 0.0;
    }
}

// A validated window onto the bytes of `count` elements.
struct ElementView {
    const uint8_t* base = nullptr;  // null: all elements are zero (no bufferView)
    size_t stride = 0;
    size_t count = 0;
};

// Checks that `count` elements of elem_size bytes, stride apart, starting at
// byte_offset inside buffer view `view_index`, lie inside its buffer.
ElementView view_elements(const tinygltf::Model& model, int view_index, size_t byte_offset, size_t count,
                          size_t elem_size, size_t stride_override, const std::string& what) {
    ElementView out;
    out.count = count;
    if (view_index < 0) return out;
    if (size_t(view_index) >= model.bufferViews.size()) invalid(what + ": bufferView " + std::to_string(view_index) + " does not exist");
    const tinygltf::BufferView& view = model.bufferViews[size_t(view_index)];
    if (view.buffer < 0 || size_t(view.buffer) >= model.buffers.size()) invalid(what + ": buffer " + std::to_string(view.buffer) + " does not exist");
    const std::vector<unsigned char>& buffer = model.buffers[size_t(view.buffer)].data;
    if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset)
        invalid(what + ": bufferView " + std::to_string(view_index) + " (offset " + std::to_string(view.byteOffset) +
                ", length " + std::to_string(view.byteLength) + ") exceeds its buffer of " + std::to_string(buffer.size()) + " bytes");
    const size_t stride = stride_override ? stride_override : (view.byteStride ? view.byteStride : elem_size);
    if (stride < elem_size) invalid(what + ": byteStride " + std::to_string(stride) + " is smaller than an element");
    if (count > 0) {
        // Bytes needed: byte_offset + stride * (count - 1) + elem_size, without overflow.
        const size_t len = view.byteLength;
        if (byte_offset > len || elem_size > len - byte_offset ||
            (count - 1) > (len - byte_offset - elem_size) / stride)
            invalid(what + ": " + std::to_string(count) + " elements do not fit in bufferView " +
                    std::to_string(view_index) + " of " + std::to_string(len) + " bytes");
    }
    out.base = buffer.data() + view.byteOffset + byte_offset;
    out.stride = stride;
    return out;
}

int type_components(int type) {
    switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    default: return 0;
    }
}

const tinygltf::Accessor& get_accessor(const tinygltf::Model& model, int index, const std::string& what) {
    if (index < 0 || size_t(index) >= model.accessors.size())
        invalid(what + ": accessor " + std::to_string(index) + " does not exist");
    return model.accessors[size_t(index)];
}

// Reads a float-valued accessor (float or normalized/quantized integers) into
// rows of `components` doubles, applying sparse substitution.
std::vector<double> read_accessor(const tinygltf::Model& model, int index, int components, const std::string& what,
                                  size_t input_bytes) {
    const tinygltf::Accessor& acc = get_accessor(model, index, what);
    if (type_components(acc.type) != components)
        invalid(what + ": accessor " + std::to_string(index) + " has the wrong type (expected " + std::to_string(components) + " components)");
    const size_t csize = component_size(acc.componentType);
    if (csize == 0) invalid(what + ": accessor " + std::to_string(index) + " has an invalid componentType " + std::to_string(acc.componentType));
    const size_t elem = csize * size_t(components);
    const ElementView v = view_elements(model, acc.bufferView, acc.byteOffset, acc.count, elem, 0, what);
    // An accessor without a bufferView is all zeros (plus sparse values): no
    // bytes back its count, so it is held to one element per input byte.
    if (acc.count > (size_t(1) << 32) || (!v.base && acc.count > input_bytes))
        invalid(what + ": accessor count " + std::to_string(acc.count) + " is too large for an input of " +
                std::to_string(input_bytes) + " bytes");
    std::vector<double> out(acc.count * size_t(components), 0.0);
    if (v.base)
        for (size_t i = 0; i < acc.count; ++i)
            for (int c = 0; c < components; ++c)
                out[i * size_t(components) + size_t(c)] = read_component(v.base + i * v.stride + size_t(c) * csize, acc.componentType, acc.normalized);
    if (acc.sparse.isSparse) {
        const auto& sp = acc.sparse;
        if (sp.count < 0 || size_t(sp.count) > acc.count) invalid(what + ": sparse count exceeds the accessor's count");
        const size_t isize = component_size(sp.indices.componentType);
        if (isize == 0 || sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT || sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
            sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_SHORT)
            invalid(what + ": sparse indices have an invalid componentType");
        if (sp.indices.bufferView < 0 || sp.values.bufferView < 0 || sp.indices.byteOffset < 0 || sp.values.byteOffset < 0)
            invalid(what + ": sparse accessor without buffer views");
        const ElementView iv = view_elements(model, sp.indices.bufferView, size_t(sp.indices.byteOffset), size_t(sp.count), isize, isize, what + " sparse indices");
        const ElementView vv = view_elements(model, sp.values.bufferView, size_t(sp.values.byteOffset), size_t(sp.count), elem, elem, what + " sparse values");
        for (size_t s = 0; s < size_t(sp.count); ++s) {
            const double target = read_component(iv.base + s * isize, sp.indices.componentType, false);
            if (target >= double(acc.count)) invalid(what + ": sparse index " + std::to_string(size_t(target)) + " out of range");
            for (int c = 0; c < components; ++c)
                out[size_t(target) * size_t(components) + size_t(c)] = read_component(vv.base + s * elem + size_t(c) * csize, acc.componentType, acc.normalized);
        }
    }
    return out;
}

std::vector<uint32_t> read_indices(const tinygltf::Model& model, int index, const std::string& what) {
    const tinygltf::Accessor& acc = get_accessor(model, index, what);
    if (acc.type != TINYGLTF_TYPE_SCALAR) invalid(what + ": index accessor is not SCALAR");
    const int ct = acc.componentType;
    if (ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        invalid(what + ": index accessor has componentType " + std::to_string(ct) + " (must be an unsigned integer type)");
    if (acc.sparse.isSparse) throw Error(Status::unsupported, what + ": sparse index accessors are not supported");
    const size_t csize = component_size(ct);
    const ElementView v = view_elements(model, acc.bufferView, acc.byteOffset, acc.count, csize, 0, what);
    if (!v.base) invalid(what + ": index accessor has no bufferView");
    std::vector<uint32_t> out(acc.count);
    for (size_t i = 0; i < acc.count; ++i) out[i] = uint32_t(read_component(v.base + i * v.stride, ct, false));
    return out;
}

// Turns strips and fans into a triangle list (glTF 2.0 section 3.7.2.1).
std::vector<uint32_t> to_triangle_list(const std::vector<uint32_t>& idx, int mode) {
    if (mode == TINYGLTF_MODE_TRIANGLES) return idx;
    std::vector<uint32_t> out;
    if (idx.size() < 3) return out;
    out.reserve((idx.size() - 2) * 3);
    for (size_t i = 2; i < idx.size(); ++i) {
        if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
            // Every other triangle is flipped so all keep the strip's winding.
            if (i % 2 == 0) out.insert(out.end(), {idx[i - 2], idx[i - 1], idx[i]});
            else out.insert(out.end(), {idx[i - 1], idx[i - 2], idx[i]});
        } else {
            out.insert(out.end(), {idx[0], idx[i - 1], idx[i]});
        }
    }
    return out;
}

const char* mode_name(int mode) {
    switch (mode) {
    case TINYGLTF_MODE_POINTS: return "POINTS";
    case TINYGLTF_MODE_LINE: return "LINES";
    case TINYGLTF_MODE_LINE_LOOP: return "LINE_LOOP";
    case TINYGLTF_MODE_LINE_STRIP: return "LINE_STRIP";
    default: return "unknown";
    }
}

// ---- Draco ------------------------------------------------------------------

int json_int(const tinygltf::Value& obj, const char* key, int fallback) {
    if (!obj.IsObject() || !obj.Has(key)) return fallback;
    const tinygltf::Value& v = obj.Get(key);
    return v.IsNumber() || v.IsInt() ? int(v.GetNumberAsInt()) : fallback;
}

void decode_draco(const tinygltf::Model& model, const tinygltf::Value& ext, Primitive& prim, const std::string& what) {
    const int view_index = json_int(ext, "bufferView", -1);
    if (view_index < 0) invalid(what + ": KHR_draco_mesh_compression has no bufferView");
    const tinygltf::Value& attrs = ext.Get("attributes");
    const int pos_id = json_int(attrs, "POSITION", -1);
    if (pos_id < 0) invalid(what + ": KHR_draco_mesh_compression has no POSITION attribute");
    const int nrm_id = json_int(attrs, "NORMAL", -1);
    // One element of one byte: the bufferView itself, bounds-checked.
    const tinygltf::BufferView* view = nullptr;
    if (size_t(view_index) < model.bufferViews.size()) view = &model.bufferViews[size_t(view_index)];
    const ElementView bytes = view_elements(model, view_index, 0, view ? view->byteLength : 0, 1, 1, what + " (Draco)");
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes.base), bytes.count);
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok()) invalid(what + ": Draco data does not decode: " + decoded.status().error_msg_string());
    std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
    const draco::PointAttribute* pos = mesh->GetAttributeByUniqueId(uint32_t(pos_id));
    if (!pos || pos->num_components() != 3) invalid(what + ": Draco POSITION attribute " + std::to_string(pos_id) + " missing or not 3D");
    const size_t n = mesh->num_points();
    prim.positions.resize(n);
    for (size_t i = 0; i < n; ++i) {
        float p[3] = {0, 0, 0};
        pos->ConvertValue<float, 3>(pos->mapped_index(draco::PointIndex(uint32_t(i))), p);
        prim.positions[i] = {p[0], p[1], p[2]};
    }
    const draco::PointAttribute* nrm = nrm_id >= 0 ? mesh->GetAttributeByUniqueId(uint32_t(nrm_id)) : nullptr;
    if (nrm && nrm->num_components() == 3) {
        prim.normals.resize(n);
        for (size_t i = 0; i < n; ++i) {
            float q[3] = {0, 0, 0};
            nrm->ConvertValue<float, 3>(nrm->mapped_index(draco::PointIndex(uint32_t(i))), q);
            prim.normals[i] = {q[0], q[1], q[2]};
        }
    }
    prim.indices.reserve(size_t(mesh->num_faces()) * 3);
    for (draco::FaceIndex f(0); f < mesh->num_faces(); ++f)
        for (int k = 0; k < 3; ++k) prim.indices.push_back(mesh->face(f)[k].value());
}

// ---- Scene assembly ---------------------------------------------------------

double number_or(const tinygltf::Value& obj, const char* key, double fallback) {
    if (!obj.IsObject() || !obj.Has(key)) return fallback;
    const tinygltf::Value& v = obj.Get(key);
    return v.IsNumber() || v.IsInt() ? v.GetNumberAsDouble() : fallback;
}

Material convert_material(const tinygltf::Material& m) {
    Material out;
    out.name = m.name;
    const auto& bc = m.pbrMetallicRoughness.baseColorFactor;
    if (bc.size() == 4) out.base_color = {bc[0], bc[1], bc[2], bc[3]};
    auto ext = [&](const char* name) -> const tinygltf::Value* {
        auto it = m.extensions.find(name);
        return it == m.extensions.end() ? nullptr : &it->second;
    };
    if (const tinygltf::Value* v = ext("KHR_materials_volume")) {
        out.has_volume = true;
        out.thickness_factor = number_or(*v, "thicknessFactor", 0.0);
        out.attenuation_distance = number_or(*v, "attenuationDistance", out.attenuation_distance);
        if (v->Has("attenuationColor") && v->Get("attenuationColor").IsArray() && v->Get("attenuationColor").ArrayLen() == 3)
            for (int c = 0; c < 3; ++c) {
                const tinygltf::Value& x = v->Get("attenuationColor").Get(c);
                if (x.IsNumber() || x.IsInt()) out.attenuation_color[size_t(c)] = x.GetNumberAsDouble();
            }
    }
    if (const tinygltf::Value* v = ext("KHR_materials_transmission")) {
        out.has_transmission = true;
        out.transmission_factor = number_or(*v, "transmissionFactor", 0.0);
    }
    if (ext("KHR_materials_diffuse_transmission")) out.has_diffuse_transmission = true;
    if (const tinygltf::Value* v = ext("KHR_materials_ior")) out.ior = number_or(*v, "ior", 1.5);
    return out;
}

Mat4 node_matrix(const tinygltf::Node& node) {
    if (node.matrix.size() == 16) {
        Mat4 m;
        for (size_t i = 0; i < 16; ++i) m[i] = node.matrix[i];
        return m;
    }
    Mat4 t = identity_matrix(), r = identity_matrix(), s = identity_matrix();
    if (node.translation.size() == 3) { t[12] = node.translation[0]; t[13] = node.translation[1]; t[14] = node.translation[2]; }
    if (node.rotation.size() == 4) {
        const double x = node.rotation[0], y = node.rotation[1], z = node.rotation[2], w = node.rotation[3];
        r = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w), 0,
             2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w), 0,
             2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y), 0,
             0, 0, 0, 1};
    }
    if (node.scale.size() == 3) { s[0] = node.scale[0]; s[5] = node.scale[1]; s[10] = node.scale[2]; }
    return multiply(t, multiply(r, s));
}

// glTF requires the node hierarchy to be a forest: no node with two parents,
// no cycles. Checked for every node (not only those a scene reaches), then
// walked without recursion, so a deep chain cannot exhaust the stack.
void check_node_forest(const tinygltf::Model& model, std::vector<char>& has_parent) {
    has_parent.assign(model.nodes.size(), 0);
    for (size_t n = 0; n < model.nodes.size(); ++n)
        for (int c : model.nodes[n].children) {
            if (c < 0 || size_t(c) >= model.nodes.size())
                invalid("node " + std::to_string(n) + " has a missing child " + std::to_string(c));
            if (has_parent[size_t(c)])
                invalid("node " + std::to_string(c) + " has more than one parent (the node hierarchy must be a tree)");
            has_parent[size_t(c)] = 1;
        }
    // With one parent each, a node is in a cycle exactly when walking up from
    // it never reaches a root; mark everything reachable from the roots.
    std::vector<char> reached(model.nodes.size(), 0);
    std::vector<size_t> stack;
    for (size_t n = 0; n < model.nodes.size(); ++n)
        if (!has_parent[n]) stack.push_back(n);
    while (!stack.empty()) {
        const size_t n = stack.back();
        stack.pop_back();
        reached[n] = 1;
        for (int c : model.nodes[n].children) stack.push_back(size_t(c));
    }
    for (size_t n = 0; n < model.nodes.size(); ++n)
        if (!reached[n]) invalid("node " + std::to_string(n) + " is its own ancestor (cycle in the node hierarchy)");
}

void collect_instances(const tinygltf::Model& model, int root, Scene& scene) {
    std::vector<std::pair<int, Mat4>> stack = {{root, identity_matrix()}};
    while (!stack.empty()) {
        const auto [node_index, parent] = stack.back();
        stack.pop_back();
        const tinygltf::Node& node = model.nodes[size_t(node_index)];
        const Mat4 world = multiply(parent, node_matrix(node));
        if (node.mesh >= 0) {
            if (size_t(node.mesh) >= model.meshes.size())
                invalid("node " + std::to_string(node_index) + " references missing mesh " + std::to_string(node.mesh));
            Instance inst;
            inst.mesh = node.mesh;
            inst.node = node_index;
            inst.node_name = node.name;
            inst.world = world;
            scene.instances.push_back(inst);
        }
        // A directional light shines along the node's -Z: towards it is +Z.
        const auto ext = node.extensions.find("KHR_lights_punctual");
        if (ext != node.extensions.end() && ext->second.IsObject() && ext->second.Has("light") &&
            ext->second.Get("light").IsNumber()) {
            const double index = ext->second.Get("light").GetNumberAsDouble();
            if (index >= 0 && index < double(model.lights.size()) && model.lights[size_t(index)].type == "directional") {
                const Vec3 z{world[8], world[9], world[10]};  // the third column: the image of +Z
                const double n = std::sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
                if (n > 0 && std::isfinite(n)) scene.directional_lights.push_back({z[0] / n, z[1] / n, z[2] / n});
            }
        }
        // Reversed, so instances come out in depth-first document order.
        for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.push_back({*it, world});
    }
}

}  // namespace

Scene load_gltf(const uint8_t* data, size_t size, bool is_binary, const std::string& base_dir, const LoadOptions& options) {
    if (size > (uint64_t(1) << 31)) invalid("input too large for the glTF reader");
    // Look at the JSON before tinygltf does: URIs are refused before any
    // external file is opened.
    GlbChunks chunks;
    if (is_binary) chunks = split_glb(data, size);
    const std::string json_text = is_binary ? chunks.json : std::string(reinterpret_cast<const char*>(data), size);
    nlohmann::json doc = parse_gltf_json<nlohmann::json>(json_text);
    check_uris(doc, base_dir);
    if (auto req = doc.find("extensionsRequired"); req != doc.end() && req->is_array())
        for (const auto& e : *req)
            if (e.is_string() && !extension_is_safe(e.get<std::string>()))
                throw Error(Status::unsupported, "required glTF extension '" + e.get<std::string>() + "' is not supported");

    std::vector<uint8_t> rewritten;
    if (drop_draco_indices(doc)) {
        const std::string json = doc.dump();
        rewritten = is_binary ? make_glb(json, std::vector<uint8_t>(chunks.bin, chunks.bin + chunks.bin_size)) : std::vector<uint8_t>(json.begin(), json.end());
        data = rewritten.data();
        size = rewritten.size();
    }

    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(no_image_decode, nullptr);
    FsContext ctx{options.max_file_bytes};
    tinygltf::FsCallbacks fs{file_exists, expand_nothing, read_whole_file, write_nothing, &ctx};
    loader.SetFsCallbacks(fs);
    tinygltf::Model model;
    std::string err, warn;
    const bool ok = is_binary
        ? loader.LoadBinaryFromMemory(&model, &err, &warn, data, unsigned(size), base_dir)
        : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(data), unsigned(size), base_dir);
    if (!ok) {
        while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
        // Missing buffer files were reported above, so what remains is the asset's fault.
        throw Error(Status::invalid_input, "glTF: " + (err.empty() ? std::string("tinygltf failed to load") : err));
    }

    size_t input_bytes = size;
    for (const tinygltf::Buffer& b : model.buffers) input_bytes += b.data.size();
    Scene scene;
    for (const tinygltf::Material& m : model.materials) scene.materials.push_back(convert_material(m));

    for (size_t mi = 0; mi < model.meshes.size(); ++mi) {
        const tinygltf::Mesh& gm = model.meshes[mi];
        Mesh mesh;
        mesh.name = gm.name;
        for (size_t pi = 0; pi < gm.primitives.size(); ++pi) {
            const tinygltf::Primitive& gp = gm.primitives[pi];
            const std::string what = "mesh " + std::to_string(mi) + " primitive " + std::to_string(pi);
            const int mode = gp.mode < 0 ? TINYGLTF_MODE_TRIANGLES : gp.mode;
            if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
                scene.warnings.push_back(what + ": mode " + mode_name(mode) + " is not triangles; skipped");
                continue;
            }
            if (gp.material >= 0 && size_t(gp.material) >= model.materials.size())
                invalid(what + ": material " + std::to_string(gp.material) + " does not exist");
            Primitive prim;
            prim.material = gp.material;
            prim.source_index = int(pi);
            auto draco = gp.extensions.find("KHR_draco_mesh_compression");
            if (draco != gp.extensions.end()) {
                if (mode != TINYGLTF_MODE_TRIANGLES) invalid(what + ": Draco primitives must be TRIANGLES");
                decode_draco(model, draco->second, prim, what);
            } else {
                auto pos = gp.attributes.find("POSITION");
                if (pos == gp.attributes.end()) {
                    scene.warnings.push_back(what + ": no POSITION attribute; skipped");
                    continue;
                }
                const std::vector<double> p = read_accessor(model, pos->second, 3, what + " POSITION", input_bytes);
                prim.positions.resize(p.size() / 3);
                for (size_t v = 0; v < prim.positions.size(); ++v) prim.positions[v] = {p[3 * v], p[3 * v + 1], p[3 * v + 2]};
                auto nrm = gp.attributes.find("NORMAL");
                if (nrm != gp.attributes.end()) {
                    const std::vector<double> n = read_accessor(model, nrm->second, 3, what + " NORMAL", input_bytes);
                    if (n.size() == p.size()) {
                        prim.normals.resize(n.size() / 3);
                        for (size_t v = 0; v < prim.normals.size(); ++v)
                            prim.normals[v] = {float(n[3 * v]), float(n[3 * v + 1]), float(n[3 * v + 2])};
                    } else {
                        scene.warnings.push_back(what + ": NORMAL count differs from POSITION count; normals ignored");
                    }
                }
                std::vector<uint32_t> idx;
                if (gp.indices >= 0) {
                    idx = read_indices(model, gp.indices, what + " indices");
                } else {
                    idx.resize(prim.positions.size());
                    for (size_t i = 0; i < idx.size(); ++i) idx[i] = uint32_t(i);
                }
                if (mode == TINYGLTF_MODE_TRIANGLES && idx.size() % 3 != 0)
                    invalid(what + ": " + std::to_string(idx.size()) + " indices is not a whole number of triangles");
                prim.indices = to_triangle_list(idx, mode);
            }
            for (size_t i = 0; i < prim.indices.size(); ++i)
                if (prim.indices[i] >= prim.positions.size())
                    invalid(what + ": index " + std::to_string(i) + " is " + std::to_string(prim.indices[i]) +
                            ", out of range for " + std::to_string(prim.positions.size()) + " vertices");
            mesh.primitives.push_back(std::move(prim));
        }
        scene.meshes.push_back(std::move(mesh));
    }

    // Instances: the default scene's node trees, else scene 0, else every root node.
    std::vector<char> has_parent;
    check_node_forest(model, has_parent);
    std::vector<int> roots;
    if (!model.scenes.empty()) {
        const int s = model.defaultScene >= 0 ? model.defaultScene : 0;
        if (size_t(s) >= model.scenes.size()) invalid("default scene " + std::to_string(s) + " does not exist");
        roots = model.scenes[size_t(s)].nodes;
        std::vector<char> listed(model.nodes.size(), 0);
        for (int r : roots) {
            if (r < 0 || size_t(r) >= model.nodes.size()) invalid("scene " + std::to_string(s) + " lists missing node " + std::to_string(r));
            if (has_parent[size_t(r)]) invalid("scene " + std::to_string(s) + " lists node " + std::to_string(r) + ", which is not a root");
            if (listed[size_t(r)]++) invalid("scene " + std::to_string(s) + " lists node " + std::to_string(r) + " twice");
        }
    } else {
        for (size_t i = 0; i < model.nodes.size(); ++i)
            if (!has_parent[i]) roots.push_back(int(i));
    }
    for (int r : roots) collect_instances(model, r, scene);
    for (size_t mi = 0; mi < scene.meshes.size(); ++mi) {
        bool placed = false;
        for (const Instance& inst : scene.instances) placed = placed || inst.mesh == int(mi);
        if (!placed) scene.warnings.push_back("mesh " + std::to_string(mi) + " is not placed by any node of the scene");
    }
    if (!warn.empty()) {
        while (!warn.empty() && warn.back() == '\n') warn.pop_back();
        scene.warnings.push_back("glTF: " + warn);
    }
    return scene;
}

}  // namespace lucent::detail
