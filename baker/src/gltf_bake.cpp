// Baked glTF: the input's JSON edited in place (ordered_json keeps its key
// order), its buffers merged into one, the tables and cell IDs appended.
#include "lucent/baker/gltf_bake.hpp"

#include "gltf_container.hpp"
#include "load_internal.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/baker/load.hpp"
#include "lucent/baker/lut.hpp"
#include "lucent/baker/write.hpp"
#include "lucent/lut.hpp"
#include "lucent/packed.hpp"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

namespace lucent {
namespace {

using Json = nlohmann::ordered_json;

[[noreturn]] void invalid(const std::string& message) { throw Error(Status::invalid_input, message); }

constexpr const char* features_extension = "EXT_mesh_features";
constexpr const char* cells_label = "lucent_cells";
constexpr uint32_t null_feature_id = 65535;
constexpr int component_ushort = 5123, component_uint = 5125, component_float = 5126;
constexpr int target_array_buffer = 34962;
constexpr uint64_t max_input_bytes = uint64_t(2) << 30;

// ---- The input document -----------------------------------------------------

struct Document {
    Json json;
    std::vector<std::vector<uint8_t>> buffers;  // buffer i's bytes (byteLength of them)
    std::string base_dir;                      // where relative URIs resolve
};

// The bytes a relative or data: URI names, under the loader's URI rule.
std::vector<uint8_t> read_uri(const std::string& uri, const std::string& base_dir, const std::string& what) {
    detail::check_uri(uri, what, !base_dir.empty());
    if (uri.rfind("data:", 0) == 0) return detail::decode_data_uri(uri, what);
    return detail::read_file(detail::uri_file_path(base_dir, uri), max_input_bytes);
}

uint64_t json_uint(const Json& obj, const char* key, uint64_t fallback, const std::string& what) {
    auto it = obj.find(key);
    if (it == obj.end()) return fallback;
    if (!it->is_number_unsigned()) invalid(what + ": '" + key + "' is not a non-negative integer");
    return it->get<uint64_t>();
}

const Json& json_array(const Json& doc, const char* key) {
    static const Json empty = Json::array();
    auto it = doc.find(key);
    return it != doc.end() && it->is_array() ? *it : empty;
}

Document read_document(const uint8_t* data, size_t size, bool binary, const std::string& base_dir) {
    Document doc;
    doc.base_dir = base_dir;
    detail::GlbChunks chunks;
    if (binary) chunks = detail::split_glb(data, size);
    doc.json = detail::parse_gltf_json<Json>(binary ? chunks.json : std::string(reinterpret_cast<const char*>(data), size));
    const Json& buffers = json_array(doc.json, "buffers");
    for (size_t i = 0; i < buffers.size(); ++i) {
        const std::string what = "buffer " + std::to_string(i);
        if (!buffers[i].is_object()) invalid(what + " is not an object");
        const uint64_t length = json_uint(buffers[i], "byteLength", 0, what);
        std::vector<uint8_t> bytes;
        auto uri = buffers[i].find("uri");
        if (uri != buffers[i].end() && uri->is_string()) {
            bytes = read_uri(uri->get<std::string>(), base_dir, what);
        } else if (binary && i == 0 && chunks.bin) {
            bytes.assign(chunks.bin, chunks.bin + chunks.bin_size);
        } else {
            invalid(what + " has no data (no URI, and it is not the GLB's BIN chunk)");
        }
        if (bytes.size() < length)
            invalid(what + " holds " + std::to_string(bytes.size()) + " bytes, its byteLength says " + std::to_string(length));
        bytes.resize(size_t(length));
        doc.buffers.push_back(std::move(bytes));
    }
    return doc;
}

Document read_document(const std::string& path) {
    const std::vector<uint8_t> bytes = detail::read_file(path, max_input_bytes);
    const std::string ext = file_extension(path);
    if (ext != "glb" && ext != "gltf") throw Error(Status::unsupported, "'" + path + "' is not a .glb or .gltf file");
    return read_document(bytes.data(), bytes.size(), ext == "glb", detail::folder_of(path));
}

// The bytes of bufferView `index`, bounds-checked against its buffer.
struct ViewBytes {
    const uint8_t* data = nullptr;
    uint64_t length = 0;
    uint64_t stride = 0;
};

ViewBytes view_bytes(const Document& doc, uint64_t index, const std::string& what) {
    const Json& views = json_array(doc.json, "bufferViews");
    if (index >= views.size()) invalid(what + ": bufferView " + std::to_string(index) + " does not exist");
    const Json& view = views[size_t(index)];
    const std::string vwhat = what + ": bufferView " + std::to_string(index);
    const uint64_t buffer = json_uint(view, "buffer", UINT64_MAX, vwhat);
    if (buffer >= doc.buffers.size()) invalid(vwhat + " names a missing buffer");
    const uint64_t offset = json_uint(view, "byteOffset", 0, vwhat), length = json_uint(view, "byteLength", 0, vwhat);
    const uint64_t size = doc.buffers[size_t(buffer)].size();
    if (offset > size || length > size - offset)
        invalid(vwhat + " (offset " + std::to_string(offset) + ", length " + std::to_string(length) +
                ") exceeds its buffer of " + std::to_string(size) + " bytes");
    return {doc.buffers[size_t(buffer)].data() + offset, length, json_uint(view, "byteStride", 0, vwhat)};
}

// ---- Appending to the merged buffer -----------------------------------------

struct Output {
    Json& json;
    std::vector<uint8_t> bin;

    void align(size_t to) { bin.resize((bin.size() + to - 1) / to * to, 0); }

    // Appends bytes (aligned to `alignment`) as a new bufferView; returns its index.
    size_t add_view(const uint8_t* data, size_t size, size_t alignment, int target) {
        align(alignment);
        Json view = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", size}};
        if (target) view["target"] = target;
        bin.insert(bin.end(), data, data + size);
        Json& views = json["bufferViews"];
        if (!views.is_array()) views = Json::array();
        views.push_back(view);
        return views.size() - 1;
    }
};

void add_extension_used(Json& json, const std::string& name) {
    Json& used = json["extensionsUsed"];
    if (!used.is_array()) used = Json::array();
    for (const Json& e : used)
        if (e == name) return;
    used.push_back(name);
}

// Merges every buffer into one (8-byte aligned) and embeds external images.
std::vector<std::string> merge_buffers(Document& doc, Output& out) {
    std::vector<std::string> warnings;
    Json& json = doc.json;
    for (const Json& e : json_array(json, "extensionsUsed"))
        if (e == "EXT_meshopt_compression")
            throw Error(Status::unsupported, "inputs with EXT_meshopt_compression are not rewritten (its bufferViews name buffers the merge would renumber)");
    std::vector<uint64_t> base;
    for (const std::vector<uint8_t>& b : doc.buffers) {
        out.align(8);
        base.push_back(out.bin.size());
        out.bin.insert(out.bin.end(), b.begin(), b.end());
    }
    if (json.contains("bufferViews")) {
        if (!json["bufferViews"].is_array()) invalid("bufferViews is not an array");
        size_t i = 0;
        for (Json& view : json["bufferViews"]) {
            const std::string what = "bufferView " + std::to_string(i++);
            if (!view.is_object()) invalid(what + " is not an object");
            const uint64_t buffer = json_uint(view, "buffer", UINT64_MAX, what);
            if (buffer >= base.size()) invalid(what + " names a missing buffer");
            const uint64_t offset = json_uint(view, "byteOffset", 0, what), length = json_uint(view, "byteLength", 0, what);
            const uint64_t size = doc.buffers[size_t(buffer)].size();
            if (offset > size || length > size - offset) invalid(what + " exceeds its buffer");
            view["buffer"] = 0;
            view["byteOffset"] = base[size_t(buffer)] + offset;
        }
    }
    if (json.contains("images") && json["images"].is_array()) {
        size_t i = 0;
        for (Json& image : json["images"]) {
            const std::string what = "image " + std::to_string(i++);
            if (!image.is_object()) continue;
            auto uri = image.find("uri");
            // data: URIs stay as they are: the output keeps them exactly.
            if (uri == image.end() || !uri->is_string() || uri->get<std::string>().rfind("data:", 0) == 0) continue;
            const std::string u = uri->get<std::string>();
            const std::vector<uint8_t> bytes = read_uri(u, doc.base_dir, what);
            const std::string mime = detail::image_mime_type(bytes.data(), bytes.size());
            if (mime.empty()) {
                warnings.push_back(what + " ('" + u + "') is not PNG, JPEG, WebP or KTX2; kept as an external URI");
                continue;
            }
            image.erase("uri");
            image["bufferView"] = out.add_view(bytes.data(), bytes.size(), 8, 0);
            image["mimeType"] = mime;
        }
    }
    return warnings;
}

// Removes what an earlier bake added, so baking a baked asset replaces it,
// and returns the bufferViews only it used: its tables' and its cell IDs'.
// The old cell accessors stay (no index of the document moves) but lose
// their data, so repack_views() can drop those views.
std::set<size_t> strip_previous_bake(Json& json) {
    std::set<size_t> orphans;
    if (json.contains("extensions") && json["extensions"].is_object() && json["extensions"].contains(thickness_lut_extension)) {
        const Json& root = json["extensions"][thickness_lut_extension];
        if (root.is_object() && root.contains("tables") && root["tables"].is_array())
            for (const Json& table : root["tables"])
                if (table.is_object() && table.contains("bufferView") && table["bufferView"].is_number_unsigned())
                    orphans.insert(table["bufferView"].get<size_t>());
        json["extensions"].erase(thickness_lut_extension);
    }
    if (json.contains("extensionsRequired") && json["extensionsRequired"].is_array()) {
        Json& required = json["extensionsRequired"];
        required.erase(std::remove(required.begin(), required.end(), Json(thickness_lut_extension)), required.end());
    }
    if (!json.contains("meshes") || !json["meshes"].is_array()) return orphans;
    for (Json& mesh : json["meshes"]) {
        if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
        for (Json& prim : mesh["primitives"]) {
            if (!prim.is_object() || !prim.contains("extensions") || !prim["extensions"].is_object()) continue;
            Json& ext = prim["extensions"];
            if (!ext.contains(thickness_lut_extension)) continue;
            ext.erase(thickness_lut_extension);
            if (!ext.contains(features_extension) || !ext[features_extension].contains("featureIds")) continue;
            Json& ids = ext[features_extension]["featureIds"];
            if (!ids.is_array()) continue;
            Json kept = Json::array();
            for (Json& set : ids) {
                if (set.is_object() && set.value("label", "") == cells_label && set.contains("attribute") &&
                    set["attribute"].is_number_unsigned()) {
                    const std::string name = "_FEATURE_ID_" + std::to_string(set["attribute"].get<uint64_t>());
                    if (prim.contains("attributes") && prim["attributes"].is_object() && prim["attributes"].contains(name)) {
                        const Json& ref = prim["attributes"][name];
                        if (ref.is_number_unsigned() && json.contains("accessors") && ref.get<size_t>() < json["accessors"].size()) {
                            Json& acc = json["accessors"][ref.get<size_t>()];
                            if (acc.is_object() && acc.contains("bufferView") && acc["bufferView"].is_number_unsigned())
                                orphans.insert(acc["bufferView"].get<size_t>());
                            if (acc.is_object()) {
                                acc.erase("bufferView");
                                acc.erase("byteOffset");
                            }
                        }
                        prim["attributes"].erase(name);
                    }
                    // A Draco primitive's stream keeps the old IDs; its map
                    // must no longer name them.
                    if (ext.contains("KHR_draco_mesh_compression") && ext["KHR_draco_mesh_compression"].contains("attributes"))
                        ext["KHR_draco_mesh_compression"]["attributes"].erase(name);
                    continue;
                }
                kept.push_back(set);
            }
            if (kept.empty()) ext.erase(features_extension);
            else ids = kept;
        }
    }
    return orphans;
}

// The smallest n with _FEATURE_ID_n free on this primitive (in its
// attributes and in its Draco stream's attribute map).
uint64_t free_feature_attribute(const Json& prim) {
    std::set<uint64_t> used;
    auto collect = [&](const Json& attributes) {
        if (!attributes.is_object()) return;
        for (auto it = attributes.begin(); it != attributes.end(); ++it)
            if (it.key().rfind("_FEATURE_ID_", 0) == 0) {
                const std::string digits = it.key().substr(12);
                if (!digits.empty() && digits.size() < 10 && std::all_of(digits.begin(), digits.end(), ::isdigit))
                    used.insert(std::stoull(digits));
            }
    };
    if (prim.contains("attributes")) collect(prim["attributes"]);
    if (prim.contains("extensions") && prim["extensions"].contains("KHR_draco_mesh_compression") &&
        prim["extensions"]["KHR_draco_mesh_compression"].contains("attributes"))
        collect(prim["extensions"]["KHR_draco_mesh_compression"]["attributes"]);
    uint64_t n = 0;
    while (used.count(n)) ++n;
    return n;
}

Json& primitive_json(Json& json, int mesh, int primitive) {
    Json& meshes = json["meshes"];
    if (!meshes.is_array() || size_t(mesh) >= meshes.size() || !meshes[size_t(mesh)].contains("primitives") ||
        size_t(primitive) >= meshes[size_t(mesh)]["primitives"].size())
        throw Error(Status::runtime, "baked primitive " + std::to_string(mesh) + "/" + std::to_string(primitive) +
                                         " is not in the document");
    return meshes[size_t(mesh)]["primitives"][size_t(primitive)];
}

// POSITION's vertex count of a primitive, to check the cells against.
uint64_t vertex_count(const Json& json, const Json& prim) {
    const Json& attributes = prim.at("attributes");
    const uint64_t accessor = attributes.at("POSITION").get<uint64_t>();
    return json.at("accessors").at(size_t(accessor)).at("count").get<uint64_t>();
}

void add_cells(Output& out, Json& prim, const BakedPrimitive& baked, size_t table, uint32_t cell_count) {
    // A table holds at most 65535 cells (format/SPEC.md), so IDs 0..65534
    // and the null ID 65535 always fit UNSIGNED_SHORT; FLOAT is never needed.
    if (cell_count > null_feature_id) throw Error(Status::unsupported, "more than 65535 cells");
    // glTF aligns every vertex attribute element to 4 bytes, so each 2-byte
    // ID is followed by 2 bytes of padding (byteStride 4).
    std::vector<uint8_t> bytes;
    bytes.reserve(baked.cells.size() * 4);
    std::set<uint32_t> distinct;
    bool any_null = false;
    for (uint32_t c : baked.cells) {
        const uint32_t id = c == no_cell ? null_feature_id : c;
        if (c == no_cell) any_null = true;
        else distinct.insert(c);
        bytes.insert(bytes.end(), {uint8_t(id), uint8_t(id >> 8), 0, 0});
    }
    const uint64_t n = free_feature_attribute(prim);
    const size_t view = out.add_view(bytes.data(), bytes.size(), 4, target_array_buffer);
    out.json["bufferViews"][view]["byteStride"] = 4;
    Json& accessors = out.json["accessors"];
    accessors.push_back({{"bufferView", view}, {"componentType", component_ushort}, {"count", baked.cells.size()}, {"type", "SCALAR"}});
    prim["attributes"]["_FEATURE_ID_" + std::to_string(n)] = accessors.size() - 1;
    Json set = {{"featureCount", distinct.size()}, {"attribute", n}};
    if (any_null) set["nullFeatureId"] = null_feature_id;
    set["label"] = cells_label;
    Json& ext = prim["extensions"];
    Json& ids = ext[features_extension]["featureIds"];
    if (!ids.is_array()) ids = Json::array();
    ids.push_back(set);
    ext[thickness_lut_extension] = {{"table", table}, {"featureId", ids.size() - 1}};
}

// A material for baked primitives that have none (OBJ, PLY, STL, OFF input):
// the channel needs one to carry its attenuation. Transmissive, with
// KHR_materials_volume's defaults (no attenuation) for the artist to set.
int add_default_medium(Json& json) {
    Json& materials = json["materials"];
    if (!materials.is_array()) materials = Json::array();
    materials.push_back({{"name", "lucent medium"},
                         {"pbrMetallicRoughness", {{"metallicFactor", 0.0}, {"roughnessFactor", 0.1}}},
                         {"extensions", {{"KHR_materials_transmission", {{"transmissionFactor", 1.0}}},
                                         {"KHR_materials_volume", Json::object()}}}});
    add_extension_used(json, "KHR_materials_transmission");
    add_extension_used(json, "KHR_materials_volume");
    return int(materials.size() - 1);
}

std::string uri_encode(const std::string& name) {
    static const char* hex = "0123456789ABCDEF";
    std::string out;
    for (unsigned char c : name) {
        if (std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~') out.push_back(char(c));
        else { out.push_back('%'); out.push_back(hex[c >> 4]); out.push_back(hex[c & 15]); }
    }
    return out;
}

std::string sidecar_path(const std::string& first, size_t k) {
    if (k == 0) return first;
    const std::string stem = first.substr(0, first.size() - 5);  // without ".tlut"
    return stem + "." + std::to_string(k) + ".tlut";
}

// ---- Draco output ------------------------------------------------------------

// Extensions whose references to accessors and bufferViews lucent knows
// (none, or the ones handled here). With anything else in extensionsUsed a
// bufferView might be referenced where lucent cannot see it, so none is
// dropped.
bool references_known(const Json& json, std::string* unknown) {
    static const std::set<std::string> known = {
        "KHR_draco_mesh_compression", "KHR_mesh_quantization", "KHR_lights_punctual", "KHR_materials_variants",
        "KHR_texture_transform", "KHR_texture_basisu", "EXT_texture_webp", "EXT_texture_avif",
        "EXT_mesh_features", "EXT_mesh_thickness_lut", "KHR_animation_pointer"};
    for (const Json& e : json_array(json, "extensionsUsed")) {
        const std::string name = e.is_string() ? e.get<std::string>() : "";
        if (known.count(name) || name.rfind("KHR_materials_", 0) == 0) continue;
        if (unknown) *unknown = name;
        return false;
    }
    return true;
}

// Every place core glTF and the handled extensions name an accessor.
template <class F>
void for_each_accessor_ref(Json& json, F&& visit) {
    auto ref = [&](Json& obj, const char* key) {
        if (obj.is_object() && obj.contains(key) && obj[key].is_number_unsigned()) visit(obj[key]);
    };
    if (json.contains("meshes"))
        for (Json& mesh : json["meshes"])
            if (mesh.contains("primitives"))
                for (Json& prim : mesh["primitives"]) {
                    if (prim.contains("attributes"))
                        for (auto it = prim["attributes"].begin(); it != prim["attributes"].end(); ++it) visit(it.value());
                    ref(prim, "indices");
                    if (prim.contains("targets"))
                        for (Json& target : prim["targets"])
                            for (auto it = target.begin(); it != target.end(); ++it) visit(it.value());
                }
    if (json.contains("skins"))
        for (Json& skin : json["skins"]) ref(skin, "inverseBindMatrices");
    if (json.contains("animations"))
        for (Json& anim : json["animations"])
            if (anim.contains("samplers"))
                for (Json& sampler : anim["samplers"]) {
                    ref(sampler, "input");
                    ref(sampler, "output");
                }
}

// Every place core glTF, Draco and this extension name a bufferView.
template <class F>
void for_each_view_ref(Json& json, F&& visit) {
    auto ref = [&](Json& obj, const char* key) {
        if (obj.is_object() && obj.contains(key) && obj[key].is_number_unsigned()) visit(obj[key]);
    };
    if (json.contains("accessors"))
        for (Json& acc : json["accessors"]) {
            ref(acc, "bufferView");
            if (acc.contains("sparse") && acc["sparse"].is_object())
                for (const char* part : {"indices", "values"})
                    if (acc["sparse"].contains(part)) ref(acc["sparse"][part], "bufferView");
        }
    if (json.contains("images"))
        for (Json& image : json["images"]) ref(image, "bufferView");
    if (json.contains("meshes"))
        for (Json& mesh : json["meshes"])
            if (mesh.contains("primitives"))
                for (Json& prim : mesh["primitives"])
                    if (prim.contains("extensions") && prim["extensions"].contains("KHR_draco_mesh_compression"))
                        ref(prim["extensions"]["KHR_draco_mesh_compression"], "bufferView");
    if (json.contains("extensions") && json["extensions"].contains(thickness_lut_extension))
        for (Json& table : json["extensions"][thickness_lut_extension]["tables"]) ref(table, "bufferView");
}

// The bytes of `count` elements of `size` bytes of an accessor in the
// merged buffer, packed; empty when it has no bufferView or is sparse.
std::vector<uint8_t> packed_elements(const Output& out, const Json& acc, size_t size) {
    if (!acc.contains("bufferView") || acc.contains("sparse")) return {};
    // at(): a missing member throws (json::exception, reported as invalid input).
    const Json& view = out.json.at("bufferViews").at(acc.at("bufferView").get<size_t>());
    const uint64_t count = acc.at("count").get<uint64_t>(), offset = view.value("byteOffset", uint64_t(0)) + acc.value("byteOffset", uint64_t(0));
    const uint64_t stride = view.value("byteStride", uint64_t(0)) ? view.at("byteStride").get<uint64_t>() : size;
    const uint64_t end = view.value("byteOffset", uint64_t(0)) + view.at("byteLength").get<uint64_t>();
    if (count == 0 || end > out.bin.size() || offset + (count - 1) * stride + size > end) return {};
    std::vector<uint8_t> bytes(size_t(count * size));
    for (uint64_t i = 0; i < count; ++i) std::memcpy(&bytes[size_t(i * size)], &out.bin[size_t(offset + i * stride)], size);
    return bytes;
}

size_t component_bytes(int type) {
    switch (type) {
    case 5120: case 5121: return 1;
    case 5122: case 5123: return 2;
    case 5125: case 5126: return 4;
    default: return 0;
    }
}

draco::DataType draco_type(int type) {
    switch (type) {
    case 5120: return draco::DT_INT8;
    case 5121: return draco::DT_UINT8;
    case 5122: return draco::DT_INT16;
    case 5123: return draco::DT_UINT16;
    case 5125: return draco::DT_UINT32;
    default: return draco::DT_FLOAT32;
    }
}

int type_components(const std::string& type) {
    if (type == "SCALAR") return 1;
    if (type == "VEC2") return 2;
    if (type == "VEC3") return 3;
    if (type == "VEC4") return 4;
    return 0;
}

draco::GeometryAttribute::Type draco_semantic(const std::string& name) {
    if (name == "POSITION") return draco::GeometryAttribute::POSITION;
    if (name == "NORMAL") return draco::GeometryAttribute::NORMAL;
    if (name.rfind("TEXCOORD_", 0) == 0) return draco::GeometryAttribute::TEX_COORD;
    if (name.rfind("COLOR_", 0) == 0) return draco::GeometryAttribute::COLOR;
    return draco::GeometryAttribute::GENERIC;  // cell IDs among them: lossless
}

// Compresses one primitive's attributes and indices into a Draco stream
// (sequential encoding: the point order, so every attribute's vertex order,
// stays as it is). Returns why it was skipped, or empty on success.
std::string compress_primitive(Output& out, Json& prim, const std::vector<int>& accessor_refs) {
    if (prim.contains("extensions") && prim["extensions"].contains("KHR_draco_mesh_compression")) return "it is already Draco-compressed";
    if (prim.value("mode", 4) != 4) return "it is not a triangle list";
    if (prim.contains("targets")) return "it has morph targets";
    Json& accessors = out.json["accessors"];
    const uint64_t n = accessors.at(prim.at("attributes").at("POSITION").get<size_t>()).at("count").get<uint64_t>();
    draco::Mesh mesh;
    mesh.set_num_points(uint32_t(n));
    Json ids = Json::object();
    for (auto it = prim["attributes"].begin(); it != prim["attributes"].end(); ++it) {
        const Json& acc = accessors.at(it.value().get<size_t>());
        const int type = acc.at("componentType").get<int>(), comps = type_components(acc.value("type", ""));
        const size_t size = component_bytes(type) * size_t(comps);
        if (acc.at("count").get<uint64_t>() != n || size == 0) return "attribute " + it.key() + " does not match POSITION";
        const std::vector<uint8_t> bytes = packed_elements(out, acc, size);
        if (bytes.empty()) return "attribute " + it.key() + " is sparse or has no bufferView";
        draco::GeometryAttribute ga;
        ga.Init(draco_semantic(it.key()), nullptr, uint8_t(comps), draco_type(type), acc.value("normalized", false), int64_t(size), 0);
        const int id = mesh.AddAttribute(ga, /*identity_mapping=*/true, uint32_t(n));
        draco::PointAttribute* pa = mesh.attribute(id);
        for (uint64_t i = 0; i < n; ++i) pa->SetAttributeValue(draco::AttributeValueIndex(uint32_t(i)), &bytes[size_t(i * size)]);
        ids[it.key()] = pa->unique_id();
    }
    std::vector<uint32_t> indices;
    if (prim.contains("indices")) {
        const Json& acc = accessors.at(prim["indices"].get<size_t>());
        const int type = acc.at("componentType").get<int>();
        const std::vector<uint8_t> bytes = packed_elements(out, acc, component_bytes(type));
        if (bytes.empty()) return "its indices are sparse or have no bufferView";
        for (size_t i = 0; i < acc.at("count").get<size_t>(); ++i) {
            uint32_t v = 0;
            std::memcpy(&v, &bytes[i * component_bytes(type)], component_bytes(type));
            if (v >= n) return "an index is out of range";
            indices.push_back(v);
        }
    } else {
        for (uint32_t i = 0; i < n; ++i) indices.push_back(i);
    }
    if (indices.size() % 3) return "its index count is not a multiple of 3";
    for (size_t f = 0; f < indices.size(); f += 3)
        mesh.AddFace({draco::PointIndex(indices[f]), draco::PointIndex(indices[f + 1]), draco::PointIndex(indices[f + 2])});
    draco::Encoder encoder;
    encoder.SetEncodingMethod(draco::MESH_SEQUENTIAL_ENCODING);
    // gltf-transform's defaults; GENERIC attributes (the cell IDs) are not
    // quantized, so they come back exactly.
    encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, 14);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, 10);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, 12);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::COLOR, 8);
    draco::EncoderBuffer buffer;
    const draco::Status status = encoder.EncodeMeshToBuffer(mesh, &buffer);
    if (!status.ok()) return std::string("Draco could not encode it: ") + status.error_msg();
    const size_t view = out.add_view(reinterpret_cast<const uint8_t*>(buffer.data()), buffer.size(), 8, 0);
    // The primitive's accessors lose their data (Draco holds it). Shared
    // ones are copied first, so other users keep theirs.
    auto detach = [&](Json& ref) {
        const size_t a = ref.get<size_t>();
        Json copy = accessors[a];
        copy.erase("bufferView");
        copy.erase("byteOffset");
        if (accessor_refs[a] > 1) {
            accessors.push_back(copy);
            ref = accessors.size() - 1;
        } else {
            accessors[a] = copy;
        }
    };
    for (auto it = prim["attributes"].begin(); it != prim["attributes"].end(); ++it) detach(it.value());
    if (prim.contains("indices")) detach(prim["indices"]);
    else {
        // Draco always stores faces: the primitive gets an index accessor.
        accessors.push_back({{"componentType", n <= 65535 ? component_ushort : component_uint}, {"count", indices.size()}, {"type", "SCALAR"}});
        prim["indices"] = accessors.size() - 1;
    }
    prim["extensions"]["KHR_draco_mesh_compression"] = {{"bufferView", view}, {"attributes", ids}};
    return "";
}

// Copies every bufferView still referenced into a new buffer (8-byte
// aligned, in view order) and renumbers the references. Unreferenced views
// are dropped when drop_unreferenced is set, and the orphans (views only an
// earlier bake used) always.
void repack_views(Output& out, bool drop_unreferenced, const std::set<size_t>& orphans) {
    Json& json = out.json;
    if (!json.contains("bufferViews")) return;
    Json& views = json["bufferViews"];
    std::vector<char> used(views.size(), 1);
    for (size_t v = 0; v < views.size(); ++v)
        if (drop_unreferenced || orphans.count(v)) used[v] = 0;
    for_each_view_ref(json, [&](Json& ref) {
        if (ref.get<size_t>() < used.size()) used[ref.get<size_t>()] = 1;
    });
    std::vector<size_t> renumber(views.size(), 0);
    std::vector<uint8_t> bin;
    Json kept = Json::array();
    for (size_t v = 0; v < views.size(); ++v) {
        if (!used[v]) continue;
        Json view = views[v];
        const uint64_t offset = view.value("byteOffset", uint64_t(0)), length = view["byteLength"].get<uint64_t>();
        bin.resize((bin.size() + 7) / 8 * 8, 0);
        view["byteOffset"] = bin.size();
        bin.insert(bin.end(), out.bin.begin() + long(offset), out.bin.begin() + long(offset + length));
        renumber[v] = kept.size();
        kept.push_back(view);
    }
    views = kept;
    for_each_view_ref(json, [&](Json& ref) {
        if (ref.get<size_t>() >= renumber.size()) invalid("a reference names bufferView " + std::to_string(ref.get<size_t>()) + ", which does not exist");
        ref = renumber[ref.get<size_t>()];
    });
    out.bin = std::move(bin);
}

// ---- Reading back -----------------------------------------------------------

// The cells of a primitive from its feature ID set `set` (the extension's
// rules: SCALAR UNSIGNED_SHORT or FLOAT, not normalized; the set's
// nullFeatureId, when it has one, marks vertices without a cell).
std::vector<uint32_t> read_cell_ids(const Document& doc, const Json& prim, const Json& set, uint32_t cell_count,
                                    const std::string& what) {
    const uint64_t attribute = json_uint(set, "attribute", UINT64_MAX, what);
    const bool has_null = set.contains("nullFeatureId");
    const uint64_t null_id = json_uint(set, "nullFeatureId", 0, what);
    const std::string name = "_FEATURE_ID_" + std::to_string(attribute);
    if (!prim.contains("attributes") || !prim["attributes"].contains(name)) invalid(what + ": no " + name + " attribute");
    const uint64_t a = json_uint(prim["attributes"], name.c_str(), UINT64_MAX, what);
    const Json& accessors = json_array(doc.json, "accessors");
    if (a >= accessors.size()) invalid(what + ": " + name + " names a missing accessor");
    const Json& acc = accessors[size_t(a)];
    const uint64_t count = json_uint(acc, "count", 0, what), type = json_uint(acc, "componentType", 0, what);
    if (acc.value("type", "") != "SCALAR") invalid(what + ": " + name + " is not SCALAR");
    if (type != uint64_t(component_ushort) && type != uint64_t(component_float))
        invalid(what + ": " + name + " has componentType " + std::to_string(type) + " (the extension allows UNSIGNED_SHORT or FLOAT)");
    if (acc.value("normalized", false)) invalid(what + ": " + name + " is normalized");
    std::vector<uint32_t> cells;
    auto take = [&](double v) {
        if (has_null && v == double(null_id)) {
            cells.push_back(no_cell);
            return;
        }
        if (!(v >= 0 && v < double(cell_count)) || v != std::floor(v))
            invalid(what + ": cell ID " + std::to_string(v) + " outside 0.." + std::to_string(cell_count - 1));
        cells.push_back(uint32_t(v));
    };
    // Draco-compressed attributes come from the primitive's Draco stream.
    const Json* draco = nullptr;
    if (prim.contains("extensions") && prim["extensions"].contains("KHR_draco_mesh_compression"))
        draco = &prim["extensions"]["KHR_draco_mesh_compression"];
    if (draco && draco->contains("attributes") && (*draco)["attributes"].contains(name)) {
        const ViewBytes v = view_bytes(doc, json_uint(*draco, "bufferView", UINT64_MAX, what), what + " (Draco)");
        draco::DecoderBuffer buffer;
        buffer.Init(reinterpret_cast<const char*>(v.data), size_t(v.length));
        draco::Decoder decoder;
        auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
        if (!decoded.ok()) invalid(what + ": Draco data does not decode: " + decoded.status().error_msg_string());
        const std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
        const draco::PointAttribute* attr =
            mesh->GetAttributeByUniqueId(uint32_t(json_uint((*draco)["attributes"], name.c_str(), UINT64_MAX, what)));
        if (!attr || attr->num_components() != 1) invalid(what + ": Draco " + name + " missing or not scalar");
        if (mesh->num_points() != count) invalid(what + ": Draco holds " + std::to_string(mesh->num_points()) + " points, the accessor " + std::to_string(count));
        for (uint32_t i = 0; i < mesh->num_points(); ++i) {
            float value = 0;
            attr->ConvertValue<float, 1>(attr->mapped_index(draco::PointIndex(i)), &value);
            take(value);
        }
        return cells;
    }
    const ViewBytes v = view_bytes(doc, json_uint(acc, "bufferView", UINT64_MAX, what), what + " " + name);
    const uint64_t size = type == uint64_t(component_ushort) ? 2 : 4;
    const uint64_t stride = v.stride ? v.stride : size, offset = json_uint(acc, "byteOffset", 0, what);
    if (count > 0 && (offset > v.length || size > v.length - offset || (count - 1) > (v.length - offset - size) / stride))
        invalid(what + ": " + name + "'s " + std::to_string(count) + " values do not fit their bufferView");
    cells.reserve(size_t(count));
    for (uint64_t i = 0; i < count; ++i) {
        const uint8_t* p = v.data + offset + i * stride;
        if (size == 2) take(double(uint32_t(p[0]) | uint32_t(p[1]) << 8));
        else { float f; std::memcpy(&f, p, 4); take(f); }
    }
    return cells;
}

}  // namespace

BakedTable baked_table(const Scene& scene, const CellsResult& result, bool merged_media, std::vector<uint8_t> tlut) {
    BakedTable t;
    t.mesh = result.mesh;
    t.name = scene.meshes.at(size_t(result.mesh)).name;
    t.tlut = std::move(tlut);
    t.cell_count = uint32_t(result.cells.cells.size());
    std::vector<int> all;
    for (const Solid& s : result.solids) all.push_back(s.material);
    if (merged_media) t.channels.push_back({all.empty() ? -1 : all[0], all});
    else
        for (int m : all) t.channels.push_back({m, {m}});
    const Mesh& mesh = scene.meshes[size_t(result.mesh)];
    for (size_t s = 0; s < result.solids.size(); ++s)
        for (size_t k = 0; k < result.solids[s].sources.size(); ++k) {
            const std::vector<uint32_t>& cells = result.cells.vertex_cell[s][k];
            if (std::all_of(cells.begin(), cells.end(), [](uint32_t c) { return c == no_cell; })) continue;
            BakedPrimitive p;
            p.mesh = result.mesh;
            p.primitive = mesh.primitives.at(size_t(result.solids[s].sources[k].primitive)).source_index;
            p.cells = cells;
            t.primitives.push_back(std::move(p));
        }
    return t;
}

namespace {

std::vector<std::string> write_baked(const Scene& scene, const std::vector<BakedTable>& tables,
                                     const std::string& out_path, const GltfBakeOptions& options) {
    const std::string ext = file_extension(out_path);
    if (ext != "glb" && ext != "gltf") throw Error(Status::usage, "'" + out_path + "': baked glTF output must be .glb or .gltf");
    const std::string out_dir = detail::folder_of(out_path);
    if (!options.tlut_sidecar.empty()) {
        if (file_extension(options.tlut_sidecar) != "tlut") throw Error(Status::usage, "--tlut '" + options.tlut_sidecar + "' must end in .tlut");
        if (detail::folder_of(options.tlut_sidecar) != out_dir)
            throw Error(Status::usage, "--tlut '" + options.tlut_sidecar + "' must lie in the output's folder (" + out_dir + ")");
    }
    Document doc;
    if (scene.format == "glb" || scene.format == "gltf") {
        doc = read_document(scene.source_path);
    } else {
        const std::vector<uint8_t> glb = scene_to_glb(scene);
        doc = read_document(glb.data(), glb.size(), true, "");
    }
    Json& json = doc.json;
    Output out{json, {}};
    std::vector<std::string> warnings = merge_buffers(doc, out);
    doc.buffers.clear();
    const std::set<size_t> orphans = strip_previous_bake(json);

    int default_medium = -2;  // not made yet
    Json table_list = Json::array();
    for (size_t t = 0; t < tables.size(); ++t) {
        const BakedTable& table = tables[t];
        Json entry = Json::object();
        if (!table.name.empty()) entry["name"] = table.name;
        if (options.tlut_sidecar.empty()) {
            entry["bufferView"] = out.add_view(table.tlut.data(), table.tlut.size(), 8, 0);
        } else {
            const std::string path = sidecar_path(options.tlut_sidecar, t);
            write_file_bytes(path, table.tlut);
            entry["uri"] = uri_encode(detail::name_of(path));
        }
        entry["byteLength"] = table.tlut.size();
        entry["cellCount"] = table.cell_count;
        Json channels = Json::array();
        bool needs_default = false;
        for (const BakedChannel& c : table.channels) {
            needs_default = needs_default || c.material < 0;
            channels.push_back({{"material", c.material}, {"media", c.media}});
        }
        if (needs_default) {
            if (default_medium == -2) default_medium = add_default_medium(json);
            for (Json& c : channels) {
                if (c["material"].get<int>() < 0) c["material"] = default_medium;
                for (Json& m : c["media"])
                    if (m.get<int>() < 0) m = default_medium;
            }
        }
        entry["channels"] = channels;
        table_list.push_back(entry);
        for (const BakedPrimitive& p : table.primitives) {
            Json& prim = primitive_json(json, p.mesh, p.primitive);
            if (vertex_count(json, prim) != p.cells.size())
                throw Error(Status::runtime, "mesh " + std::to_string(p.mesh) + " primitive " + std::to_string(p.primitive) +
                                                 ": " + std::to_string(p.cells.size()) + " cells for " +
                                                 std::to_string(vertex_count(json, prim)) + " vertices");
            if (needs_default && !prim.contains("material")) prim["material"] = default_medium;
            add_cells(out, prim, p, t, table.cell_count);
        }
    }
    json["extensions"][thickness_lut_extension] = {{"tables", table_list}};
    add_extension_used(json, features_extension);
    add_extension_used(json, thickness_lut_extension);

    std::string unknown;
    const bool known = references_known(json, &unknown);
    if (options.draco) {
        std::vector<int> refs(json.contains("accessors") ? json["accessors"].size() : 0, 0);
        // With extensions lucent does not know, an accessor may have users
        // it cannot see: treat every accessor as shared.
        for_each_accessor_ref(json, [&](Json& ref) {
            if (ref.get<size_t>() < refs.size()) refs[ref.get<size_t>()] += known ? 1 : 2;
        });
        bool any = false;
        for (const BakedTable& table : tables)
            for (const BakedPrimitive& p : table.primitives) {
                const std::string why = compress_primitive(out, primitive_json(json, p.mesh, p.primitive), refs);
                if (why.empty()) any = true;
                else warnings.push_back("mesh " + std::to_string(p.mesh) + " primitive " + std::to_string(p.primitive) +
                                        " is written without Draco: " + why);
            }
        if (any) {
            add_extension_used(json, "KHR_draco_mesh_compression");
            Json& required = json["extensionsRequired"];
            if (!required.is_array()) required = Json::array();
            if (std::find(required.begin(), required.end(), "KHR_draco_mesh_compression") == required.end())
                required.push_back("KHR_draco_mesh_compression");
        }
        if (!known)
            warnings.push_back("the input uses " + unknown + ", which may reference buffer data lucent cannot see; "
                               "the uncompressed copies of the Draco primitives' data are kept");
    }
    // Bytes no bufferView covers are dropped; unreferenced views too, when
    // every extension's references are known.
    repack_views(out, options.draco && known, orphans);

    out.align(4);
    Json& buffers = json["buffers"];
    buffers = Json::array();
    buffers.push_back({{"byteLength", out.bin.size()}});
    if (ext == "glb") {
        write_file_bytes(out_path, detail::make_glb(json.dump(), out.bin));
    } else {
        const std::string stem = detail::name_of(out_path).substr(0, detail::name_of(out_path).size() - 5);
        buffers[0]["uri"] = uri_encode(stem + ".bin");
        write_file_bytes(detail::join_path(out_dir, stem + ".bin"), out.bin);
        const std::string text = json.dump(2) + "\n";
        write_file_bytes(out_path, std::vector<uint8_t>(text.begin(), text.end()));
    }
    return warnings;
}

BakedAsset read_baked(const std::string& path) {
    const Document doc = read_document(path);
    const Json& json = doc.json;
    const Json* root = nullptr;
    if (json.contains("extensions") && json["extensions"].is_object() && json["extensions"].contains(thickness_lut_extension))
        root = &json["extensions"][thickness_lut_extension];
    if (!root || !root->is_object() || !root->contains("tables") || !(*root)["tables"].is_array())
        invalid("'" + path + "' is not a baked asset: it has no " + thickness_lut_extension + " tables");
    BakedAsset asset;
    const size_t materials = json_array(json, "materials").size();
    for (size_t t = 0; t < (*root)["tables"].size(); ++t) {
        const Json& entry = (*root)["tables"][t];
        const std::string what = std::string(thickness_lut_extension) + " table " + std::to_string(t);
        if (!entry.is_object()) invalid(what + " is not an object");
        BakedTable table;
        table.name = entry.value("name", "");
        const uint64_t length = json_uint(entry, "byteLength", 0, what);
        if (entry.contains("bufferView") == entry.contains("uri")) invalid(what + " must have exactly one of bufferView and uri");
        if (entry.contains("bufferView")) {
            const ViewBytes v = view_bytes(doc, json_uint(entry, "bufferView", 0, what), what);
            table.tlut.assign(v.data, v.data + v.length);
        } else {
            if (!entry["uri"].is_string()) invalid(what + ": uri is not a string");
            table.tlut = read_uri(entry["uri"].get<std::string>(), doc.base_dir, what);
        }
        if (table.tlut.size() != length)
            invalid(what + ": byteLength is " + std::to_string(length) + ", the table holds " + std::to_string(table.tlut.size()) + " bytes");
        const uint64_t cells = json_uint(entry, "cellCount", 0, what);
        if (cells < 1 || cells > 65535) invalid(what + ": cellCount " + std::to_string(cells) + " outside 1..65535");
        table.cell_count = uint32_t(cells);
        for (const Json& c : json_array(entry, "channels")) {
            BakedChannel channel;
            const uint64_t m = json_uint(c, "material", UINT64_MAX, what);
            if (m >= materials) invalid(what + ": channel material " + std::to_string(m) + " does not exist");
            channel.material = int(m);
            for (const Json& medium : json_array(c, "media")) {
                if (!medium.is_number_unsigned() || medium.get<uint64_t>() >= materials) invalid(what + ": a channel medium does not exist");
                channel.media.push_back(medium.get<int>());
            }
            table.channels.push_back(channel);
        }
        if (table.channels.empty()) invalid(what + " has no channels");
        // What the extension says of the table against the table's header.
        // A table that does not parse is left to its reader, which names
        // the spec's error (lucent validate).
        LutView view;
        if (lut_parse(table.tlut.data(), table.tlut.size(), view) == LutResult::ok) {
            if (view.cell_count != table.cell_count)
                invalid(what + ": cellCount is " + std::to_string(table.cell_count) + ", the .tlut holds " +
                        std::to_string(view.cell_count) + " cells");
            if (view.channel_count != table.channels.size())
                invalid(what + ": " + std::to_string(table.channels.size()) + " channels declared, the .tlut holds " +
                        std::to_string(view.channel_count));
        }
        asset.tables.push_back(std::move(table));
    }
    const Json& meshes = json_array(json, "meshes");
    for (size_t m = 0; m < meshes.size(); ++m) {
        const Json& prims = json_array(meshes[m], "primitives");
        for (size_t p = 0; p < prims.size(); ++p) {
            const Json& prim = prims[p];
            if (!prim.contains("extensions") || !prim["extensions"].contains(thickness_lut_extension)) continue;
            const std::string what = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
            const Json& ext = prim["extensions"][thickness_lut_extension];
            const uint64_t t = json_uint(ext, "table", UINT64_MAX, what), f = json_uint(ext, "featureId", UINT64_MAX, what);
            if (t >= asset.tables.size()) invalid(what + ": table " + std::to_string(t) + " does not exist");
            const Json* ids = nullptr;
            const Json& pext = prim["extensions"];
            if (pext.contains(features_extension) && pext[features_extension].is_object() &&
                pext[features_extension].contains("featureIds"))
                ids = &pext[features_extension]["featureIds"];
            if (!ids || !ids->is_array() || f >= ids->size()) invalid(what + ": featureId " + std::to_string(f) + " does not exist");
            BakedTable& table = asset.tables[size_t(t)];
            BakedPrimitive baked;
            baked.mesh = int(m);
            baked.primitive = int(p);
            baked.cells = read_cell_ids(doc, prim, (*ids)[size_t(f)], table.cell_count, what);
            table.mesh = int(m);
            table.primitives.push_back(std::move(baked));
        }
    }
    return asset;
}

}  // namespace

// The checks above cover what the extension and glTF require; a value of
// the wrong JSON type (a string where a number belongs) surfaces as
// nlohmann's exception, which is the input's fault too.
std::vector<std::string> write_baked_gltf(const Scene& scene, const std::vector<BakedTable>& tables,
                                          const std::string& out_path, const GltfBakeOptions& options) {
    try {
        return write_baked(scene, tables, out_path, options);
    } catch (const nlohmann::json::exception& e) {
        throw Error(Status::invalid_input, "the input's glTF JSON has a value of the wrong type: " + std::string(e.what()));
    }
}

BakedAsset read_baked_gltf(const std::string& path) {
    try {
        return read_baked(path);
    } catch (const nlohmann::json::exception& e) {
        throw Error(Status::invalid_input, "'" + path + "': a glTF value of the wrong type: " + std::string(e.what()));
    }
}

}  // namespace lucent
